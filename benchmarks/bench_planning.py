"""Plan, replan and effect-check latency for the shipped domains and a 12-cube variant.

Run: .venv/bin/python benchmarks/bench_planning.py [--repeats N]

Baselines, run in the same process on the same states:
  - "UP per call": what an adapter without precompilation does on every replan (clone the
    problem, set the state and goal, run UP's negative-conditions remover, solve with pyperplan);
  - "Fast Downward": our planner with the fast-downward engine (a subprocess per plan).
Targets: replan <= 10 ms median in process for the shipped domains; an effect
check <= 0.2 ms.
"""

import argparse
import random
import statistics
import time
from pathlib import Path

from pacts_core.planning.config import ExecutorConfig
from pacts_core.planning.executor import Executor
from pacts_core.planning.monitor import monitor_plan
from pacts_core.planning.planner import Planner
from pacts_core.planning.problem import PlanningProblem
from tqdm import tqdm
from unified_planning.engines import CompilationKind
from unified_planning.engines.compilers import NegativeConditionsRemover
from unified_planning.shortcuts import OneshotPlanner, get_environment

PDDL = Path(__file__).resolve().parents[1] / "pddl"
CASES = {  # name -> (domain folder, problem file, shipped: held to the latency target)
    "cube_packing (4 cubes)": ("cube_packing", "problem.pddl", True),
    "push_barrier": ("push_barrier", "problem.pddl", True),
    "cube_packing (12 cubes)": ("cube_packing", "problem_12_cubes.pddl", False),
}
REPLAN_TARGET_MS = 10.0
EFFECT_TARGET_MS = 0.2
FD_REPEATS = 5  # each Fast Downward call starts a process (~0.1-0.3 s)


def median_ms(fn, args_list) -> float:
    times = []
    for args in args_list:
        start = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def sensed_states(problem: PlanningProblem, rng: random.Random, n: int) -> list[frozenset]:
    """States a replan starts from: a random part of the goal achieved (never all of it)."""
    goal_atoms = sorted(problem.goal.true)
    states = []
    while len(states) < n:
        done = {a for a in goal_atoms if rng.random() < 0.5}
        if len(done) == len(goal_atoms):
            continue  # the goal holds: no planning happens
        if problem.domain_name == "push_barrier" and done:
            done |= {"(barrier_open)"} | {a.replace("aligned", "through") for a in done}
        states.append(frozenset(problem.initial_state | done))
    return states


class UpPerCall:
    """The baseline adapter: compile and solve from scratch on every call."""

    def __init__(self, problem: PlanningProblem):
        self.problem = problem
        self.engine = OneshotPlanner(name="pyperplan")

    def plan(self, state, goal):
        p = self.problem.up_grounded.clone()
        for atom in self.problem.atoms:
            p.set_initial_value(self.problem.up_fluent(atom), atom in state)
        p.clear_goals()
        for atom in sorted(goal.true):
            p.add_goal(self.problem.up_fluent(atom))
        compiled = NegativeConditionsRemover().compile(
            p, CompilationKind.NEGATIVE_CONDITIONS_REMOVING).problem
        return self.engine.solve(compiled).plan


class IdleSkill:
    """A skill handle that reports nothing new: measures the executor's own tick cost."""

    def __init__(self, beliefs):
        self._beliefs = beliefs

    def start(self) -> None: ...

    def stop(self) -> None: ...

    def beliefs(self):
        return self._beliefs


def tick_ms(problem: PlanningProblem, repeats: int) -> float:
    skills = {a.replace("(", "").replace(")", "").replace(" ", "_"): a for a in problem.actions}
    beliefs = {a: float(a in problem.initial_state) for a in problem.atoms}
    handles = {s: IdleSkill(beliefs) for s in skills}
    executor = Executor(problem=problem, skills=skills, handles=handles,
                        config=ExecutorConfig(skill_timeout_s=1e9))
    executor.set_goal(problem.goal.text)
    executor.tick(0.0)  # starts the first skill
    return median_ms(executor.tick, [(1e-3 * i,) for i in range(1, repeats + 1)])


def bench(name: str, folder: str, problem_file: str, repeats: int, rng: random.Random) -> dict:
    domain, problem_path = PDDL / folder / "domain.pddl", PDDL / folder / problem_file
    start = time.perf_counter()
    problem = PlanningProblem.from_files(domain, problem_path)
    load_ms = 1e3 * (time.perf_counter() - start)
    start = time.perf_counter()
    planner = Planner(problem=problem)
    first = planner.plan(problem.initial_state, problem.goal)
    setup_ms = 1e3 * (time.perf_counter() - start)
    states = sensed_states(problem, rng, repeats)
    goal = problem.goal
    replan = median_ms(planner.plan, [(s, goal) for s in states])
    baseline = UpPerCall(problem)
    per_call = median_ms(baseline.plan, [(s, goal) for s in states])
    fast_downward = Planner(problem=problem, engine="fast-downward")
    fd = median_ms(fast_downward.plan, [(s, goal) for s in states[:FD_REPEATS]])
    action = first[0]
    effect = median_ms(lambda: [action.effects_hold(s) for s in states], [()]) / len(states)
    monitor = median_ms(monitor_plan, [(first, goal)] * repeats)
    return {"case": name, "load": load_ms, "setup+first plan": setup_ms, "replan": replan,
            "UP per call": per_call, "fast-downward": fd, "effect check": effect,
            "monitor": monitor, "tick": tick_ms(problem, repeats), "plan length": len(first)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200, help="states per measurement")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    get_environment().credits_stream = None
    rng = random.Random(args.seed)
    rows = [bench(name, folder, file, args.repeats, rng)
            for name, (folder, file, _) in tqdm(CASES.items(), desc="domains")]
    print(f"\nmedian latency in ms over {args.repeats} sensed states (Fast Downward: "
          f"{FD_REPEATS}); ratio = baseline / ours")
    header = ("case", "load", "setup+first plan", "replan", "UP per call", "fast-downward",
              "effect check", "monitor", "tick")
    print(" | ".join(f"{h:>22}" if i == 0 else f"{h:>16}" for i, h in enumerate(header)))
    for row in rows:
        cells = [f"{row['case']:>22}"] + [f"{row[h]:16.4f}" for h in header[1:]]
        print(" | ".join(cells))
    print()
    failed = False
    for row, (_, _, shipped) in zip(rows, CASES.values(), strict=True):
        print(f"{row['case']}: {row['plan length']} steps; replan is "
              f"{row['UP per call'] / row['replan']:.1f}x faster than UP per call, "
              f"{row['fast-downward'] / row['replan']:.0f}x faster than Fast Downward")
        if shipped:
            ok = row["replan"] <= REPLAN_TARGET_MS and row["effect check"] <= EFFECT_TARGET_MS
            failed |= not ok
            print(f"  target replan <= {REPLAN_TARGET_MS} ms, effect check <= "
                  f"{EFFECT_TARGET_MS} ms: {'met' if ok else 'MISSED'}")
    if failed:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
