"""A client of the running stack, as a user would be: it calls /planner/set_goal, perturbs the
simulator, watches the topics, and records the run (rerun .rrd, rosbag2 MCAP)."""

import threading
import time
from dataclasses import dataclass, field

import numpy as np
import rclpy
from pacts_core.planning.events import PlanState
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Image
from std_srvs.srv import SetBool, Trigger

from pacts_interfaces.msg import (
    ActionChunk,
    Observation,
    PlanStatus,
    PredicateBeliefs,
    PredicateState,
)
from pacts_interfaces.srv import Perturb, SetGoal
from pacts_ros.spin import BackgroundSpin

STATE_NAMES = {int(s): s.name for s in PlanState}  # PlanStatus.state, as the executor numbers it
TERMINAL = {int(s) for s in PlanState if s.terminal}


def init_client_context() -> None:
    """Starts rclpy for a client whose command line holds the stack's launch arguments: rclpy
    would read one such as models:=DIR from sys.argv as a remap rule of this process's."""
    rclpy.init(args=[])


@dataclass
class GoalRun:
    """What one goal did, as seen from the topics."""

    goal: str
    accepted: bool = False
    plan: list[str] = field(default_factory=list)
    state: int = 0
    message: str = ""
    replans: int = 0
    started_at: float = 0.0
    first_action_at: float | None = None
    ended_at: float | None = None
    perturbations: list[tuple[float, str]] = field(default_factory=list)
    events: list[tuple[float, str, str]] = field(default_factory=list)  # (time, event, message)
    falsified: dict[str, list[float]] = field(default_factory=dict)  # atom -> when it went false

    @property
    def succeeded(self) -> bool:
        return self.state == 3

    def saw_after_perturbation(self, atom: str) -> bool:
        """Did the planner's symbolic state take `atom` (e.g. '(packed red)') to false after
        the first perturbation?"""
        if not self.perturbations:
            return False
        first = self.perturbations[0][0]
        return any(t >= first for t in self.falsified.get(atom, []))

    def summary(self) -> dict:
        end = self.ended_at or time.monotonic()
        return {
            "goal": self.goal,
            "accepted": self.accepted,
            "plan": self.plan,
            "result": STATE_NAMES.get(self.state, str(self.state)),
            "message": self.message,
            "replans": self.replans,
            "perturbations": [kind for _, kind in self.perturbations],
            "seconds": round(end - self.started_at, 2),
            "goal_to_first_action_ms": (
                None
                if self.first_action_at is None
                else round(1000 * (self.first_action_at - self.started_at), 1)
            ),
        }


class GraphClient(Node):
    def __init__(
        self,
        skills: list[str],
        recording=None,
        bag_path: str | None = None,
        bag_topics: list[str] | None = None,
    ):
        super().__init__("pacts_client")
        self.skills = skills
        self.recording = recording
        self.t0 = time.monotonic()
        self.status = None
        self.status_count = 0
        self.oracle: dict[str, bool] = {}
        self.observations = 0
        self.chunk_times: list[tuple[float, int]] = []
        self.run: GoalRun | None = None
        self.lock = threading.Lock()
        status_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.create_subscription(PlanStatus, "/planner/status", self.on_status, status_qos)
        self.create_subscription(PredicateState, "/oracle/predicates", self.on_oracle, 10)
        self.symbolic: dict[str, bool] = {}
        self.create_subscription(PredicateState, "/planner/symbolic_state", self.on_symbolic, 10)
        self.create_subscription(ActionChunk, "/action", self.on_action, 10)
        self.create_subscription(Observation, "/observation", self.on_observation, 10)
        if recording is not None:
            self.create_subscription(Image, "/camera/image_raw", self.on_image,
                                     qos_profile_sensor_data)
            for skill in skills:
                self.create_subscription(PredicateBeliefs, f"/{skill}/beliefs", self.on_beliefs, 10)
        self.set_goal_client = self.create_client(SetGoal, "/planner/set_goal")
        self.cancel_client = self.create_client(Trigger, "/planner/cancel")
        self.perturb_client = self.create_client(Perturb, "/sim_bridge/perturb")
        self.reset_client = self.create_client(Trigger, "/sim_bridge/reset")
        self.home_client = self.create_client(Trigger, "/sim_bridge/home")
        self.enable_clients = {s: self.create_client(SetBool, f"/{s}/enable") for s in skills}
        self.bag = None
        if bag_path is not None:
            from ros2_verbs.bag import BagRecorder

            self.bag = BagRecorder(self, bag_path, topics=bag_topics)
        self.executor_ = SingleThreadedExecutor()
        self.executor_.add_node(self)
        self.spinner = BackgroundSpin(self.executor_)

    def check_spinning(self) -> None:
        """Raise what stopped the spin thread, instead of waiting out a timeout."""
        if self.spinner.error is not None:
            raise RuntimeError(f"the client's spin thread failed: {self.spinner.error!r}") \
                from self.spinner.error

    def now(self) -> float:
        return time.monotonic() - self.t0

    # ----- callbacks -----
    def on_status(self, msg) -> None:
        with self.lock:
            self.status = msg
            self.status_count += 1
            run = self.run
            # The planner runs one goal at a time (and prints it in its own normal form).
            if run is not None and int(msg.state) != 0:
                run.state, run.message, run.replans = int(msg.state), msg.message, int(msg.replans)
                run.events.append((time.monotonic(), msg.event, msg.message))
                if int(msg.state) in TERMINAL and run.ended_at is None:
                    run.ended_at = time.monotonic()
        if self.recording is not None:
            self.recording.plan(
                self.now(),
                int(msg.step),
                int(msg.replans),
                int(msg.state),
                f"[{STATE_NAMES.get(int(msg.state))}] {msg.active_skill}: {msg.message}",
            )

    def on_oracle(self, msg) -> None:
        self.oracle = dict(zip(msg.names, (bool(v) for v in msg.values), strict=True))
        if self.recording is not None:
            self.recording.oracle(self.now(), list(msg.names), [bool(v) for v in msg.values])

    def on_symbolic(self, msg) -> None:
        state = dict(zip(msg.names, (bool(v) for v in msg.values), strict=True))
        run = self.run
        if run is not None:
            for atom in (a for a, holds in self.symbolic.items() if holds and not state.get(a)):
                run.falsified.setdefault(atom, []).append(time.monotonic())
        self.symbolic = state

    def on_action(self, msg) -> None:
        now = time.monotonic()
        self.chunk_times.append((now, int(msg.execute_steps)))
        run = self.run
        if run is not None and run.first_action_at is None and run.started_at > 0:
            run.first_action_at = now
        if self.recording is not None and msg.horizon:
            first = np.asarray(msg.actions, np.float32)[: msg.action_dim]
            self.recording.actions(
                self.now(), msg.skill, [f"a{i}" for i in range(msg.action_dim)], first
            )

    def on_observation(self, msg) -> None:
        self.observations += 1

    def on_image(self, msg) -> None:
        image = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width, 3)
        self.recording.image(self.now(), image)

    def on_beliefs(self, msg) -> None:
        beliefs = np.asarray(msg.beliefs, np.float32).reshape(msg.horizon, len(msg.names))
        self.recording.beliefs(self.now(), msg.skill, list(msg.names), beliefs[0])

    # ----- calls -----
    def call(self, client, request, timeout: float = 10.0):
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"service {client.srv_name} not available after {timeout} s")
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done():
            self.check_spinning()
            if time.monotonic() > deadline:
                raise TimeoutError(f"no reply from {client.srv_name} within {timeout} s")
            time.sleep(0.01)
        return future.result()

    def wait_until_ready(self, timeout: float = 120.0) -> None:
        """Until the planner publishes its status and every skill's enable service answers."""
        deadline = time.monotonic() + timeout
        pending = [
            "/planner/set_goal",
            "/sim_bridge/perturb",
            *(f"/{s}/enable" for s in self.skills),
        ]
        clients = [self.set_goal_client, self.perturb_client, *self.enable_clients.values()]
        while time.monotonic() < deadline:
            self.check_spinning()
            missing = [n for n, c in zip(pending, clients, strict=True) if not c.service_is_ready()]
            if not missing and self.status is not None and self.observations > 0:
                return
            time.sleep(0.1)
        raise TimeoutError(
            f"stack not ready after {timeout} s; missing: {missing}, "
            f"planner status seen: {self.status is not None}, "
            f"observations: {self.observations}"
        )

    def set_goal(self, goal: str) -> GoalRun:
        run = GoalRun(goal=goal, started_at=time.monotonic())
        self.run = run
        response = self.call(self.set_goal_client, SetGoal.Request(goal=goal))
        run.accepted, run.plan, run.message = (
            bool(response.accepted),
            list(response.plan),
            response.message,
        )
        if not run.accepted:
            run.state, run.ended_at = 4, time.monotonic()
        return run

    def perturb(self, kind: str) -> tuple[bool, str]:
        response = self.call(self.perturb_client, Perturb.Request(kind=kind))
        if response.success and self.run is not None:
            self.run.perturbations.append((time.monotonic(), kind))
        return bool(response.success), response.message

    def go_home(self) -> tuple[bool, str]:
        """Send the robot to its ready pose (cube packing: gripper open, arm lifted), as after a
        task, so the oracle judges the scene untouched (a cube the gripper touches is not
        packed); an env without a home motion answers so."""
        response = self.call(self.home_client, Trigger.Request())
        return bool(response.success), response.message

    def reset_sim(self) -> None:
        self.call(self.reset_client, Trigger.Request())

    def skill_rate_hz(self, start: float, end: float) -> float:
        """Actions the skills supplied per second between two times (chunks x executed prefix)."""
        supplied = sum(n for t, n in self.chunk_times if start <= t <= end)
        return supplied / max(end - start, 1e-9)

    def close(self) -> None:
        if self.bag is not None:
            self.bag.close()
        self.spinner.stop()
        self.destroy_node()
