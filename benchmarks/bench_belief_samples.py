"""What averaging the beliefs of N joint samples costs a skill: sample() latency at belief_samples
N against N = 1, the same traced checkpoint in the same process (2 threads, as a skill node).

    .venv/bin/python -P benchmarks/bench_belief_samples.py [models/push_barrier/align_l]
        [--samples 1 4 8 16] [--repeats 50] [--json out.json]
"""

import argparse
import json
import statistics
import time

import numpy as np
import torch
from pacts_core.inference import load_policy


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("checkpoint", nargs="?", default="models/push_barrier/align_l")
    parser.add_argument("--samples", type=int, nargs="+", default=[1, 4, 8, 16])
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--json")
    args = parser.parse_args()
    torch.set_num_threads(2)
    policy = load_policy(args.checkpoint, compile="trace")
    history = np.zeros((policy.n_obs_steps, policy.state_dim), np.float32)
    history[:] = np.linspace(0.0, 1.0, policy.state_dim)
    rows = []
    for n in args.samples:
        policy.set_belief_samples(n)
        for seed in range(5):  # warm-up: TorchScript's first calls per batch size
            policy.sample(history, seed=seed)
        times = []
        for seed in range(args.repeats):
            start = time.perf_counter()
            policy.sample(history, seed=seed)
            times.append(time.perf_counter() - start)
        rows.append({"belief_samples": n, "median_ms": 1000 * statistics.median(times)})
    base = rows[0]["median_ms"]
    for row in rows:
        row["ratio"] = row["median_ms"] / base
        print(f"belief_samples {row['belief_samples']:3d}: {row['median_ms']:6.1f} ms "
              f"({row['ratio']:.2f}x)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"checkpoint": args.checkpoint, "rows": rows}, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
