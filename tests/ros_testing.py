"""Helpers for the ROS tests: a domain of their own, child processes, sample messages."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from ament_index_python.packages import get_package_share_directory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

TESTS = Path(__file__).resolve().parent


def use_test_domain() -> int:
    """A ROS domain per test process, on loopback, so that parallel runs never see each other.
    Set before rclpy.init (and inherited by child processes)."""
    if "PACTS_TEST_DOMAIN" not in os.environ:
        worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0").lstrip("gw") or "0"
        # 1..101: Fast DDS's port formula leaves room for many participants per domain there.
        os.environ["PACTS_TEST_DOMAIN"] = str(1 + (os.getpid() * 7 + int(worker)) % 101)
    os.environ["ROS_DOMAIN_ID"] = os.environ["PACTS_TEST_DOMAIN"]
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return int(os.environ["ROS_DOMAIN_ID"])


class Process:
    """A child process whose stdout/stderr lines are collected as they arrive."""

    def __init__(self, cmd: list[str], env: dict[str, str] | None = None) -> None:
        self.cmd = cmd
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, env={**os.environ, **(env or {})})
        self.stdout: list[str] = []
        self.stderr: list[str] = []
        for stream, sink in ((self.proc.stdout, self.stdout), (self.proc.stderr, self.stderr)):
            threading.Thread(target=_drain, args=(stream, sink), daemon=True).start()

    def wait_for_line(self, text: str, timeout: float = 30.0, stream: str = "stdout") -> str:
        sink = self.stdout if stream == "stdout" else self.stderr
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for line in list(sink):
                if text in line:
                    return line
            if self.proc.poll() is not None and not any(text in line for line in sink):
                time.sleep(0.2)  # let the drain threads finish
                if not any(text in line for line in sink):
                    break
            time.sleep(0.05)
        raise AssertionError(f"no line with {text!r} from {self.cmd}; stdout={self.stdout} "
                             f"stderr={self.stderr}")

    def interrupt(self, timeout: float = 10.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise


def _drain(stream: Any, sink: list[str]) -> None:
    for line in stream:
        sink.append(line.rstrip("\n"))


def cli(*args: str, timeout: float = 60.0, env: dict[str, str] | None = None
        ) -> subprocess.CompletedProcess[str]:
    """`pacts-ros ...` in a process of its own (-P: never import the source tree by accident)."""
    return subprocess.run([sys.executable, "-P", "-m", "ros2_verbs.cli", *args],
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})})


def wait_until(predicate: Callable[[], bool], timeout: float = 10.0, period: float = 0.02) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period)
    return predicate()


def sample_messages(msg_type: Callable[[str], Any]) -> dict[str, Any]:
    """One filled-in message of every type the tests exchange (fixed seed)."""
    rng = np.random.default_rng(7)
    Header = msg_type("std_msgs/msg/Header")
    Time = msg_type("builtin_interfaces/msg/Time")
    header = Header(stamp=Time(sec=1_700_000_000, nanosec=123_456_789), frame_id="world")
    KeyValue = msg_type("diagnostic_msgs/msg/KeyValue")
    Status = msg_type("diagnostic_msgs/msg/DiagnosticStatus")
    PlanStatus = msg_type("pacts_interfaces/msg/PlanStatus")
    return {
        "pacts_interfaces/msg/Observation": msg_type("pacts_interfaces/msg/Observation")(
            header=header, state=rng.standard_normal(20).astype(np.float32),
            state_names=[f"s{i}" for i in range(20)]),
        "pacts_interfaces/msg/ActionChunk": msg_type("pacts_interfaces/msg/ActionChunk")(
            header=header, skill="pack_red", horizon=16, action_dim=4,
            actions=rng.uniform(-1, 1, 64).tolist(), execute_steps=8),
        "pacts_interfaces/msg/PredicateState": msg_type("pacts_interfaces/msg/PredicateState")(
            header=header, names=["(packed red)", "(gripper_empty)"], values=[True, False]),
        "pacts_interfaces/msg/PredicateBeliefs": msg_type(
            "pacts_interfaces/msg/PredicateBeliefs")(
            header=header, skill="pack_red", names=["(packed red)", "(holding red)"], horizon=3,
            beliefs=rng.uniform(0, 1, 6).astype(np.float32), next_state=[False, True]),
        "pacts_interfaces/msg/PlanStatus": PlanStatus(
            header=header, goal="(and (packed red) (packed blue))", state=PlanStatus.EXECUTING,
            plan=["pack_red", "pack_blue"], step=1, active_skill="pack_blue", replans=2,
            message="executing"),
        "std_msgs/msg/String": msg_type("std_msgs/msg/String")(data="héllo wire"),
        "sensor_msgs/msg/Image": msg_type("sensor_msgs/msg/Image")(
            header=header, height=8, width=6, encoding="rgb8", is_bigendian=0, step=18,
            data=rng.integers(0, 256, 8 * 18, dtype=np.uint8)),
        "diagnostic_msgs/msg/DiagnosticArray": msg_type("diagnostic_msgs/msg/DiagnosticArray")(
            header=header, status=[Status(level=Status.WARN, name="pack_red", message="slow",
                                          hardware_id="cpu",
                                          values=[KeyValue(key="latency_ms", value="31.5")])]),
    }


FAKE_PACKAGE = "pacts_fake_nodes"
_FAKE_NODES = '''"""Console scripts of a throw-away distribution used by the run/launch tests."""
import signal
import sys
import time


def hello():
    print("hello " + " ".join(sys.argv[1:]), flush=True)
    return 0


def talker():
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from std_msgs.msg import String

    rclpy.init(args=sys.argv)
    node = Node("talker")
    greeting = node.declare_parameter("greeting", "hi").value
    print(f"node {node.get_fully_qualified_name()} greeting={greeting}", flush=True)
    publisher = node.create_publisher(String, "chatter", 10)
    node.create_timer(0.05, lambda: publisher.publish(String(data=greeting)))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print("talker stopped cleanly", flush=True)


def crasher():
    print("about to fail", flush=True)
    sys.exit(3)


def stubborn():
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    print("stubborn up", flush=True)
    time.sleep(60)


def goal_server():
    """An ExecuteGoal server at /fake/execute that accepts goals and never ends them."""
    import rclpy
    from pacts_interfaces.action import ExecuteGoal
    from rclpy.action import ActionServer
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node

    async def forever(handle):
        while True:
            time.sleep(0.05)

    rclpy.init(args=sys.argv)
    node = Node("goal_server")
    ActionServer(node, ExecuteGoal, "/fake/execute", execute_callback=forever)
    print("goal server up", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


def make_raiser():
    """A component class whose timer raises on its third tick (a container loads it)."""
    from rclpy.node import Node

    class Raiser(Node):
        def __init__(self, **options):
            super().__init__("raiser", **options)
            self.ticks = 0
            self.create_timer(0.1, self.tick)

        def tick(self):
            self.ticks += 1
            if self.ticks == 3:
                raise RuntimeError("raiser broke on purpose")

    return Raiser


def make_talker_component():
    from rclpy.node import Node

    class QuietTalker(Node):
        def __init__(self, **options):
            super().__init__("quiet_talker", **options)

    return QuietTalker


def __getattr__(name):  # entry points load these classes by attribute
    if name == "Raiser":
        return make_raiser()
    if name == "QuietTalker":
        return make_talker_component()
    raise AttributeError(name)
'''


def make_fake_package(root: Path) -> dict[str, str]:
    """Install-free distribution `pacts_fake_nodes` (entry points found by importlib.metadata);
    returns the environment that puts it on the path."""
    (root / f"{FAKE_PACKAGE}.py").write_text(_FAKE_NODES)
    dist = root / f"{FAKE_PACKAGE}-0.1.dist-info"
    dist.mkdir(exist_ok=True)
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {FAKE_PACKAGE}\nVersion: 0.1\n")
    scripts = ("hello", "talker", "crasher", "stubborn", "goal_server")
    components = ("Raiser", "QuietTalker")
    (dist / "entry_points.txt").write_text(
        "[console_scripts]\n" + "".join(f"{s} = {FAKE_PACKAGE}:{s}\n" for s in scripts)
        + "[rclpy_components]\n" + "".join(f"{c} = {FAKE_PACKAGE}:{c}\n" for c in components))
    return {"PYTHONPATH": os.pathsep.join(p for p in (str(root), os.environ.get("PYTHONPATH"))
                                          if p)}


PACTS_MESSAGES = ["Observation", "ActionChunk", "PredicateState", "PredicateBeliefs",
                  "PlanStatus"]


def rosbags_store():
    """A fresh rosbags Jazzy store with our .msg files, using rosbags' own dataclasses."""
    store = get_typestore(Stores.ROS2_JAZZY)
    share = Path(get_package_share_directory("pacts_interfaces"))
    for name in PACTS_MESSAGES:
        text = (share / "msg" / f"{name}.msg").read_text()
        store.register(get_types_from_msg(text, f"pacts_interfaces/msg/{name}"))
    return store


def to_rosbags(message, store):
    """The same message as rosbags' dataclass (field by field)."""
    if hasattr(message, "get_fields_and_field_types"):
        module = type(message).__module__.split(".")
        cls = store.types[f"{module[0]}/{module[1]}/{type(message).__name__}"]
        return cls(**{f: to_rosbags(getattr(message, f), store)
                      for f in message.get_fields_and_field_types()})
    if isinstance(message, list):
        return [to_rosbags(item, store) for item in message]
    return message
