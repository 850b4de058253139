"""Supervised execution with real processes: the cube-packing stack launched as a user would
(`pacts-ros launch`, learned skills, lifecycle manager, planner, simulator), then faults made
the way they happen: a goal sent before the skills are up, a second publisher on /action, a
skill node and the planner killed with SIGKILL mid-skill."""

import os
import re
import signal
import sys
import time

import numpy as np
import pytest
import rclpy
from pacts_ros.spin import BackgroundSpin
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros2_verbs.interfaces import msg_type
from ros_testing import Process, use_test_domain, wait_until

ExecuteGoal = msg_type("pacts_interfaces/action/ExecuteGoal")
ActionChunk = msg_type("pacts_interfaces/msg/ActionChunk")
Observation = msg_type("pacts_interfaces/msg/Observation")
DiagnosticArray = msg_type("diagnostic_msgs/msg/DiagnosticArray")
PlanStatus = msg_type("pacts_interfaces/msg/PlanStatus")
SetGoal = msg_type("pacts_interfaces/srv/SetGoal")
Trigger = msg_type("std_srvs/srv/Trigger")
Header = msg_type("std_msgs/msg/Header")
LEASE_S = 1.0  # skill_node's and sim_bridge_node's default
INTRUDER_TARGET = (-0.28, 0.23, 0.25)  # a high far corner no pack motion comes near


class Watcher(Node):
    """A client of the stack: goals by action, what the arm does, what goes out on /action."""

    def __init__(self):
        super().__init__("supervision_watcher")
        self.gripper: list[tuple[float, np.ndarray]] = []  # (time, xyz) per observation
        self.chunks: list[tuple[float, str]] = []  # (time, skill) per ActionChunk seen
        self.bridge_diagnostics: dict[str, str] = {}
        self.statuses: list[tuple[float, str]] = []  # (time, message) per PlanStatus
        self.resent = 0  # goals sent again because the planner never got them
        self.create_subscription(Observation, "/observation", self.on_observation, 10)
        self.create_subscription(ActionChunk, "/action", self.on_chunk, 50)
        self.create_subscription(DiagnosticArray, "/diagnostics", self.on_diagnostics, 50)
        self.create_subscription(PlanStatus, "/planner/status",
                                 lambda m: self.statuses.append((time.monotonic(), m.message)),
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.intruder = self.create_publisher(ActionChunk, "/action", 10)
        self.set_goal = self.create_client(SetGoal, "/planner/set_goal")
        self.execute = ActionClient(self, ExecuteGoal, "/planner/execute_goal")
        self.executor_ = SingleThreadedExecutor()
        self.executor_.add_node(self)
        self.spinner = BackgroundSpin(self.executor_)

    def on_observation(self, msg) -> None:
        self.gripper.append((time.monotonic(), np.asarray(msg.state[:3], float)))

    def on_chunk(self, msg) -> None:
        self.chunks.append((time.monotonic(), msg.skill))

    def on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if status.hardware_id == "sim_bridge":
                self.bridge_diagnostics = {kv.key: kv.value for kv in status.values}

    def send_goal(self, goal: str, stack: Process):
        """Send an ExecuteGoal goal; returns (result future, feedback messages so far). A goal
        the planner never logged is sent again, once: Fast DDS can lose a request sent before
        the planner's reader matched our writer (the graph says ready first), or a response
        sent before our reader matched (it warns "Failed to send goal response",
        ros2/rmw_fastrtps#842); a goal the planner logged and did not answer fails."""
        for attempt in range(2):
            logged = sum(f"goal {goal}: plan" in line for line in stack.stdout)
            feedback: list[str] = []
            sent = self.execute.send_goal_async(
                ExecuteGoal.Goal(goal=goal), feedback_callback=lambda f, into=feedback: into.append(
                    (f.feedback.active_skill, f.feedback.message)))
            if wait_until(sent.done, timeout=10.0):
                handle = sent.result()
                assert handle.accepted
                return handle.get_result_async(), feedback
            said = stack.stdout + stack.stderr
            if attempt or sum(f"goal {goal}: plan" in line for line in stack.stdout) > logged:
                raise AssertionError("the goal was not answered; the stack said:\n"
                                     + "\n".join(said[-60:]))
            self.resent += 1

    def reset_scene(self) -> None:
        """A new scene and the planner's state back to the problem's (as compose-eval does)."""
        for name in ("/sim_bridge/reset", "/planner/reset_state"):
            client = self.create_client(Trigger, name)
            answer = client.call_async(Trigger.Request())
            assert wait_until(answer.done, 10.0), f"{name} did not answer"
            self.destroy_client(client)

    def publish_intruder_chunk(self) -> None:
        actions = np.tile([*INTRUDER_TARGET, 0.0], (16, 1)).astype(np.float32)
        self.intruder.publish(ActionChunk(
            header=Header(stamp=self.get_clock().now().to_msg()), skill="teleop", horizon=16,
            action_dim=4, actions=actions.reshape(-1), execute_steps=8))

    def gripper_between(self, start: float, end: float) -> np.ndarray:
        return np.array([p for t, p in self.gripper if start <= t <= end])

    def close(self) -> None:
        self.spinner.stop()
        self.destroy_node()


def launch(container: bool) -> Process:
    # The learned pack skills miss a scene now and then (~1 goal in 10, more on a loaded
    # machine): a few more retries than the launch default keep this a test of supervision.
    return Process([sys.executable, "-P", "-m", "ros2_verbs.cli", "launch", "pacts_ros",
                    "cube_packing.launch.yaml", f"container:={str(container).lower()}",
                    "seed:=0", "max_step_failures:=5"],
                   env={"OMP_NUM_THREADS": "1", "MUJOCO_GL": "egl"})


def pid_of(stack: Process, label: str, after: int = 0) -> int:
    """The pid the launcher reported for process `label` (e.g. pack_red), newest first."""
    pattern = re.compile(rf"\[{label}-\d+\]: process started with pid \[(\d+)\]")
    pids = [int(m.group(1)) for line in stack.stdout if (m := pattern.search(line))]
    assert len(pids) > after, f"no pid for {label}: {stack.stdout[-20:]}"
    return pids[-1]


def goal_ends(result_future, timeout: float, stack: Process, feedback: list):
    """The goal's result, once it SUCCEEDED; else what the stack said."""
    if not wait_until(result_future.done, timeout=timeout, period=0.1):
        raise AssertionError("goal did not end in time; stack said:\n"
                             + "\n".join(stack.stdout[-60:]))
    result = result_future.result().result
    assert result.success, f"{result.message}\nfeedback: {feedback}\nstack said:\n" + \
        "\n".join(line for line in stack.stdout[-150:] if "Warning" not in line)
    return result


def first_goal(watcher: Watcher, stack: Process, goal: str) -> list:
    """Send the stack's first goal the moment the planner answers; its feedback. The learned
    pack skills miss a scene now and then (more often on a loaded machine): then, once, the
    scene is drawn again and the goal sent again, which must succeed."""
    wait_for_planner(watcher, stack)
    result_future, feedback = watcher.send_goal(goal, stack)
    assert wait_until(result_future.done, timeout=180.0, period=0.1), stack.stdout[-60:]
    if not result_future.result().result.success:
        watcher.reset_scene()
        retry, more = watcher.send_goal(goal, stack)
        goal_ends(retry, 90.0, stack, more)
    return feedback


@pytest.fixture()
def watcher():
    use_test_domain()
    rclpy.init()
    node = Watcher()
    yield node
    node.close()
    rclpy.try_shutdown()


def wait_for_planner(watcher: Watcher, stack: Process, timeout: float = 180.0) -> None:
    """Until the planner's services exist and its status reached us (so it has discovered
    this node's endpoints, not only announced its own): the first moment to send a goal."""
    if not wait_until(lambda: watcher.set_goal.service_is_ready()
                      and watcher.execute.server_is_ready() and watcher.statuses,
                      timeout=timeout, period=0.02):
        raise AssertionError("planner never came up:\n" + "\n".join(stack.stdout[-40:]))


@pytest.mark.slow
def test_faults_as_they_happen_in_separate_processes(watcher):
    stack = launch(container=False)
    try:
        # 1. A goal sent the moment the planner answers waits for its skill, then succeeds.
        feedback = first_goal(watcher, stack, "(packed green)")
        waited = [m for _, m in feedback if m.startswith("waiting for pack_green")]
        if not watcher.resent:  # a goal sent again 10 s on finds its skill active
            assert waited and "not active yet: pack_green" in waited[0], feedback

        # 2. Chunks from a second publisher during a skill are dropped and counted.
        result_future, feedback = watcher.send_goal("(packed blue)", stack)
        assert wait_until(lambda: any(s == "pack_blue" for _, s in watcher.chunks), 30.0)
        start = time.monotonic()
        for _ in range(30):  # 1.5 s at 20 Hz
            watcher.publish_intruder_chunk()
            time.sleep(0.05)
        intruded = watcher.gripper_between(start, time.monotonic() + 0.5)
        goal_ends(result_future, 60.0, stack, feedback)
        assert intruded[:, 2].max() < 0.18, "the arm headed for the intruder's target"
        assert wait_until(lambda: int(watcher.bridge_diagnostics.get("dropped_chunks", 0))
                          >= 20, timeout=5.0), watcher.bridge_diagnostics
        assert "teleop" in watcher.bridge_diagnostics["dropped_from"]

        # 3. A skill killed mid-skill is respawned and its step retried: the goal succeeds.
        result_future, feedback = watcher.send_goal("(packed red)", stack)
        assert wait_until(lambda: any(s == "pack_red" for _, s in watcher.chunks[-5:]), 30.0)
        os.killpg(pid_of(stack, "pack_red"), signal.SIGKILL)
        killed = time.monotonic()
        goal_ends(result_future, 60.0, stack, feedback)
        assert time.monotonic() - killed < 60.0
        assert pid_of(stack, "pack_red", after=1)  # the launcher started it again
        messages = [m for _, m in feedback]
        assert any("pack_red failed" in m and "/pack_red" in m for m in messages), messages
        assert any(m.startswith("waiting for pack_red") for m in messages), messages

        # 4. The planner killed mid-skill: the skill stops within its lease, the arm holds,
        # and the planner the launcher starts again serves a goal to SUCCEEDED.
        result_future, feedback = watcher.send_goal("(packed yellow)", stack)
        assert wait_until(lambda: any(s == "pack_yellow" for _, s in watcher.chunks[-3:]),
                          30.0)
        os.killpg(pid_of(stack, "planner"), signal.SIGKILL)
        killed = time.monotonic()
        time.sleep(LEASE_S + 3.0)
        quiet_from = killed + LEASE_S + 0.5
        late = [(t - killed, s) for t, s in watcher.chunks if t > quiet_from]
        assert not late, f"chunks published after the lease lapsed: {late}"
        held = watcher.gripper_between(quiet_from, time.monotonic())
        assert len(held) > 20
        moved = np.linalg.norm(held - held[0], axis=1).max()
        assert moved < 0.01, f"the arm moved {100 * moved:.1f} cm after the planner died"
        # The dead planner's services stay in the graph until discovery drops them: wait for
        # the new planner to say it is ready.
        assert wait_until(lambda: any(t > killed and m.startswith("ready")
                                      for t, m in watcher.statuses), timeout=60.0)
        result_future, feedback = watcher.send_goal("(packed yellow)", stack)
        goal_ends(result_future, 90.0, stack, feedback)
    finally:
        stack.interrupt(timeout=60.0)


@pytest.mark.slow
def test_a_goal_sent_as_the_container_stack_comes_up_succeeds(watcher):
    stack = launch(container=True)
    try:
        feedback = first_goal(watcher, stack, "(packed green)")
        assert feedback[0][1] == "plan: (pack green)"
        waited = [m for _, m in feedback if m.startswith("waiting for")]
        # The planner's container may come up after the skills: then there was nothing to wait for.
        assert all("pack_green" in m for m in waited), feedback
    finally:
        stack.interrupt(timeout=60.0)
