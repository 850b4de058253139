"""The main job: the composed cube-packing demo over the ROS graph.

Brings the stack up (sim_bridge_node, four skill nodes, planner_node), asks /planner/set_goal
for a goal no demonstration shows, unpacks a cube once the planner has packed it, shows the
progress, and leaves a rerun .rrd and a rosbag2 MCAP of the run.

    pacts-demo [--goal "(and (packed red) (packed yellow))"] [--perturb "unpack red"]
"""

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from ros2_verbs.discovery import use_safe_defaults

from pacts_ros.paths import shared_file
from pacts_ros.perturbations import PERTURBATIONS, PerturbationSchedule

SCENARIOS = {
    "cube_packing": dict(
        launch="launch/cube_packing.launch.yaml",
        skills=["pack_red", "pack_green", "pack_blue", "pack_yellow"],
        goal="(and (packed red) (packed yellow))",
        perturb_object="red",  # the object PERTURBATIONS' rule undoes
    ),
    "push_barrier": dict(
        launch="launch/push_barrier.launch.yaml",
        skills=["open_barrier", "push_through_t", "push_through_l", "align_t", "align_l"],
        goal="(and (aligned t) (aligned l))",
        perturb_object="t",
    ),
    "robosuite_pick_place": dict(
        launch="launch/robosuite_pick_place.launch.yaml",
        skills=["pick_place_milk", "pick_place_bread", "pick_place_cereal", "pick_place_can"],
        goal="(and (in_bin milk) (in_bin bread))",  # the two best skills (MODEL_CARD.md)
        perturb_object="bread",
    ),
}
SETTLE_S = 2.0  # the way home (30 steps at 20 Hz) and the cubes coming to rest
BAG_TOPICS = [
    "/observation",
    "/action",
    "/oracle/predicates",
    "/planner/status",
    "/planner/symbolic_state",
    "/diagnostics",
]


def goal_atoms(goal: str) -> list[str]:
    """The positive atoms of a conjunctive goal, e.g. ['(packed red)', '(packed yellow)']."""
    return [f"({a.strip()})" for a in re.findall(r"\(\s*((?!and\b|not\b)[^()]+)\)", goal)]


def start_stack(launch: str, arguments: list[str], log: Path) -> subprocess.Popen:
    """Launch the stack on loopback and a domain of its own unless the user chose (this
    process's client then joins the same domain)."""
    use_safe_defaults()
    cmd = [
        sys.executable,
        "-P",
        "-m",
        "ros2_verbs.cli",
        "launch",
        str(shared_file(launch)),
        *arguments,
    ]
    return subprocess.Popen(
        cmd, stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True
    )


def stop_stack(stack: subprocess.Popen, timeout: float = 30.0) -> int:
    if stack.poll() is None:
        stack.send_signal(signal.SIGINT)
        try:
            stack.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(stack.pid, signal.SIGKILL)
            stack.wait()
    return stack.returncode


def progress_line(client, run) -> str:
    status = client.status
    from pacts_ros.graph_client import STATE_NAMES

    plan = " ".join(status.plan) if status is not None else ""
    step = (
        f"{min(status.step + 1, len(status.plan))}/{len(status.plan)}"
        if status and status.plan
        else "-"
    )
    skill = (status.active_skill if status is not None else "") or "-"
    return (
        f"[{client.now():6.1f} s] {STATE_NAMES.get(run.state, run.state):<9} step {step:<5} "
        f"skill {skill:<12} replans {run.replans}  plan: {plan}"
        f"  | {run.message}"
    )


def run_demo(
    env: str,
    goal: str,
    perturb: bool,
    out: Path,
    timeout: float,
    seed: int,
    record: bool = True,
    launch_args: list[str] = (),
    perturb_command: str | None = None,
) -> dict:
    """With `perturb`, the env's perturbation rule runs; `perturb_command` is sent in place of
    its command."""
    import rclpy

    from pacts_ros.graph_client import GraphClient, init_client_context
    from pacts_ros.recording import RunRecording

    scenario = SCENARIOS[env]
    out.mkdir(parents=True, exist_ok=True)
    bag_path = out / "bag"
    if bag_path.exists():
        import shutil

        shutil.rmtree(bag_path)
    stack = start_stack(scenario["launch"], [f"seed:={seed}", *launch_args], out / "launch.log")
    print(f"stack starting (log: {out / 'launch.log'})", flush=True)
    init_client_context()
    recording = RunRecording(out / "run.rrd", "pacts_demo") if record else None
    client = GraphClient(
        scenario["skills"],
        recording=recording,
        bag_path=str(bag_path) if record else None,
        bag_topics=BAG_TOPICS,
    )
    result: dict = {}
    try:
        client.wait_until_ready(timeout=180.0)
        print(f"stack ready after {client.now():.1f} s", flush=True)
        run = client.set_goal(goal)
        print(
            f"goal {goal}: {'accepted' if run.accepted else 'refused'}; plan {run.plan}; "
            f"{run.message}",
            flush=True,
        )
        last_line = ""
        schedule = PerturbationSchedule(PERTURBATIONS[env], [scenario["perturb_object"]],
                                        command=perturb_command) if perturb else None
        deadline = time.monotonic() + timeout
        while run.accepted and run.ended_at is None and time.monotonic() < deadline:
            said = schedule and schedule.step(client.oracle, client.symbolic, client.perturb,
                                              time.monotonic())
            if said:
                print(f"[{client.now():6.1f} s] PERTURB: {said}", flush=True)
            line = progress_line(client, run)
            if line.split("]", 1)[1] != last_line:
                print(line, flush=True)
                last_line = line.split("]", 1)[1]
            time.sleep(0.1)
        client.go_home()
        time.sleep(SETTLE_S)
        result = run.summary()
        result["perturbation_seen"] = bool(schedule and schedule.flipped
                                           and run.saw_after_perturbation(schedule.flipped))
        end = run.ended_at or time.monotonic()
        result["skill_rate_hz"] = round(client.skill_rate_hz(run.first_action_at or end, end), 1)
        result["oracle_at_end"] = sorted(a for a, v in client.oracle.items() if v)
        result["goal_holds_in_oracle"] = all(client.oracle.get(a, False) for a in goal_atoms(goal))
        if run.ended_at is None:
            result["result"] = "TIMEOUT"
    finally:
        client.close()
        if recording is not None:
            recording.close()
        rclpy.try_shutdown()
        result["stack_exit_code"] = stop_stack(stack)
    result["recordings"] = {"rerun": str(out / "run.rrd"), "bag": str(bag_path)} if record else {}
    (out / "summary.json").write_text(json.dumps(result, indent=2))
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--env", choices=sorted(SCENARIOS), default="cube_packing")
    parser.add_argument("--goal", help="PDDL goal (default: the scenario's)")
    parser.add_argument(
        "--perturb",
        help="the command sent instead of the env's perturbation, at the same moment "
        "(pacts_ros/perturbations.py); 'none' to skip",
    )
    parser.add_argument("--out", type=Path, default=Path("outputs/demo"))
    parser.add_argument("--timeout", type=float, default=240.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--separate-processes", action="store_true",
                        help="one process per node (default: all nodes in one container)")
    parser.add_argument(
        "launch_args",
        nargs="*",
        metavar="NAME:=VALUE",
        help="launch arguments, e.g. models:=path/to/checkpoints",
    )
    args = parser.parse_args(argv)
    scenario = SCENARIOS[args.env]
    result = run_demo(
        args.env,
        args.goal or scenario["goal"],
        args.perturb != "none",
        args.out / args.env,
        args.timeout,
        args.seed,
        launch_args=[f"container:={'false' if args.separate_processes else 'true'}",
                     *args.launch_args],
        perturb_command=None if args.perturb in (None, "none") else args.perturb,
    )
    print(json.dumps(result, indent=2))
    ok = result.get("result") == "SUCCEEDED" and result.get("goal_holds_in_oracle")
    return 0 if ok and result.get("stack_exit_code") == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
