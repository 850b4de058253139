"""The timing harness of the simulator benchmarks: interleaved best-of-N rows and their table."""

import argparse
import time

import numpy as np

EXPERT_ROW = "expert.act + env.step"  # the row the throughput line is computed from


def parse_repeats(description: str) -> int:
    """The benchmarks' command line: `--repeats N`, the timed repeats of each row."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats of each row")
    return parser.parse_args().repeats


def best_ms_per_step(runs: dict, steps: int, repeats: int) -> dict[str, float]:
    """Best of `repeats` for each run, interleaved so that load from other users of the shared
    machine hits every row alike; the minimum is the least disturbed measurement."""
    best = dict.fromkeys(runs, np.inf)
    for _ in range(repeats):
        for label, run in runs.items():
            start = time.perf_counter()
            run()
            best[label] = min(best[label], time.perf_counter() - start)
    return {label: seconds / steps * 1e3 for label, seconds in best.items()}


def print_rows(rows: dict[str, float], baseline: str) -> None:
    """The table of ms per step and ratio to the `baseline` row, then the expert's throughput."""
    print(f"{'what':40s} {'ms/step':>8s} {'x baseline':>11s}")
    for label, ms in rows.items():
        print(f"{label:40s} {ms:8.3f} {ms / rows[baseline]:11.2f}")
    print(f"expert throughput: {1e3 / rows[EXPERT_ROW]:.0f} control steps/s")
