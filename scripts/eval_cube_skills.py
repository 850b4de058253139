"""Evaluates each learned cube-packing skill alone from 20 seeded starts where it applies.

    .venv/bin/python scripts/eval_cube_skills.py models/cube_packing --seeds 20 --json out.json

A start where pack_<c> applies: c is not packed, the gripper is empty, and a seeded random
subset of the other cubes is already packed.
"""

import argparse
import json
from pathlib import Path

import numpy as np
from pacts_core.evaluation.skill_eval import evaluate_skill
from pacts_core.inference import load_policy

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

COLORS = ("red", "green", "blue", "yellow")


def start_options(color: str):
    def options(seed: int) -> dict:
        rng = np.random.default_rng(seed)
        others = [c for c in COLORS if c != color]
        return {"packed": [c for c in others if rng.random() < 0.5]}

    return options


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("models", type=Path, help="folder with pack_<color>/ checkpoints")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=10_000)
    parser.add_argument("--max-steps", type=int, default=200)
    parser.add_argument("--execute-steps", type=int, default=8)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    results = []
    for color in COLORS:
        policy = load_policy(args.models / f"pack_{color}", compile="trace")
        effects = {f"(packed {color})": True, "(gripper_empty)": True, f"(holding {color})": False}
        seeds = list(range(args.first_seed, args.first_seed + args.seeds))
        result = evaluate_skill(
            "PACTS/CubePacking-v0",
            policy,
            effects,
            seeds,
            start_options(color),
            max_steps=args.max_steps,
            execute_steps=args.execute_steps,
        )
        print(json.dumps(result))
        results.append(result)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
