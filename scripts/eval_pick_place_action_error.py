"""How far a robosuite pick_place skill's sampled actions lie from the expert's, per phase.

A proxy that ranks recipes in minutes instead of 20 rollouts. It runs on frames of a per-skill
dataset: held-out demonstrations are best, and the training set shows underfitting. The skill
samples 16 chunks from each frame's observation history. Each chunk's first 8 actions are
compared with the expert's next 8: the hand target's distance (cm, mean per step), and whether
the gripper command is on the same side of 0.5. The phases come from the oracle labels:
reaching (the gripper empty) and carrying (the object grasped). The best of 16 bounds what the
model can produce at all; the median sample is what an execution gets.

    .venv/bin/python -P scripts/eval_pick_place_action_error.py \
        models/robosuite_pick_place/pick_place_can runs/robosuite/pick_place_skills/pick_place_can
"""

import argparse
import json
from pathlib import Path

import numpy as np
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.evaluation.skill_eval import action_errors
from pacts_core.inference import load_policy

PHASES = ("reaching", "carrying")


def cm_and_gripper(sampled: np.ndarray, expert: np.ndarray) -> tuple[float, float, float]:
    """The hand target's mean cm per step (best and median sample) and the median sample's
    share of steps whose gripper command is on the expert's side of 0.5."""
    cm = 100 * np.linalg.norm(sampled[..., :3] - expert[None, :, :3], axis=-1).mean(-1)
    gripper = ((sampled[..., 4] >= 0.5) == (expert[None, :, 4] >= 0.5)).mean(-1)
    return cm.min(), np.median(cm), np.median(gripper)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("skill", type=Path, help="checkpoint folder of a pick_place_<o> skill")
    parser.add_argument("dataset", type=Path, help="a per-skill dataset of that skill")
    parser.add_argument("--episodes", type=int, default=20, help="drawn at random (seed 0)")
    parser.add_argument("--every", type=int, default=10, help="use every n-th frame")
    parser.add_argument("--predicate-key", default="observation.predicates",
                        help="the dataset's labels that name the phases")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    policy = load_policy(args.skill)
    obj = policy.skill.removeprefix("pick_place_")
    ds = LeRobotDataset(args.dataset)
    key = args.predicate_key
    atoms = list(ds.features[key]["names"])
    grasped, empty = atoms.index(f"(grasped {obj})"), atoms.index("(gripper_empty)")

    def phases(frames: dict, usable: np.ndarray) -> list[tuple[int, str]]:
        labels = frames[key]
        return [(t, "carrying" if labels[t, grasped] >= 0.5 else "reaching")
                for t in usable[:: args.every]
                if labels[t, grasped] >= 0.5 or labels[t, empty] >= 0.5]

    rows = action_errors(policy, ds, args.episodes, phases, cm_and_gripper)
    result = {"skill": policy.skill, "dataset": str(args.dataset), "phases": {}}
    for phase in PHASES:
        values = np.array(rows.get(phase, [])).reshape(-1, 3)
        result["phases"][phase] = {
            "frames": len(values),
            "best_of_16_cm": float(np.median(values[:, 0])) if len(values) else None,
            "median_sample_cm": float(np.median(values[:, 1])) if len(values) else None,
            "gripper_agreement": float(np.mean(values[:, 2])) if len(values) else None,
        }
    print(json.dumps(result, indent=2))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
