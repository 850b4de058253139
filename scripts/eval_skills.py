"""Evaluates each learned skill alone from 20 seeded starts where it applies.

    .venv/bin/python -P scripts/eval_skills.py --env cube_packing models/cube_packing --json o.json
    .venv/bin/python -P scripts/eval_skills.py --env push_barrier models/push_barrier
    .venv/bin/python -P scripts/eval_skills.py --env robosuite_pick_place \
        models/robosuite_pick_place

Cube packing, pack_<c>: c is not packed, the gripper is empty at its start pose, and a seeded
random subset of the other cubes is already packed. PushBarrier: open_barrier from a fresh
scene; push_through_<b> with the barrier open, the block on the start side and the other one, at
random, already aligned; align_<b> from `through` starts (the block just past the gap).
robosuite PickPlace, pick_place_<o>: o in the start bin, the arm at home, each other object in
its own bin with probability 1/2 (--start full: all in the start bin, as a composed goal starts).

With --chains N, the skills instead run one after another from a fresh scene (seeds
--first-seed, +1, ...), each ending on its own beliefs, the arm going home after every attempt
and a failed skill retried up to 3 times, as the planner does: composition offline, without
ROS. Cube packing: all four cubes in a seeded random order. robosuite PickPlace: compose-eval's
15 goals in turn, in the order the planner node plans them; --first-seed 1 --chains 15 meets
the scenes of compose-eval's goals without a perturbation (the bridge draws seed k for the
k-th goal).

With --perturb KIND --perturb-at STEP, the perturbation is applied STEP steps into every episode
and the report says in how many it landed, in how many the skill's beliefs still held the old
values just before it, and in how many of those they then followed the oracle on the atoms it
flipped (2 steps in a row), e.g. --perturb close_barrier for align_t. A STEP that is a multiple
of --execute-steps lands on a chunk boundary (the next chunk sees it at once); others land
mid-chunk, and the rest of that chunk's beliefs are stale.
"""

import argparse
import json
from functools import cache
from pathlib import Path

import gymnasium as gym
import numpy as np
from pacts_core.evaluation.skill_eval import evaluate_skill, run_skill_chain
from pacts_core.inference import load_policy
from pacts_core.planning import PlanningProblem
from pacts_core.planning.planner import Planner
from pacts_ros.compose_eval import all_goals, goal_text
from pacts_ros.nodes.planner_node import parse_skills, step_order
from pacts_ros.paths import shared_file
from sim_bridge.envs.push_barrier import skill_starts as push_barrier_skills
from tqdm import tqdm

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

COLORS = ("red", "green", "blue", "yellow")
PICK_PLACE_OBJECTS = ("milk", "bread", "cereal", "can")


def cube_skills():
    """skill -> (effects that end it, reset options for a seed)."""
    def starts(color):
        def options(seed: int) -> dict:
            rng = np.random.default_rng(seed)
            return {"packed": [c for c in COLORS if c != color and rng.random() < 0.5]}
        return options

    return {f"pack_{c}": ({f"(packed {c})": True, "(gripper_empty)": True,
                           f"(holding {c})": False}, starts(c)) for c in COLORS}


def pick_place_skills(start: str = "scene"):
    """pick_place_<object>: the object in the start bin, each other one in its own bin with
    probability 1/2; with `start` "full", all four in the start bin (a composed goal's start)."""
    def starts(name):
        def options(seed: int) -> dict:
            if start == "full":
                return {"in_bin": []}
            rng = np.random.default_rng(seed)
            return {"in_bin": [o for o in PICK_PLACE_OBJECTS if o != name and rng.random() < 0.5]}
        return options

    return {f"pick_place_{o}": ({f"(in_bin {o})": True, "(gripper_empty)": True,
                                 f"(grasped {o})": False}, starts(o)) for o in PICK_PLACE_OBJECTS}


ENVS = {
    "cube_packing": ("PACTS/CubePacking-v0", cube_skills, 200),
    "push_barrier": ("PACTS/PushBarrier-v0", push_barrier_skills, 800),
    "robosuite_pick_place": ("PACTS/RobosuitePickPlace-v0", pick_place_skills, 400),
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
    parser.add_argument("--chains", type=int, help="run N seeded 4-cube chains instead")
    parser.add_argument("--perturb", metavar="KIND", help="a perturbation of the env, mid-episode")
    parser.add_argument("--perturb-at", type=int, default=40, help="steps into each episode")
    parser.add_argument("--start", choices=["scene", "full", "closed"], default="scene",
                        help="robosuite_pick_place: full puts every object in the start bin; "
                        "push_barrier: closed starts the align skills with the barrier closed")
    parser.add_argument("--stop-on", choices=["oracle", "beliefs"], default="oracle",
                        help="end an episode when the oracle shows the effects, or, as the "
                        "planner does, when the skill's own beliefs do (then the arm goes "
                        "home, where the env has a home motion, and the oracle judges)")
    parser.add_argument("--hold", type=int, default=2,
                        help="steps the oracle must show the effects to end an episode (with "
                        "--stop-on beliefs: samples running whose beliefs show them, as the "
                        "planner's debounce counts); beliefs are scored up to there (over the "
                        "graph the planner takes an effect about 9 steps after the simulator, "
                        "so --hold 10 scores the window it reads)")
    parser.add_argument("--belief-samples", type=int, default=1,
                        help="joint samples per decision whose beliefs are averaged (the skill "
                        "node's belief_samples); the actions are the first sample's")
    parser.add_argument("--threshold", type=float, default=0.5,
                        help="--stop-on beliefs: a belief >= this shows an atom true (the "
                        "planner's threshold)")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    if not 0.0 < args.threshold < 1.0:
        parser.error(f"--threshold must lie in (0, 1), got {args.threshold}")
    if args.hold < 1:
        parser.error(f"--hold must be >= 1 step, got {args.hold}")
    if args.belief_samples < 1:
        parser.error(f"--belief-samples must be >= 1, got {args.belief_samples}")
    env_id, skills_of, max_steps = ENVS[args.env]
    allowed = {"robosuite_pick_place": ("scene", "full"), "push_barrier": ("scene", "closed")}
    if args.start not in allowed.get(args.env, ("scene",)):
        parser.error(f"--start {args.start} does not apply to --env {args.env}")
    skills = skills_of(args.start) if args.env in allowed else skills_of()
    if args.chains:
        if args.env not in CHAIN_ORDERS or args.skills or args.perturb or args.start != "scene":
            parser.error(f"--chains needs --env {' or '.join(CHAIN_ORDERS)} and runs all the "
                         "skills from a fresh scene (no --skills, --perturb or --start)")
        return eval_chains(args, env_id, skills, max_steps)
    if args.perturb and args.perturb_at < 1:
        parser.error(f"--perturb-at must be >= 1 step, got {args.perturb_at}")
    perturb = (args.perturb_at, args.perturb) if args.perturb else None
    unknown = sorted(set(args.skills or []) - set(skills))
    if unknown:
        parser.error(f"unknown skills {unknown}; {args.env} has {sorted(skills)}")
    results = []
    for skill in args.skills or skills:
        effects, options = skills[skill]
        policy = load_policy(args.models / skill, compile="trace")
        policy.set_belief_samples(args.belief_samples)
        seeds = list(range(args.first_seed, args.first_seed + args.seeds))
        result = evaluate_skill(env_id, policy, effects, seeds, options,
                                max_steps=args.max_steps or max_steps,
                                execute_steps=args.execute_steps, perturb=perturb,
                                hold=args.hold, stop_on_beliefs=args.stop_on == "beliefs",
                                threshold=args.threshold)
        print(json.dumps(result), flush=True)
        results.append(result)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


def cube_chain(index: int, seed: int) -> list[str]:
    """All four pack skills in a seeded random order."""
    return [f"pack_{COLORS[i]}" for i in np.random.default_rng(seed).permutation(4)]


@cache
def pick_place_planner() -> tuple[PlanningProblem, Planner, dict[str, str]]:
    """The planner node's planner for the launch file's domain and skills, and action -> skill."""
    skills = parse_skills("config/robosuite_pick_place_skills.yaml")
    problem = PlanningProblem.from_files(shared_file("pddl/robosuite_pick_place/domain.pddl"),
                                         shared_file("pddl/robosuite_pick_place/problem.pddl"))
    skill_of = {problem.action(spec["action"]).name: s for s, spec in skills.items()}
    planner = Planner(problem=problem, actions=list(skill_of),
                      step_order=[skills[s]["action"] for s in step_order(skills)])
    return problem, planner, skill_of


def pick_place_chain(index: int, seed: int) -> list[str]:
    """compose-eval's goal `index` (mod 15: every non-empty subset of the objects), its skills
    in the order the planner node plans them."""
    problem, planner, skill_of = pick_place_planner()
    goals = all_goals("robosuite_pick_place")
    goal = problem.parse_goal(goal_text(goals[index % len(goals)], "robosuite_pick_place"))
    return [skill_of[step.name] for step in planner.plan(problem.initial_state, goal)]


CHAIN_ORDERS = {"cube_packing": cube_chain, "robosuite_pick_place": pick_place_chain}


def eval_chains(args, env_id: str, skills: dict, max_steps: int) -> int:
    policies = {s: load_policy(args.models / s, compile="trace") for s in skills}
    for policy in policies.values():
        policy.set_belief_samples(args.belief_samples)
    effects = {s: skills[s][0] for s in skills}
    env = gym.make(env_id)
    chains = []
    seeds = range(args.first_seed, args.first_seed + args.chains)
    for index, seed in enumerate(tqdm(seeds, desc="chains")):
        order = CHAIN_ORDERS[args.env](index, seed)
        chains.append(run_skill_chain(env, policies, effects, order, seed,
                                      max_steps=args.max_steps or max_steps,
                                      execute_steps=args.execute_steps))
        print(json.dumps(chains[-1]), flush=True)
    env.close()
    tries = [n for c in chains for n in c["attempts"].values()]
    summary = {"chains": len(chains),
               "success_rate": float(np.mean([c["success"] for c in chains])),
               "first_try_rate": float(np.mean([n == 1 for n in tries])),
               "failed_skills": [c["failed"] for c in chains if not c["success"]]}
    print(json.dumps(summary), flush=True)
    if args.json:
        args.json.write_text(json.dumps({"summary": summary, "chains": chains}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
