"""How far a PushBarrier align skill's sampled actions lie from the expert's, near the goal.

On frames of a per-skill dataset where the block covers 0.8-0.95 of its goal (the last pushes,
where aligning needs about 2 px), the skill samples 16 chunks from the frame's observation
history; each chunk's first 8 actions are compared with the expert's next 8 (mean px per
step). The best of 16 bounds what the model can produce at all (a multimodal expert is
covered by some sample); the median sample is what an execution gets.

    .venv/bin/python -P scripts/eval_action_error.py models/push_barrier/align_t runs/skills/align_t
"""

import argparse
import json
from pathlib import Path

import numpy as np
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.evaluation.skill_eval import action_errors
from pacts_core.inference import load_policy
from sim_bridge.envs.push_barrier_layout import PushBarrierLayout
from sim_bridge.envs.push_barrier_world import PushBarrierWorld

BANDS = ((0.8, 0.9), (0.9, 0.95))


def block_coverage(world: PushBarrierWorld, block: str, state: np.ndarray, names: list[str]):
    x, y, s, c = (state[names.index(f"{block}_{k}")] for k in ("x", "y", "sin", "cos"))
    return world.coverage(block, (x, y, np.arctan2(s, c)))


def px_error(sampled: np.ndarray, expert: np.ndarray) -> tuple[float, float]:
    """Mean px per step of each sample: the best and the median of them."""
    error = np.linalg.norm(sampled - expert[None], axis=-1).mean(-1)
    return error.min(), np.median(error)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("skill", type=Path, help="checkpoint folder of align_t or align_l")
    parser.add_argument("dataset", type=Path, help="that skill's per-skill dataset")
    parser.add_argument("--episodes", type=int, default=60, help="drawn at random (seed 0)")
    parser.add_argument("--every", type=int, default=4, help="use every n-th qualifying frame")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    policy = load_policy(args.skill)
    block = policy.skill[-1]
    ds = LeRobotDataset(args.dataset)
    names = list(ds.features["observation.state"]["names"])
    world = PushBarrierWorld(PushBarrierLayout())

    def near_goal(frames: dict, usable: np.ndarray) -> list[tuple[int, tuple[float, float]]]:
        covered = np.array([block_coverage(world, block, s, names)
                            for s in frames["observation.state"]])
        near = usable[(covered[usable] >= BANDS[0][0]) & (covered[usable] < BANDS[-1][1])]
        return [(t, next(band for band in BANDS if band[0] <= covered[t] < band[1]))
                for t in near[:: args.every]]

    rows = action_errors(policy, ds, args.episodes, near_goal, px_error)
    result = {"skill": policy.skill, "dataset": str(args.dataset), "bands": []}
    for low, high in BANDS:
        band = np.array(rows.get((low, high), [])).reshape(-1, 2)
        result["bands"].append({
            "coverage": [low, high], "frames": len(band),
            "best_of_16_px": float(np.median(band[:, 0])) if len(band) else None,
            "median_sample_px": float(np.median(band[:, 1])) if len(band) else None,
        })
    print(json.dumps(result, indent=2))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
