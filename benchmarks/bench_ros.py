"""The stack on real rclpy (rmw_fastrtps_cpp): transport, start-up, goal latency, skill rate.

Run: .venv/bin/python -P benchmarks/bench_ros.py [--count N] [--out docs/results/ros_bench.json]
     .venv/bin/python -P benchmarks/bench_ros.py --stack robosuite_pick_place --no-transport \
         --out docs/results/ros_bench_robosuite.json

1. Transport: one-way latency and throughput of 1 KB and 100 KB messages
   (sensor_msgs/CompressedImage, CLOCK_MONOTONIC in the header: one clock for both processes)
   from a publisher process to a subscriber here; baseline in the same command: the same bytes
   over a multiprocessing pipe between the same two kinds of process.
2. Start-up of a composed stack (--stack: cube packing by default, or robosuite PickPlace with
   the Panda arm) until a client sees /planner/set_goal and every skill's ~/enable: six
   processes (container:=false) against the two component containers (container:=true), on
   the same machine in one command.
3. On both: goal call -> first /action message, and the skill loop rate at the robot: control
   steps per second that ran a skill's row rather than a held command, from sim_bridge's
   /diagnostics, over the seconds a skill ran (the env runs at 20 Hz).
Targets: goal -> first action <= 200 ms, stack ready <= 12 s in a container, skill loop
>= 20 Hz for cube packing; skill loop >= 10 Hz for robosuite.
"""

import argparse
import json
import multiprocessing as mp
import os
import statistics
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from pacts_ros.demo import start_stack, stop_stack
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros2_verbs.discovery import use_safe_defaults
from sensor_msgs.msg import CompressedImage
from std_srvs.srv import SetBool, Trigger
from tqdm import tqdm

from pacts_interfaces.msg import ActionChunk, PlanStatus
from pacts_interfaces.srv import SetGoal

REPO = Path(__file__).resolve().parents[1]
SIZES = {"1 KB": 1024, "100 KB": 100 * 1024}
# stack -> its launch file, its skills and the goals timed on it (one skill each)
STACKS = {
    "cube_packing": dict(
        launch="cube_packing.launch.yaml",
        skills=["pack_red", "pack_green", "pack_blue", "pack_yellow"],
        goals=["(packed red)", "(packed blue)", "(packed yellow)"], goal_timeout_s=60.0),
    "robosuite_pick_place": dict(
        launch="robosuite_pick_place.launch.yaml",
        skills=[f"pick_place_{o}" for o in ("milk", "bread", "cereal", "can")],
        goals=["(in_bin milk)", "(in_bin can)"], goal_timeout_s=90.0),
}


# ---- 1. transport ----------------------------------------------------------------------------
def _publisher(size: int, count: int, rate_hz: float, domain: str) -> None:
    os.environ["ROS_DOMAIN_ID"] = domain
    rclpy.init()
    node = Node("bench_publisher")
    qos = QoSProfile(depth=count, reliability=ReliabilityPolicy.RELIABLE)
    publisher = node.create_publisher(CompressedImage, "/bench", qos)
    while publisher.get_subscription_count() == 0:
        time.sleep(0.01)
    time.sleep(0.5)  # let the subscription match fully
    message = CompressedImage(format="raw", data=bytes(size))
    for _ in range(count):
        stamp = time.monotonic_ns()
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        publisher.publish(message)
        if rate_hz > 0:
            time.sleep(1.0 / rate_hz)
    time.sleep(1.0)
    node.destroy_node()
    rclpy.shutdown()


def ros_transport(size: int, count: int, rate_hz: float) -> dict:
    """Latency (paced) or throughput (rate 0: back to back) of `count` messages."""
    received: list[tuple[int, int]] = []
    node = Node("bench_subscriber")
    qos = QoSProfile(depth=count, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(CompressedImage, "/bench", lambda m: received.append(
        (time.monotonic_ns(), m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)), qos)
    child = mp.get_context("spawn").Process(
        target=_publisher, args=(size, count, rate_hz, os.environ["ROS_DOMAIN_ID"]))
    child.start()
    deadline = time.monotonic() + 60.0 + count / max(rate_hz, 1000.0)
    while len(received) < count and time.monotonic() < deadline and (
            child.is_alive() or len(received) < count):
        rclpy.spin_once(node, timeout_sec=0.05)
        if not child.is_alive() and len(received) < count:
            rclpy.spin_once(node, timeout_sec=0.2)
            break
    child.join(10.0)
    node.destroy_node()
    return _transport_stats(received, size, count)


def _pipe_child(connection, size: int, count: int, rate_hz: float) -> None:
    payload = bytes(size)
    for _ in range(count):
        connection.send((time.monotonic_ns(), payload))
        if rate_hz > 0:
            time.sleep(1.0 / rate_hz)
    connection.close()


def pipe_transport(size: int, count: int, rate_hz: float) -> dict:
    context = mp.get_context("spawn")
    parent, child_end = context.Pipe(duplex=False)
    child = context.Process(target=_pipe_child, args=(child_end, size, count, rate_hz))
    child.start()
    received = []
    for _ in range(count):
        sent, _payload = parent.recv()
        received.append((time.monotonic_ns(), sent))
    child.join(10.0)
    return _transport_stats(received, size, count)


def _transport_stats(received: list[tuple[int, int]], size: int, count: int) -> dict:
    if len(received) < 2:
        return {"received": len(received), "sent": count}
    latencies = sorted((got - sent) / 1e6 for got, sent in received)
    span_s = (received[-1][0] - received[0][0]) / 1e9
    return {
        "sent": count, "received": len(received),
        "latency_ms_median": round(statistics.median(latencies), 3),
        "latency_ms_p95": round(latencies[int(0.95 * (len(latencies) - 1))], 3),
        "messages_per_s": round((len(received) - 1) / max(span_s, 1e-9), 1),
        "mb_per_s": round((len(received) - 1) * size / 1e6 / max(span_s, 1e-9), 1),
    }


# ---- 2. and 3. the stack ---------------------------------------------------------------------
class StackClient(Node):
    def __init__(self, skills: list[str]):
        super().__init__("bench_client")
        self.actions: list[tuple[float, int]] = []
        self.robot_rates: list[tuple[float, float]] = []  # (time, commanded steps per second)
        self.status = None
        self.create_subscription(DiagnosticArray, "/diagnostics", self.on_diagnostics, 10)
        self.create_subscription(ActionChunk, "/action",
                                 lambda m: self.actions.append((time.monotonic(),
                                                                m.execute_steps)), 10)
        latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.create_subscription(PlanStatus, "/planner/status",
                                 lambda m: setattr(self, "status", m), latched)
        self.set_goal = self.create_client(SetGoal, "/planner/set_goal")
        self.reset_state = self.create_client(Trigger, "/planner/reset_state")
        self.reset_sim = self.create_client(Trigger, "/sim_bridge/reset")
        self.enable = [self.create_client(SetBool, f"/{s}/enable") for s in skills]

    def on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if status.hardware_id == "sim_bridge":
                values = {kv.key: kv.value for kv in status.values}
                self.robot_rates.append((time.monotonic(), float(values["commanded_rate_hz"])))

    def ready(self) -> bool:
        return self.set_goal.service_is_ready() and all(c.service_is_ready() for c in self.enable)

    def spin_until(self, done, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            rclpy.spin_once(self, timeout_sec=0.02)
        return done()

    def call(self, client, request, timeout: float = 10.0):
        future = client.call_async(request)
        self.spin_until(future.done, timeout)
        return future.result()


def stack_run(stack_name: str, container: bool, out: Path) -> dict:
    spec = STACKS[stack_name]
    started = time.monotonic()
    stack = start_stack(f"launch/{spec['launch']}",
                        [f"container:={str(container).lower()}", "camera:=false"],
                        out / f"{stack_name}_container_{container}.log")
    client = StackClient(spec["skills"])
    result: dict = {"stack": stack_name, "container": container}
    try:
        if not client.spin_until(client.ready, 180.0):
            raise RuntimeError(f"stack not ready after 180 s (log in {out})")
        result["ready_s"] = round(time.monotonic() - started, 2)
        client.spin_until(lambda: False, 6.0)  # the skills trace their backbones meanwhile
        firsts, rates = [], []
        for goal in spec["goals"]:
            client.call(client.reset_sim, Trigger.Request())
            client.call(client.reset_state, Trigger.Request())
            # Past the planner's step_pause_s (2 s, the arm's way home): a goal sent sooner
            # waits for it, which is the robot's time, not the stack's latency.
            client.spin_until(lambda: False, 3.0)
            client.actions.clear()
            sent = time.monotonic()
            response = client.call(client.set_goal, SetGoal.Request(goal=goal))
            if not response.accepted:
                raise RuntimeError(f"goal {goal} refused: {response.message}")
            client.spin_until(lambda: client.status is not None and client.status.goal
                              and client.status.state in (3, 4, 5), spec["goal_timeout_s"])
            if client.actions:
                firsts.append(1e3 * (client.actions[0][0] - sent))
                # whole seconds inside the skill's run (the first and last are partial)
                start, end = client.actions[0][0] + 1.0, client.actions[-1][0]
                # only seconds with a chunk in them: not the arm's way home between attempts
                chunks = [at for at, _ in client.actions]
                rates += [rate for at, rate in client.robot_rates if start <= at <= end
                          and any(at - 1.0 < c <= at for c in chunks)]
        result["goal_to_first_action_ms"] = [round(f, 1) for f in firsts]
        result["goal_to_first_action_ms_median"] = round(statistics.median(firsts), 1)
        result["skill_loop_hz_median"] = round(statistics.median(rates), 1)
        result["skill_loop_hz_min"] = min(rates)
    finally:
        client.destroy_node()
        result["exit_code"] = stop_stack(stack, timeout=60.0)
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=500, help="messages per transport case")
    parser.add_argument("--out", type=Path, default=REPO / "docs/results/ros_bench.json")
    parser.add_argument("--stack", choices=sorted(STACKS), default="cube_packing")
    parser.add_argument("--no-transport", action="store_true", help="time only the stack")
    args = parser.parse_args()
    use_safe_defaults()
    os.environ["OMP_NUM_THREADS"] = "1"  # inherited by the stack's processes
    rclpy.init()
    report: dict = {"rmw": rclpy.utilities.get_rmw_implementation_identifier(),
                    "transport": {}, "stack": []}
    cases = [(name, size, mode) for name, size in SIZES.items() for mode in ("latency", "burst")]
    for name, size, mode in tqdm([] if args.no_transport else cases, desc="transport"):
        rate = 200.0 if mode == "latency" else 0.0
        ros = ros_transport(size, args.count, rate)
        pipe = pipe_transport(size, args.count, rate)
        ratio_key = "latency_ms_median" if mode == "latency" else "messages_per_s"
        report["transport"][f"{name} {mode}"] = {
            "rclpy": ros, "pipe": pipe,
            "rclpy_over_pipe": round(ros.get(ratio_key, float("nan"))
                                     / max(pipe.get(ratio_key, float("nan")), 1e-9), 2)}
    out = REPO / "outputs" / "bench_ros"  # the stacks' launch logs
    out.mkdir(parents=True, exist_ok=True)
    for container in tqdm([False, True], desc="stack"):
        report["stack"].append(stack_run(args.stack, container, out))
    separate, composed = report["stack"]
    report["ready_container_over_separate"] = round(composed["ready_s"] / separate["ready_s"], 2)
    rclpy.shutdown()
    args.out.write_text(json.dumps(report, indent=2))
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
