"""`pacts compose-eval`: zero-shot composition over the ROS graph, with and without perturbations.

Every non-empty subset of the env's objects is a goal (no demonstration handles a subset
alone: cubes packed, robosuite objects in their bins, PushBarrier blocks aligned); each runs
through /planner/set_goal on one running stack, the simulator and the planner's symbolic
state reset between goals. With perturbations, the first goal object taken as done is undone
again (`unpack <cube>`, `knock <object>`; with a single-object goal the planner usually ends
first; PushBarrier closes the barrier 2 s into the first transit; the report counts the
perturbations that landed).
"""

import argparse
import itertools
import json
import random
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from pacts_ros.perturbations import PERTURBATIONS, PerturbationSchedule

# env -> its objects, the atom a goal asks for of each, and the seconds a four-object goal
# with one perturbation needs on a loaded machine (its perturbation: PERTURBATIONS[env]).
TASKS = {
    "cube_packing": dict(objects=("red", "green", "blue", "yellow"), atom="(packed {})",
                         title="cube packing", timeout_s=90.0),
    "robosuite_pick_place": dict(objects=("milk", "bread", "cereal", "can"), atom="(in_bin {})",
                                 title="robosuite PickPlace, Panda arm", timeout_s=240.0),
    "push_barrier": dict(objects=("t", "l"), atom="(aligned {})", title="PushBarrier",
                         timeout_s=240.0),
}


def all_goals(env: str = "cube_packing") -> list[tuple[str, ...]]:
    objects = TASKS[env]["objects"]
    return [c for n in range(1, len(objects) + 1) for c in itertools.combinations(objects, n)]


def goal_text(objects: tuple[str, ...], env: str = "cube_packing") -> str:
    atoms = " ".join(TASKS[env]["atom"].format(o) for o in objects)
    return atoms if len(objects) == 1 else f"(and {atoms})"


def run_goal(client, colors, perturb: bool, rng: random.Random, timeout: float,
             env: str = "cube_packing") -> dict:
    from pacts_ros.demo import SETTLE_S
    from pacts_ros.graph_client import Trigger

    client.reset_sim()
    client.call(client.reset_state_client, Trigger.Request())
    time.sleep(0.3)  # one oracle reading of the fresh scene
    atom = TASKS[env]["atom"]
    run = client.set_goal(goal_text(colors, env))
    schedule = PerturbationSchedule(PERTURBATIONS[env], colors, rng) if perturb else None
    deadline = time.monotonic() + timeout
    # When the simulator first shows each goal atom, and when the planner's state first does.
    sensed: dict[str, float] = {}
    believed: dict[str, float] = {}
    while run.accepted and run.ended_at is None and time.monotonic() < deadline:
        _note_first(sensed, client.oracle, colors, atom)
        _note_first(believed, client.symbolic, colors, atom)
        if schedule:  # a perturbation dropped (too late for this goal) counts as not landed
            schedule.step(client.oracle, client.symbolic, client.perturb, time.monotonic())
        time.sleep(0.05)
    client.go_home()
    settled = time.monotonic() + SETTLE_S
    # the planner's last state and an object let go as the goal ended arrive meanwhile
    while time.monotonic() < settled:
        _note_first(sensed, client.oracle, colors, atom)
        _note_first(believed, client.symbolic, colors, atom)
        time.sleep(0.05)
    summary = run.summary()
    end = run.ended_at or time.monotonic()
    summary["skill_rate_hz"] = round(client.skill_rate_hz(run.first_action_at or end, end), 1)
    summary["goal_holds_in_oracle"] = all(client.oracle.get(atom.format(c)) for c in colors)
    summary["success"] = run.succeeded and summary["goal_holds_in_oracle"]
    summary["cubes"] = len(colors)
    summary["perturbed"] = perturb
    summary["perturbation_seen"] = (
        run.saw_after_perturbation(schedule.flipped) if run.perturbations else None
    )
    summary["timed_out"] = run.ended_at is None
    # < 0: the planner took the atom before the simulator showed it
    summary["belief_lag_s"] = [round(believed[a] - sensed[a], 2)
                               for a in sorted(believed) if a in sensed]
    if run.ended_at is None:
        client.call(client.cancel_client, Trigger.Request())
    return summary


def _note_first(first: dict[str, float], values: dict[str, bool], colors, atom: str) -> None:
    now = time.monotonic()
    for c in colors:
        if values.get(atom.format(c)):
            first.setdefault(atom.format(c), now)


def report(rows: list[dict], seeds: int, wall_s: float, env: str = "cube_packing") -> str:
    task = TASKS[env]
    lines = [
        f"# Zero-shot composition over the ROS graph ({task['title']})",
        "",
        f"All {len(all_goals(env))} non-empty subsets of {', '.join(task['objects'])} x "
        f"{seeds} seed(s), each goal sent to /planner/set_goal of one running stack "
        f"(sim_bridge_node, the skill nodes, planner_node); {len(rows)} goals in "
        f"{wall_s / 60:.1f} min. Success = the planner reports SUCCEEDED and the simulator's "
        f"oracle agrees that every goal atom {task['atom'].format('o')} holds; the perturbation "
        f"is {PERTURBATIONS[env].describe()}",
        "",
        "| condition | goals | success | mean replans | mean time (s) "
        "| goal -> first action (ms, median) | skill actions / s (median) "
        "| perturbations landed | seen and recovered "
        "| goal atom: simulator -> planner (s, median) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for perturbed in (False, True):
        part = [r for r in rows if r["perturbed"] == perturbed]
        if not part:
            continue
        success = np.mean([r["success"] for r in part])
        firsts = [r["goal_to_first_action_ms"] for r in part if r["goal_to_first_action_ms"]]
        lags = [lag for r in part for lag in r.get("belief_lag_s", [])]
        lines.append(
            f"| {'with perturbation' if perturbed else 'no perturbation'} | {len(part)} | "
            f"{success:.1%} | {np.mean([r['replans'] for r in part]):.2f} | "
            f"{np.mean([r['seconds'] for r in part]):.1f} | "
            f"{np.median(firsts) if firsts else float('nan'):.0f} | "
            f"{np.median([r.get('skill_rate_hz', np.nan) for r in part]):.1f} | "
            f"{sum(bool(r['perturbations']) for r in part)} | "
            f"{sum(bool(r['perturbation_seen']) and r['success'] for r in part)} | "
            f"{np.median(lags) if lags else float('nan'):.2f} |"
        )
    lines += ["", "| goal | perturbed | result | replans | seconds |", "|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| `{r['goal']}` | {'yes' if r['perturbed'] else 'no'} | "
            f"{'ok' if r['success'] else r['result'] + ': ' + r['message'][:80]} | "
            f"{r['replans']} | {r['seconds']} |"
        )
    return "\n".join(lines) + "\n"


def run_compose_eval(args: argparse.Namespace) -> int:
    import rclpy

    from pacts_ros.demo import SCENARIOS, start_stack, stop_stack
    from pacts_ros.graph_client import GraphClient, Trigger, init_client_context

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scenario = SCENARIOS[args.env]
    stack = start_stack(
        scenario["launch"], ["camera:=false", "container:=true", *args.launch_args],
        out / "launch.log"
    )
    init_client_context()
    client = GraphClient(scenario["skills"])
    client.reset_state_client = client.create_client(Trigger, "/planner/reset_state")
    rows: list[dict] = []
    start = time.monotonic()
    try:
        client.wait_until_ready(timeout=240.0)
        goals = all_goals(args.env)[: args.limit] if args.limit else all_goals(args.env)
        conditions = [False, True] if args.perturb == "both" else [args.perturb == "yes"]
        jobs = [(g, p, s) for s in range(args.seeds) for p in conditions for g in goals]
        rng = random.Random(args.seed)
        for colors, perturb, _ in tqdm(jobs, desc="compose-eval"):
            rows.append(run_goal(client, colors, perturb, rng,
                                 args.timeout or TASKS[args.env]["timeout_s"], args.env))
            (out / "results.json").write_text(json.dumps(rows, indent=2))
    finally:
        client.close()
        rclpy.try_shutdown()
        exit_code = stop_stack(stack)
    text = report(rows, args.seeds, time.monotonic() - start, args.env)
    text += f"\nStack shut down with exit code {exit_code}.\n"
    (out / "report.md").write_text(text)
    print(text)
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("compose-eval", help="composition success over the ROS graph")
    parser.add_argument("--out", default="outputs/compose_eval",
                        help="folder for report.md, results.json and the stack's logs")
    parser.add_argument("--env", choices=sorted(TASKS), default="cube_packing",
                        help="the stack to compose (its launch file and objects)")
    parser.add_argument("--seeds", type=int, default=1,
                        help="repetitions of the goals (15 for four objects)")
    parser.add_argument("--seed", type=int, default=0, help="seeds the perturbation choices")
    parser.add_argument("--perturb", choices=["no", "yes", "both"], default="both",
                        help="undo the first goal object taken as done: never, always, or both")
    parser.add_argument("--timeout", type=float, default=0.0,
                        help="seconds per goal (default: the env's, 90 for cube packing)")
    parser.add_argument("--limit", type=int, default=0, help="only the first N goals (smoke runs)")
    parser.add_argument("launch_args", nargs="*", metavar="NAME:=VALUE",
                        help="arguments of the env's launch file")
    parser.set_defaults(func=run_compose_eval)
