"""How responsive the annotation page is in headless chromium: first paint and frame steps on a
long episode (2000+ frames, 13 atoms), against a short one (the baseline) in the same command.

    .venv/bin/python -P benchmarks/bench_annotate.py          # writes docs/results/annotate_bench.*

First paint: from navigation start to the page's `data-ready` (episode list, timeline, plots and
the first camera frame drawn), browser cache off. Frame step: an ArrowRight keydown dispatched in
the page until the next animation frame (what a person sees), and the handler's own drawing time.
Also saves docs/images/annotate_cube_packing.png: the page on a recorded cube-packing episode.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the browser helpers the tests use

from browser_testing import AnnotateServer, chromium, open_page, wait_for  # noqa: E402
from pacts_core.cli import main as pacts  # noqa: E402
from pacts_core.toolkit.synthetic import write_cube_packing_demo, write_pddl  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402

COLORS = ("red", "green", "blue", "yellow", "cyan", "magenta")  # 2 x 6 + 1 = 13 atoms
STEP_SCRIPT = """
const done = arguments[arguments.length - 1], steps = arguments[0], out = [];
const next = () => new Promise((r) => requestAnimationFrame(() => r()));
(async () => {
  await next();
  for (let i = 0; i < steps; i++) {
    const t0 = performance.now();
    document.dispatchEvent(new KeyboardEvent("keydown", {key: "ArrowRight", bubbles: true}));
    await next();
    out.push(performance.now() - t0);
  }
  done(out);
})();
"""


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


def measure(driver, url: str, loads: int, steps: int) -> dict:
    driver.execute_cdp_cmd("Network.enable", {})
    driver.execute_cdp_cmd("Network.setCacheDisabled", {"cacheDisabled": True})
    paints = []
    for _ in range(loads):
        assert open_page(driver, url) == "1"
        paints.append(driver.execute_script("return window.pactsTiming.firstPaint"))
    driver.execute_script("window.pactsTiming.steps = []")
    seen = driver.execute_async_script(STEP_SCRIPT, steps)
    drawn = driver.execute_script("return window.pactsTiming.steps")
    frame = int(driver.find_element(By.ID, "frame-input").get_attribute("value"))
    assert frame == steps, f"stepped to frame {frame}, expected {steps}"
    return {
        "first_paint_ms": {"median": statistics.median(paints), "max": max(paints)},
        "step_to_next_frame_ms": {
            "median": statistics.median(seen),
            "p95": percentile(seen, 0.95),
            "max": max(seen),
        },
        "step_draw_ms": {"median": statistics.median(drawn), "p95": percentile(drawn, 0.95)},
    }


def synthetic(folder: Path, scale: int) -> tuple[Path, Path, int]:
    pddl = write_pddl(folder / "pddl", COLORS)
    truth = write_cube_packing_demo(
        folder / "demo", episodes=1, seed=1, scale=scale, image_size=96, colors=COLORS
    )
    return folder / "demo", pddl, truth[0].length


def screenshot(driver, work: Path, out: Path) -> None:
    demos = work / "cube_packing"
    argv = ["record-demos", "--env", "cube_packing", "--out", str(demos), "--episodes", "1"]
    assert pacts([*argv, "--seed", "11", "--camera"]) == 0
    pddl = ROOT / "pddl" / "cube_packing"
    # Relative paths, run in the work folder: the page's header shows no temporary folder.
    with AnnotateServer(
        "cube_packing", "--pddl", pddl, "--keyframes", "keyframes.yaml", cwd=work
    ) as server:
        assert open_page(driver, server.url) == "1"
        driver.find_element(By.TAG_NAME, "body").send_keys("o")  # start from the oracle
        wait_for(lambda: driver.find_element(By.ID, "status").text.startswith("saved"))
        driver.execute_script("document.getElementById('keyframe-list').children[3].click()")
        time.sleep(0.3)
        out.parent.mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(out))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--loads", type=int, default=5, help="page loads per dataset")
    parser.add_argument("--steps", type=int, default=200, help="frame steps per dataset")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "results" / "annotate_bench")
    parser.add_argument(
        "--screenshot", type=Path, default=ROOT / "docs" / "images" / "annotate_cube_packing.png"
    )
    args = parser.parse_args()
    results = {}
    driver = chromium()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            work = Path(tmp)
            for name, scale in (("short", 2), ("long", 34)):
                demo, pddl, length = synthetic(work / name, scale)
                assert name == "short" or length >= 2000, length
                with AnnotateServer(
                    demo, "--pddl", pddl, "--keyframes", work / f"{name}.yaml"
                ) as s:
                    results[name] = {
                        "frames": length,
                        "atoms": 2 * len(COLORS) + 1,
                        **measure(driver, s.url, args.loads, min(args.steps, length - 1)),
                    }
                print(name, json.dumps(results[name]))
            screenshot(driver, work, args.screenshot)
    finally:
        driver.quit()
    long, short = results["long"], results["short"]
    results["ratio_long_over_short"] = {
        "first_paint": long["first_paint_ms"]["median"] / short["first_paint_ms"]["median"],
        "step_to_next_frame": long["step_to_next_frame_ms"]["median"]
        / short["step_to_next_frame_ms"]["median"],
    }
    args.out.with_suffix(".json").write_text(json.dumps(results, indent=2) + "\n")
    rows = []
    for name, r in (("short (baseline)", short), ("long", long)):
        paint, step, draw = r["first_paint_ms"], r["step_to_next_frame_ms"], r["step_draw_ms"]
        rows.append(
            f"| {name} | {r['frames']} | {r['atoms']} | {paint['median']:.0f} "
            f"(max {paint['max']:.0f}) | {step['median']:.1f} (p95 {step['p95']:.1f}, "
            f"max {step['max']:.1f}) | {draw['median']:.2f} (p95 {draw['p95']:.2f}) |"
        )
    ratio = results["ratio_long_over_short"]
    args.out.with_suffix(".md").write_text(
        "# Annotation page responsiveness\n\n"
        "`.venv/bin/python -P benchmarks/bench_annotate.py` (headless Debian chromium, 2 cores; "
        f"{args.loads} cold page loads and {args.steps} ArrowRight steps per dataset).\n\n"
        "| episode | frames | atoms | first paint, ms | key to next frame, ms | "
        "drawing, ms |\n|---|---|---|---|---|---|\n"
        + "\n".join(rows)
        + f"\n\nLong over short: first paint x{ratio['first_paint']:.2f}, "
        f"step x{ratio['step_to_next_frame']:.2f}. Targets: first paint <= 1000 ms, "
        "a frame step <= 50 ms on the long episode.\n"
    )
    print(args.out.with_suffix(".md").read_text())


if __name__ == "__main__":
    main()
