"""Toolkit throughput (frames/s labelled and segmented) against a plain parquet read.

    .venv/bin/python benchmarks/bench_toolkit.py [--episodes 40] [--scale 10] [--video-episodes 4]

All numbers come from one process on one synthetic cube-packing dataset; the baseline is
pyarrow reading the same data file into numpy, the least any labeller must do.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.toolkit.labels import annotation_from_oracle
from pacts_core.toolkit.predicates import GroundDomain
from pacts_core.toolkit.segment import label_episodes, write_skill_datasets
from pacts_core.toolkit.skills import skills_from_mapping
from pacts_core.toolkit.synthetic import write_cube_packing_demo, write_pddl


def timed(fn, repeats: int = 1) -> float:
    """Best wall time of `repeats` runs, in seconds."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def plain_read(root: Path) -> None:
    table = pq.read_table(root / "data" / "chunk-000" / "file-000.parquet")
    for name in table.column_names:
        column = table.column(name).combine_chunks()
        column.flatten().to_numpy() if hasattr(column, "flatten") else column.to_numpy()


def measure(base: Path, name: str, episodes: int, scale: int, image_size: int | None) -> None:
    pddl = write_pddl(base / "pddl")
    domain = GroundDomain(pddl / "domain.pddl", pddl / "problem.pddl")
    skills = skills_from_mapping(domain.ground_actions(), domain)
    root = base / name
    write_cube_packing_demo(root, episodes=episodes, seed=0, scale=scale, image_size=image_size)
    ds = LeRobotDataset(root)
    frames = ds.num_frames
    baseline = timed(lambda: plain_read(root), repeats=5)
    load = timed(lambda: LeRobotDataset(root), repeats=3)

    def label():
        label_episodes(ds, domain, annotation_from_oracle(ds, domain), skills)

    labelling = label_episodes(ds, domain, annotation_from_oracle(ds, domain), skills)
    label_s = timed(label, repeats=3)
    outputs = iter(range(100))

    def segment():
        write_skill_datasets(
            ds, domain, labelling, base / f"{name}-skills-{next(outputs)}", skills=list(skills)
        )

    segment_s = timed(segment, repeats=1 if image_size else 2)
    print(
        f"\n{name}: {episodes} episodes, {frames} frames"
        + (f", {image_size}x{image_size} video" if image_size else "")
    )
    rows = [
        ("plain parquet read (baseline)", baseline),
        ("LeRobotDataset open", load),
        ("label (oracle -> keyframes -> dense + segments)", label_s),
        ("segment (write per-skill datasets)", segment_s),
    ]
    if image_size:
        decode = timed(
            lambda: [ds.frames(e, "observation.images.camera") for e in range(ds.num_episodes)]
        )
        rows.insert(2, ("decode every video frame once (context)", decode))
    for what, seconds in rows:
        print(f"  {what:<50} {frames / seconds:>12,.0f} frames/s  x{seconds / baseline:>8.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--scale", type=int, default=10, help="phase length multiplier")
    parser.add_argument("--video-episodes", type=int, default=4)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        measure(Path(tmp), "low-dim", args.episodes, args.scale, None)
        if args.video_episodes:
            measure(Path(tmp), "video", args.video_episodes, args.scale, 96)
    print("\nx = time relative to the plain parquet read of the same dataset (lower is better)")


if __name__ == "__main__":
    main()
