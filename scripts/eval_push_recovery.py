"""The PushBarrier recovery chain offline, without ROS: what the planner does when the barrier
closes in front of a block in transit.

    .venv/bin/python -P scripts/eval_push_recovery.py models/push_barrier [--block l] --json o.json

From each seeded push_through_<block> start (`transit_start_options`, as scripts/eval_skills.py
makes them), the transit skill runs and the barrier is closed after --close-at steps. Whenever
the transit skill's beliefs hold `(barrier_open)` false in 2 samples running (row 0 of each, as
the planner debounces them), open_barrier runs until its beliefs hold it true in 2, then the
transit skill again, as the planner would replan (at most --max-recoveries times), all within
--max-steps. Reported per start: when the closing was seen, whether the barrier was really open
each time open_barrier stopped, and whether the block got through."""

import argparse
import json
from collections import deque
from pathlib import Path

import gymnasium as gym
import numpy as np
from pacts_core.inference import load_policy
from sim_bridge.envs.push_barrier import transit_start_options
from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES
from tqdm import tqdm

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

DEBOUNCE = 2  # readings, as the planner's ExecutorConfig.debounce


def recovery_chain(env, policies, seed: int, close_at: int, max_steps: int,
                   max_recoveries: int = 3, execute_steps: int = 8, block: str = "t") -> dict:
    names = list(env.unwrapped.predicate_names)
    barrier, through = (names.index(a) for a in ("(barrier_open)", f"(through {block})"))
    obs, info = env.reset(seed=seed, options=transit_start_options(block, seed))
    history = deque([obs] * 2, maxlen=2)
    row = {"seed": seed, "closed": False, "seen_at": None, "reopened": []}
    transit = f"push_through_{block}"
    skill, run, steps = transit, 0, 0

    def done() -> bool:
        return steps >= max_steps or bool(info["predicates"][through])

    while not done():
        actions, beliefs = policies[skill].sample(np.stack(history), seed=seed * 100_003 + steps)
        for k in range(execute_steps):
            obs, _, _, _, info = env.step(actions[k])
            history.append(obs)
            steps += 1
            if steps == close_at:
                row["closed"] = env.unwrapped.perturb("close_barrier")[0]
                obs, info = env.unwrapped.observe()
                history[-1] = obs
            if done():
                break
            if k > 0:  # one reading per sample, its row 0: what the planner debounces
                continue
            # push_through hands over when it believes the barrier closed, open_barrier when it
            # believes it open.
            wanted_open = skill == "open_barrier"
            run = run + 1 if (beliefs[0][barrier] >= 0.5) == wanted_open else 0
            if run >= DEBOUNCE and (wanted_open or len(row["reopened"]) < max_recoveries):
                if wanted_open:
                    row["reopened"].append(bool(info["predicates"][barrier]))
                elif row["seen_at"] is None:
                    row["seen_at"] = steps
                skill, run = (transit if wanted_open else "open_barrier"), 0
                break
    row.update(steps=steps, through=bool(info["predicates"][through]))
    return row


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("models", type=Path,
                        help="folder with open_barrier/ and push_through_<block>/")
    parser.add_argument("--block", choices=BLOCK_NAMES, default="t")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=10_000)
    parser.add_argument("--close-at", type=int, default=30, help="steps into the transit")
    parser.add_argument("--max-steps", type=int, default=1000, help="per start, all skills")
    parser.add_argument("--max-recoveries", type=int, default=3)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    policies = {s: load_policy(args.models / s, compile="trace")
                for s in ("open_barrier", f"push_through_{args.block}")}
    env = gym.make("PACTS/PushBarrier-v0", max_episode_steps=args.max_steps + 16)
    rows = []
    for seed in tqdm(range(args.first_seed, args.first_seed + args.seeds), desc="recovery"):
        rows.append(recovery_chain(env, policies, seed, args.close_at, args.max_steps,
                                   args.max_recoveries, block=args.block))
        print(json.dumps(rows[-1]), flush=True)
    landed = [r for r in rows if r.get("closed")]
    summary = {"starts": len(rows), "closings_landed": len(landed),
               "seen": sum(r["seen_at"] is not None for r in landed),
               "open_barrier_runs": sum(len(r["reopened"]) for r in landed),
               "open_barrier_stopped_with_barrier_open": sum(sum(r["reopened"]) for r in landed),
               "barrier_open_at_last_handover": sum(bool(r["reopened"] and r["reopened"][-1])
                                                    for r in landed),
               "through": sum(r["through"] for r in landed)}
    print(json.dumps(summary), flush=True)
    if args.json:
        args.json.write_text(json.dumps({"summary": summary, "starts": rows}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
