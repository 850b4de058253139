"""The scripted PickPlace expert moving one object alone from a full start bin (every object
in the start bin, as a composed goal starts): how often it places it, and in how many episodes
an object ends tilted over (more than 10 degrees from upright).

.venv/bin/python -P scripts/eval_expert_alone.py --first-seed 20000 --seeds 30 [--clear-neighbours]
"""

import argparse

import gymnasium as gym
import numpy as np
from sim_bridge.experts.robosuite_tasks import RobosuiteExpert, RobosuiteExpertConfig
from tqdm import tqdm

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

OBJECTS = ("milk", "bread", "cereal", "can")


def tilt_degrees(quat_wxyz: np.ndarray) -> float:
    """Angle between the object's vertical axis and the world's."""
    _, x, y, _ = quat_wxyz
    return float(np.degrees(np.arccos(np.clip(1 - 2 * (x * x + y * y), -1.0, 1.0))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first-seed", type=int, default=20000)
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--objects", nargs="+", choices=OBJECTS, default=list(OBJECTS))
    parser.add_argument("--clear-neighbours", action="store_true",
                        help="the expert's clear_neighbours=true")
    parser.add_argument("--max-steps", type=int, default=800)
    args = parser.parse_args()
    env = gym.make("PACTS/RobosuitePickPlace-v0")
    u = env.unwrapped
    config = RobosuiteExpertConfig(clear_neighbours=args.clear_neighbours)
    print("| object | placed | episodes where an object toppled |\n|---|---|---|")
    for name in args.objects:
        placed = toppled = 0
        for seed in tqdm(range(args.first_seed, args.first_seed + args.seeds), desc=name):
            obs, _ = env.reset(seed=seed, options={"in_bin": []})
            expert = RobosuiteExpert(seed=seed, config=config)
            expert.reset(env, order=[name])
            for _ in range(args.max_steps):
                if expert.done:
                    break
                obs, *_ = env.step(expert.act(obs))
            placed += u.placed(name)
            toppled += any(tilt_degrees(u.object_quat(o)) > 10 for o in u.objects)
        print(f"| {name} | {placed} of {args.seeds} | {toppled} |", flush=True)
    env.close()


if __name__ == "__main__":
    main()
