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
from pacts_core.evaluation.skill_eval import samples_against_expert
from pacts_core.inference import load_policy
from sim_bridge.envs.push_barrier_layout import PushBarrierLayout
from sim_bridge.envs.push_barrier_world import PushBarrierWorld

SAMPLES = 16
COMPARED = 8  # actions per chunk compared: the part a chunk executes
BANDS = ((0.8, 0.9), (0.9, 0.95))


def block_coverage(world: PushBarrierWorld, block: str, state: np.ndarray, names: list[str]):
    x, y, s, c = (state[names.index(f"{block}_{k}")] for k in ("x", "y", "sin", "cos"))
    return world.coverage(block, (x, y, np.arctan2(s, c)))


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
    chosen = np.random.default_rng(0).choice(
        ds.num_episodes, min(args.episodes, ds.num_episodes), replace=False)
    rows = []
    for episode in chosen:
        frames = ds.episode(int(episode))
        states, actions = frames["observation.state"], frames["action"]
        covered = np.array([block_coverage(world, block, s, names) for s in states])
        usable = np.arange(len(states))
        usable = usable[(covered >= BANDS[0][0]) & (covered < BANDS[-1][1])
                        & (usable >= policy.n_obs_steps - 1) & (usable + COMPARED < len(states))]
        for t in usable[:: args.every]:
            sampled, expert = samples_against_expert(policy, states, actions, t, SAMPLES, COMPARED)
            error = np.linalg.norm(sampled - expert[None], axis=-1).mean(-1)
            rows.append((covered[t], error.min(), np.median(error)))
    rows = np.array(rows).reshape(-1, 3)
    result = {"skill": policy.skill, "dataset": str(args.dataset), "bands": []}
    for low, high in BANDS:
        band = rows[(rows[:, 0] >= low) & (rows[:, 0] < high)]
        result["bands"].append({
            "coverage": [low, high], "frames": len(band),
            "best_of_16_px": float(np.median(band[:, 1])) if len(band) else None,
            "median_sample_px": float(np.median(band[:, 2])) if len(band) else None,
        })
    print(json.dumps(result, indent=2))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
