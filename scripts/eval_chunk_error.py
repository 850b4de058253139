"""How far a skill's sampled chunk lies from the demonstrator's, step by step, on held-out demos.

At every `--every`-th frame of each episode of a per-skill dataset that has a full observation
history behind it, the skill samples one chunk from that history (the action-error proxy's
protocol, `pacts_core.evaluation.skill_eval.action_errors`); per chunk step
k the distance to the demonstrated action k steps later is taken. Reported: the median over
frames at the first and the 8th step, and the mean over the first 8 steps (px for PushBarrier).
Run it on demonstrations the skill was not trained on.

    .venv/bin/python -P scripts/eval_chunk_error.py runs/align_t/last runs/heldout/align_t
"""

import argparse
import json
from pathlib import Path

import numpy as np
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.evaluation.skill_eval import action_errors
from pacts_core.inference import load_policy

STEPS = 8  # the prefix a chunked policy executes (Diffusion Policy's n_action_steps)


def chunk_errors(policy, dataset: LeRobotDataset, every: int) -> np.ndarray:
    """[frames, STEPS]: the distance of each sampled action to the demonstrated one."""
    rows = action_errors(
        policy, dataset, dataset.num_episodes,
        frame_groups=lambda frames, usable: [(t, "all") for t in usable[::every]],
        error=lambda sampled, expert: np.linalg.norm(sampled[0] - expert, axis=-1),
        samples=1, compared=STEPS)
    return np.array(rows.get("all", [])).reshape(-1, STEPS)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("skill", type=Path, help="checkpoint folder")
    parser.add_argument("dataset", type=Path, help="per-skill dataset of held-out demos")
    parser.add_argument("--every", type=int, default=10, help="use every n-th frame")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    errors = chunk_errors(load_policy(args.skill), LeRobotDataset(args.dataset), args.every)
    if not len(errors):
        parser.error(f"{args.dataset}: no episode is longer than {STEPS} frames")
    result = {"skill": str(args.skill), "dataset": str(args.dataset), "frames": len(errors),
              "first_median": float(np.median(errors[:, 0])),
              f"step_{STEPS}_median": float(np.median(errors[:, -1])),
              "mean_per_step": float(errors.mean())}
    print(json.dumps(result))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
