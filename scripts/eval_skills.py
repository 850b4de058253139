"""Evaluates each learned skill alone from 20 seeded starts where it applies.

    .venv/bin/python -P scripts/eval_skills.py --env cube_packing models/cube_packing --json o.json
    .venv/bin/python -P scripts/eval_skills.py --env push_barrier models/push_barrier

Cube packing, pack_<c>: c is not packed, the gripper is empty at its start pose, and a seeded
random subset of the other cubes is already packed. PushBarrier: open_barrier from a fresh
scene; align_<b> with the barrier open and the other block, at random, already aligned.
"""

import argparse
import json
from pathlib import Path

import numpy as np
from pacts_core.evaluation.skill_eval import evaluate_skill
from pacts_core.inference import load_policy

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

COLORS = ("red", "green", "blue", "yellow")
BLOCKS = ("t", "l")


def cube_skills():
    """skill -> (effects that end it, reset options for a seed)."""
    def starts(color):
        def options(seed: int) -> dict:
            rng = np.random.default_rng(seed)
            return {"packed": [c for c in COLORS if c != color and rng.random() < 0.5]}
        return options

    return {f"pack_{c}": ({f"(packed {c})": True, "(gripper_empty)": True,
                           f"(holding {c})": False}, starts(c)) for c in COLORS}


def push_skills():
    def starts(block):
        def options(seed: int) -> dict:
            rng = np.random.default_rng(seed)
            return {"barrier_open": True,
                    "aligned": [b for b in BLOCKS if b != block and rng.random() < 0.5]}
        return options

    skills = {"open_barrier": ({"(barrier_open)": True}, lambda seed: None)}
    for b in BLOCKS:
        skills[f"align_{b}"] = ({f"(through {b})": True, f"(aligned {b})": True}, starts(b))
    return skills


ENVS = {
    "cube_packing": ("PACTS/CubePacking-v0", cube_skills, 200),
    "push_barrier": ("PACTS/PushBarrier-v0", push_skills, 800),
}


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("models", type=Path, help="folder with one checkpoint folder per skill")
    parser.add_argument("--env", choices=sorted(ENVS), default="cube_packing")
    parser.add_argument("--skills", nargs="*", help="only these skills (default: all)")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=10_000)
    parser.add_argument("--max-steps", type=int, help="per episode (default: the env's)")
    parser.add_argument("--execute-steps", type=int, default=8)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    env_id, skills_of, max_steps = ENVS[args.env]
    skills = skills_of()
    unknown = sorted(set(args.skills or []) - set(skills))
    if unknown:
        parser.error(f"unknown skills {unknown}; {args.env} has {sorted(skills)}")
    results = []
    for skill in args.skills or skills:
        effects, options = skills[skill]
        policy = load_policy(args.models / skill, compile="trace")
        seeds = list(range(args.first_seed, args.first_seed + args.seeds))
        result = evaluate_skill(env_id, policy, effects, seeds, options,
                                max_steps=args.max_steps or max_steps,
                                execute_steps=args.execute_steps)
        print(json.dumps(result), flush=True)
        results.append(result)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
