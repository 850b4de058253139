"""Success rate and episode length of the scripted robosuite experts over seeded episodes.

.venv/bin/python -P scripts/eval_robosuite_experts.py --seeds 100
writes docs/results/robosuite_experts.md and .json (one row per task).
"""

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from sim_bridge.bridge import ENV_IDS
from sim_bridge.experts.robosuite_tasks import RobosuiteExpert, demonstration
from tqdm import tqdm

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

TASKS = ("robosuite_stack", "robosuite_pick_place")


def evaluate(task: str, seeds: range) -> dict:
    env = gym.make(ENV_IDS[task])
    expert = RobosuiteExpert(seed=seeds.start)
    steps, failed, started = [], [], time.perf_counter()
    try:
        for seed in tqdm(seeds, desc=task, unit="episode"):
            frames = demonstration(env, expert, seed=seed)
            if frames is None:
                failed.append(seed)
            else:
                steps.append(len(frames["action"]))
    finally:
        env.close()
    seconds = time.perf_counter() - started
    return {
        "task": task, "episodes": len(seeds), "first_seed": seeds.start,
        "success": len(steps) / len(seeds), "failed_seeds": failed,
        "steps_mean": float(np.mean(steps)) if steps else None,
        "steps_min": int(np.min(steps)) if steps else None,
        "steps_max": int(np.max(steps)) if steps else None,
        "wall_s_per_episode": seconds / len(seeds),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100, help="episodes per task")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--task", choices=TASKS, action="append", help="default: both")
    parser.add_argument("--out", type=Path, default=Path("docs/results/robosuite_experts"))
    args = parser.parse_args()
    rows = [evaluate(t, range(args.first_seed, args.first_seed + args.seeds))
            for t in (args.task or TASKS)]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(rows, indent=2) + "\n")
    lines = ["# Scripted robosuite experts", "",
             f"`.venv/bin/python -P scripts/eval_robosuite_experts.py --seeds {args.seeds}` "
             "(Panda, OSC_POSE absolute, 20 Hz, state observations, one CPU core; seconds per "
             "episode are wall time, and grow when other work shares the machine).", "",
             "| task | episodes | success | steps mean (min-max) | failed seeds | s per episode |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['task']} | {r['episodes']} | {100 * r['success']:.0f} % | "
            f"{r['steps_mean']:.0f} ({r['steps_min']}-{r['steps_max']}) | "
            f"{', '.join(map(str, r['failed_seeds'])) or 'none'} | {r['wall_s_per_episode']:.1f} |")
    args.out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
