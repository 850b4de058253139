"""The pacts-ros verbs (run, node, topic, service, action, param, interface) against rclpy nodes
of this process, which live in a context of their own and are spun by a background thread."""

from __future__ import annotations

import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from ament_index_python.packages import get_package_share_directory
from pacts_ros.spin import BackgroundSpin
from rcl_interfaces.msg import SetParametersResult
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros2_verbs.cli_common import CliError, message_to_yaml, set_message_fields
from ros2_verbs.interfaces import msg_type
from ros_testing import (
    FAKE_PACKAGE,
    Process,
    make_fake_package,
    sample_messages,
    use_test_domain,
    wait_until,
)

from ros2_verbs import cli

String = msg_type("std_msgs/msg/String")
Observation = msg_type("pacts_interfaces/msg/Observation")
PlanStatus = msg_type("pacts_interfaces/msg/PlanStatus")
Trigger = msg_type("std_srvs/srv/Trigger")
SetBool = msg_type("std_srvs/srv/SetBool")
ExecuteGoal = msg_type("pacts_interfaces/action/ExecuteGoal")
FEEDBACK_TOPIC = "/cli/execute/_action/feedback"


class Producer(Node):
    """Every kind of endpoint the verbs look at: topics (one latched), services, parameters
    with a refusing on-set callback, and an ExecuteGoal action server."""

    def __init__(self, context: Context) -> None:
        super().__init__("cli_producer", context=context)
        self.received: list = []
        self.cancelled: list[str] = []
        self.triggers = 0
        self.enabled = False
        ticks = self.create_publisher(String, "/cli_rate", 10)
        self.create_timer(0.05, lambda: ticks.publish(String(data="tick")))
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.status = self.create_publisher(PlanStatus, "/cli_status", latched)
        self.status.publish(PlanStatus(goal="(packed red)", state=PlanStatus.EXECUTING,
                                       plan=["pack_red", "pack_blue"], step=1,
                                       active_skill="pack_red", message="latched"))
        self.create_subscription(String, "/cli_in", self.received.append, 10)
        self.create_subscription(Observation, "/cli_obs", self.received.append, 10)
        self.create_service(Trigger, "/cli/trigger", self.on_trigger)
        self.create_service(SetBool, "/cli/set_bool", self.on_set_bool)
        self.declare_parameter("gain", 0.5)
        self.declare_parameter("label", "x")
        self.declare_parameter("limits.max_steps", 30)
        self.declare_parameter("skills", ["pack_red", "pack_blue"])
        self.add_on_set_parameters_callback(self.check_parameters)
        self.server = ActionServer(self, ExecuteGoal, "/cli/execute", self.execute,
                                   cancel_callback=lambda _goal: CancelResponse.ACCEPT,
                                   callback_group=ReentrantCallbackGroup())

    def on_trigger(self, _request, response):
        self.triggers += 1
        response.success, response.message = True, f"triggered {self.triggers}"
        return response

    def on_set_bool(self, request, response):
        self.enabled = request.data
        response.success, response.message = True, "enabled" if request.data else "disabled"
        return response

    def check_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name == "gain" and parameter.value < 0:
                return SetParametersResult(successful=False, reason="gain must be >= 0")
        return SetParametersResult(successful=True)

    def execute(self, handle):
        goal = handle.request.goal
        if goal == "forever":  # until the client cancels it (or a failed test gives up)
            deadline = time.monotonic() + 30.0
            while not handle.is_cancel_requested and time.monotonic() < deadline:
                time.sleep(0.02)
            handle.canceled()
            self.cancelled.append(goal)
            return ExecuteGoal.Result(success=False, message="canceled")
        # Feedback sent before the client's feedback reader is known would be lost.
        wait_until(lambda: self.count_subscribers(FEEDBACK_TOPIC) > 0, 10)
        if goal == "late feedback":  # the order a loaded graph can deliver: the result first
            threading.Timer(0.1, handle.publish_feedback, [ExecuteGoal.Feedback(
                state=PlanStatus.SUCCEEDED, message="after the result")]).start()
            handle.succeed()
            return ExecuteGoal.Result(success=True, message="late")
        for step, skill in enumerate(["pack_red", "pack_blue"]):
            handle.publish_feedback(ExecuteGoal.Feedback(
                state=PlanStatus.EXECUTING, plan=["pack_red", "pack_blue"], step=step,
                active_skill=skill, message=f"step {step}"))
        handle.succeed()
        return ExecuteGoal.Result(success=True, message=f"reached {goal}",
                                  plan=["pack_red", "pack_blue"], replans=1,
                                  final_state=["(packed red)"])


@pytest.fixture(scope="module")
def producer():
    use_test_domain()
    context = Context()
    rclpy.init(args=[], context=context)
    node = Producer(context)
    executor = MultiThreadedExecutor(num_threads=4, context=context)
    executor.add_node(node)
    spinner = BackgroundSpin(executor)
    yield node
    spinner.stop()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def run(capsys, *args: str) -> tuple[int, str, str]:
    code = cli.main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def pacts_ros(*args: str) -> Process:
    return Process([sys.executable, "-P", "-m", "ros2_verbs.cli", *args])


def sections(text: str) -> dict[str, list[str]]:
    found: dict[str, list[str]] = {}
    current = None
    for line in text.splitlines()[1:]:
        if line.startswith("  ") and not line.startswith("    "):
            current = line.strip().rstrip(":")
            found[current] = []
        elif line.strip():
            found[current].append(line.strip())
    return found


def test_run_calls_a_console_script_with_its_arguments(tmp_path, monkeypatch, capsys):
    make_fake_package(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(sys, "argv", sys.argv[:])
    assert cli.main(["run", FAKE_PACKAGE, "hello", "a", "--ros-args", "-p", "x:=1"]) == 0
    assert capsys.readouterr().out == "hello a --ros-args -p x:=1\n"
    assert cli.main(["run", FAKE_PACKAGE, "helo"]) == 1
    assert ("has no executable 'helo'; it has: crasher, goal_server, hello, stubborn, talker"
            in capsys.readouterr().err)
    assert cli.main(["run", "no_such_package", "x"]) == 1
    assert "'no_such_package' is not installed" in capsys.readouterr().err


def test_node_list_hides_the_cli_and_info_prints_every_section(producer, capsys):
    code, out, _ = run(capsys, "node", "list")
    assert code == 0 and "/cli_producer" in out.splitlines()
    assert "_pacts_ros" not in out
    code, out, _ = run(capsys, "node", "list", "-a")
    assert code == 0 and any(n.startswith("/_pacts_ros_node_") for n in out.splitlines())

    code, out, _ = run(capsys, "node", "info", "/cli_producer")
    assert code == 0 and out.splitlines()[0] == "/cli_producer"
    found = sections(out)
    assert list(found) == ["Subscribers", "Publishers", "Service Servers", "Service Clients",
                           "Action Servers", "Action Clients"]
    assert {"/cli_in: std_msgs/msg/String",
            "/cli_obs: pacts_interfaces/msg/Observation"} <= set(found["Subscribers"])
    assert {"/cli_rate: std_msgs/msg/String",
            "/cli_status: pacts_interfaces/msg/PlanStatus"} <= set(found["Publishers"])
    assert {"/cli/trigger: std_srvs/srv/Trigger", "/cli/set_bool: std_srvs/srv/SetBool",
            "/cli_producer/get_parameters: rcl_interfaces/srv/GetParameters"
            } <= set(found["Service Servers"])
    assert found["Action Servers"] == ["/cli/execute: pacts_interfaces/action/ExecuteGoal"]
    assert found["Service Clients"] == [] and found["Action Clients"] == []
    assert "_action" not in out  # the action's own topics and services are hidden
    assert "  Service Clients:\n\n  Action Servers:" in out  # ros2's empty section

    code, _, err = run(capsys, "node", "info", "/nobody", "--spin-time", "0.5")
    assert code == 1 and err == "pacts-ros node: error: Unable to find node '/nobody'\n"


def test_topic_list_info_and_type(producer, capsys):
    code, out, _ = run(capsys, "topic", "list", "-t")
    lines = out.splitlines()
    assert code == 0
    assert {"/cli_rate [std_msgs/msg/String]", "/cli_status [pacts_interfaces/msg/PlanStatus]",
            "/cli_obs [pacts_interfaces/msg/Observation]"} <= set(lines)
    assert FEEDBACK_TOPIC not in out
    _, out, _ = run(capsys, "topic", "list", "--include-hidden-topics")
    assert FEEDBACK_TOPIC in out.splitlines()

    code, out, _ = run(capsys, "topic", "info", "/cli_status")
    assert code == 0
    assert out == ("Type: pacts_interfaces/msg/PlanStatus\nPublisher count: 1\n"
                   "Subscription count: 0\n")
    _, out, _ = run(capsys, "topic", "info", "cli_status", "-v")
    assert "Node name: cli_producer" in out and "Endpoint type: PUBLISHER" in out
    assert "Durability: TRANSIENT_LOCAL" in out and "Reliability: RELIABLE" in out
    assert run(capsys, "topic", "type", "/cli_obs")[1] == "pacts_interfaces/msg/Observation\n"
    code, _, err = run(capsys, "topic", "info", "/nobody", "--spin-time", "0.3")
    assert code == 1 and "Unknown topic '/nobody'" in err


def test_topic_echo_prints_yaml_and_reads_latched_topics(producer, capsys):
    once = ("--once", "--timeout", "20")  # a failure, not a hang, if nothing arrives
    assert run(capsys, "topic", "echo", "/cli_rate", *once) == (0, "data: tick\n---\n", "")
    assert run(capsys, "topic", "echo", "/cli_rate", *once, "--field", "data")[1] == \
        "tick\n---\n"
    # Published once, before this command existed: only a transient_local reader gets it,
    # which echo picks because its one publisher offers that.
    code, out, _ = run(capsys, "topic", "echo", "/cli_status", *once)
    assert code == 0
    assert out == ("header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\n"
                   "goal: (packed red)\nstate: 2\nplan:\n- pack_red\n- pack_blue\nstep: 1\n"
                   "active_skill: pack_red\nreplans: 0\nmessage: latched\nevent: ''\n---\n")
    code, out, _ = run(capsys, "topic", "echo", "/cli_status", "--once", "--timeout", "1.0",
                       "--qos-durability", "volatile")
    assert (code, out) == (0, "")  # a volatile reader never sees the old sample
    code, out, _ = run(capsys, "topic", "echo", "/cli_status", "pacts_interfaces/msg/PlanStatus",
                       *once, "--field", "plan")
    assert out == "['pack_red', 'pack_blue']\n---\n"


def test_topic_echo_exits_quietly_on_ctrl_c(producer):
    echo = pacts_ros("topic", "echo", "/cli_rate")
    echo.wait_for_line("data: tick")
    assert echo.interrupt() == 0
    assert not [line for line in echo.stderr if line.strip()]


def test_topic_hz_measures_the_rate(producer, capsys):
    code, out, _ = run(capsys, "topic", "hz", "/cli_rate", "--duration", "2.6")
    rates = [float(r) for r in re.findall(r"average rate: ([0-9.]+)", out)]
    assert code == 0 and rates
    assert "\tmin: " in out and " window: " in out
    assert 12.0 < rates[-1] < 28.0  # 20 Hz timer; wide band: 2 shared cores, 1-2 s windows


def test_topic_pub_reaches_a_subscriber(producer, capsys):
    code, out, _ = run(capsys, "topic", "pub", "/cli_in", "std_msgs/msg/String",
                       "{data: from cli}", "--once")
    assert code == 0
    assert "publisher: beginning loop\n" in out
    assert "publishing #1: std_msgs.msg.String(data='from cli')\n\n" in out
    code, out, _ = run(capsys, "topic", "pub", "/cli_obs", "pacts_interfaces/msg/Observation",
                       "{header: auto, state: [1, 2.5], state_names: [x, y]}", "-t", "1")
    assert code == 0
    assert wait_until(lambda: len(producer.received) == 2)
    text, observation = producer.received
    assert text.data == "from cli"
    assert np.allclose(observation.state, [1.0, 2.5]) and observation.state_names == ["x", "y"]
    assert abs(observation.header.stamp.sec - time.time()) < 60  # `auto` stamped it now


def test_topic_verbs_explain_bad_input(producer, capsys):
    def error(*args: str) -> str:
        code, _, err = run(capsys, *args)
        assert code == 1 and err.count("\n") == 1 and err.startswith("pacts-ros topic: error: ")
        return err

    assert "std_msgs/msg/String has no field 'dta'; its fields are: data" in error(
        "topic", "pub", "/cli_in", "std_msgs/msg/String", "{dta: 1}")
    assert ("std_msgs/msg/Header has no field 'header.stmp'; its fields are: stamp, frame_id"
            in error("topic", "pub", "/cli_obs", "pacts_interfaces/msg/Observation",
                     "{header: {stmp: 1}}"))
    assert "unknown message type" in error("topic", "pub", "/cli_in", "std_msgs/msg/Strin", "{}")
    assert "std_msgs/msg/Strin" in error("topic", "pub", "/cli_in", "std_msgs/msg/Strin")
    assert "needs to be a dictionary in YAML format" in error(
        "topic", "pub", "/cli_in", "std_msgs/msg/String", "[1, 2]")
    assert "is not valid YAML" in error("topic", "pub", "/cli_in", "std_msgs/msg/String",
                                        "{data: [}")
    assert "field 'data' is a string" in error("topic", "pub", "/cli_in", "std_msgs/msg/String",
                                               "{data: [1]}")
    assert "could not determine the type of topic /nobody_here" in error(
        "topic", "echo", "/nobody_here", "--spin-time", "0.3")


def test_service_list_type_and_call(producer, capsys):
    code, out, _ = run(capsys, "service", "list", "-t")
    assert code == 0
    assert {"/cli/trigger [std_srvs/srv/Trigger]", "/cli/set_bool [std_srvs/srv/SetBool]",
            "/cli_producer/set_parameters [rcl_interfaces/srv/SetParameters]"
            } <= set(out.splitlines())
    assert "_action" not in out
    assert run(capsys, "service", "type", "/cli/set_bool") == (0, "std_srvs/srv/SetBool\n", "")

    before = producer.triggers
    code, out, _ = run(capsys, "service", "call", "/cli/trigger", "std_srvs/srv/Trigger")
    assert code == 0
    assert out.endswith(
        "requester: making request: std_srvs.srv.Trigger_Request()\n\n"
        f"response:\nstd_srvs.srv.Trigger_Response(success=True, message='triggered "
        f"{before + 1}')\n\n")
    code, out, _ = run(capsys, "service", "call", "cli/set_bool", "std_srvs/SetBool",
                       "{data: true}")
    assert code == 0 and producer.enabled
    assert "requester: making request: std_srvs.srv.SetBool_Request(data=True)\n" in out
    assert "response:\nstd_srvs.srv.SetBool_Response(success=True, message='enabled')\n" in out


def test_service_call_explains_errors(producer, capsys):
    def error(*args: str) -> str:
        code, _, err = run(capsys, *args)
        assert code == 1 and err.count("\n") == 1 and err.startswith("pacts-ros service: error:")
        return err

    assert "unknown service type" in error("service", "call", "/cli/trigger",
                                           "std_srvs/srv/Trigge")
    assert "std_srvs/srv/SetBool_Request has no field 'dat'; its fields are: data" in error(
        "service", "call", "/cli/set_bool", "std_srvs/srv/SetBool", "{dat: true}")
    assert "field 'data' is a boolean" in error(
        "service", "call", "/cli/set_bool", "std_srvs/srv/SetBool", "{data: 3}")
    assert "service /nobody of type std_srvs/srv/Trigger is not available (waited 0.5 s)" in \
        error("service", "call", "/nobody", "std_srvs/srv/Trigger", "--wait", "0.5")
    assert "service /cli/trigger has type std_srvs/srv/Trigger, not std_srvs/srv/SetBool" in \
        error("service", "call", "/cli/trigger", "std_srvs/srv/SetBool", "--wait", "10")
    assert "unknown service '/nobody'" in error("service", "type", "/nobody", "--spin-time",
                                                "0.3")


def test_param_list_get_set_dump(producer, capsys):
    code, out, _ = run(capsys, "param", "list", "/cli_producer")
    assert code == 0
    assert {"  gain", "  label", "  limits.max_steps", "  skills", "  use_sim_time"
            } <= set(out.splitlines())
    assert out.splitlines() == sorted(out.splitlines())
    assert run(capsys, "param", "get", "/cli_producer", "gain") == \
        (0, "Double value is: 0.5\n", "")
    assert run(capsys, "param", "get", "cli_producer", "label")[1] == "String value is: x\n"
    assert run(capsys, "param", "get", "/cli_producer", "limits.max_steps")[1] == \
        "Integer value is: 30\n"

    assert run(capsys, "param", "set", "/cli_producer", "gain", "0.75") == \
        (0, "Set parameter successful\n", "")
    assert producer.get_parameter("gain").value == 0.75
    assert run(capsys, "param", "get", "/cli_producer", "gain")[1] == "Double value is: 0.75\n"
    code, out, err = run(capsys, "param", "set", "/cli_producer", "gain", "-1.0")
    assert (code, out, err) == (1, "", "Setting parameter failed: gain must be >= 0\n")
    assert producer.get_parameter("gain").value == 0.75

    code, out, _ = run(capsys, "param", "dump", "/cli_producer")
    assert code == 0 and out.startswith("/cli_producer:\n  ros__parameters:\n")
    dumped = yaml.safe_load(out)["/cli_producer"]["ros__parameters"]
    assert dumped["gain"] == 0.75 and dumped["label"] == "x"
    assert dumped["limits"] == {"max_steps": 30}
    assert dumped["skills"] == ["pack_red", "pack_blue"] and dumped["use_sim_time"] is False

    code, _, err = run(capsys, "param", "get", "/cli_producer", "nope")
    assert code == 1 and "Parameter not set: nope" in err
    code, _, err = run(capsys, "param", "get", "/nobody", "gain", "--timeout", "0.5")
    assert code == 1 and err.startswith("pacts-ros param: error: Node not found: /nobody")


def test_action_send_goal_prints_feedback_result_and_status(producer, capsys):
    code, out, _ = run(capsys, "action", "list", "-t")
    assert code == 0 and "/cli/execute [pacts_interfaces/action/ExecuteGoal]" in out.splitlines()

    code, out, _ = run(capsys, "action", "send_goal", "/cli/execute",
                       "pacts_interfaces/action/ExecuteGoal", "{goal: '(packed red)'}", "-f")
    assert code == 0
    assert out.startswith("Waiting for an action server to become available...\n"
                          "Sending goal:\n     goal: (packed red)\n\n")
    assert re.search(r"^Goal accepted with ID: [0-9a-f]{32}\n\n", out, re.MULTILINE)
    for step, skill in enumerate(["pack_red", "pack_blue"]):
        assert (f"Feedback:\n    state: 2\nplan:\n- pack_red\n- pack_blue\nstep: {step}\n"
                f"active_skill: {skill}\nreplans: 0\nmessage: step {step}\n") in out
    assert ("Result:\n    success: true\nmessage: reached (packed red)\nplan:\n- pack_red\n"
            "- pack_blue\nreplans: 1\nfinal_state:\n- (packed red)\n\n") in out
    assert out.endswith("Goal finished with status: SUCCEEDED\n")
    assert out.index("Feedback:") < out.index("Result:")

    code, _, err = run(capsys, "action", "send_goal", "/nobody",
                       "pacts_interfaces/action/ExecuteGoal", "{goal: x}", "--wait", "0.5")
    assert code == 1 and "no action server for /nobody" in err
    code, _, err = run(capsys, "action", "send_goal", "/cli/execute",
                       "pacts_interfaces/action/ExecuteGoal", "{gol: x}")
    assert code == 1 and "ExecuteGoal_Goal has no field 'gol'; its fields are: goal" in err


def test_send_goal_prints_feedback_that_comes_in_after_the_result(producer, capsys):
    code, out, _ = run(capsys, "action", "send_goal", "/cli/execute",
                       "pacts_interfaces/action/ExecuteGoal", "{goal: late feedback}", "-f")
    assert code == 0 and "message: after the result\n" in out
    assert out.index("message: after the result") < out.index("Result:")


def test_action_send_goal_cancels_the_goal_on_ctrl_c(producer):
    send = pacts_ros("action", "send_goal", "/cli/execute",
                     "pacts_interfaces/action/ExecuteGoal", "{goal: forever}")
    send.wait_for_line("Goal accepted with ID")
    assert send.interrupt() == 0
    assert "Canceling goal..." in send.stdout and "Goal canceled." in send.stdout
    assert wait_until(lambda: producer.cancelled == ["forever"])
    assert not [line for line in send.stderr if "Traceback" in line]


def test_interface_show_prints_the_definition(capsys):
    share = Path(get_package_share_directory("pacts_interfaces"))
    code, out, _ = run(capsys, "interface", "show", "pacts_interfaces/action/ExecuteGoal")
    assert code == 0 and out == (share / "action" / "ExecuteGoal.action").read_text()
    code, out, _ = run(capsys, "interface", "show", "std_msgs/msg/Header", "--no-comments")
    assert out == "builtin_interfaces/Time stamp\n\tint32 sec\n\tuint32 nanosec\nstring frame_id\n"
    code, out, _ = run(capsys, "interface", "show", "pacts_interfaces/msg/Observation")
    assert out.startswith("# One observation of the environment at the control rate.\n"
                          "std_msgs/Header header\n\tbuiltin_interfaces/Time stamp\n"
                          "\t\tint32 sec\n\t\tuint32 nanosec\n\tstring frame_id\nfloat32[] state\n")
    code, out, _ = run(capsys, "interface", "package", "pacts_interfaces")
    assert {"pacts_interfaces/action/ExecuteGoal", "pacts_interfaces/msg/Observation",
            "pacts_interfaces/srv/SetGoal"} <= set(out.splitlines())
    code, _, err = run(capsys, "interface", "show", "std_msgs/msg/Nope")
    assert code == 1 and "Could not find the interface 'std_msgs/msg/Nope'" in err
    code, _, err = run(capsys, "interface", "show", "no_such_pkg/msg/X")
    assert code == 1 and "Unknown package 'no_such_pkg'" in err


def test_yaml_helpers_round_trip_every_sample_message():
    for name, message in sample_messages(msg_type).items():
        text = message_to_yaml(message)
        rebuilt = type(message)()
        assert set_message_fields(rebuilt, yaml.safe_load(text)) == []
        assert rebuilt == message, name
    observation = sample_messages(msg_type)["pacts_interfaces/msg/Observation"]
    short = yaml.safe_load(message_to_yaml(observation, truncate_length=3))
    assert short["state"][3] == "..." and len(short["state"]) == 4
    assert short["header"]["stamp"] == {"sec": 1_700_000_000, "nanosec": 123_456_789}
    assert "state: '<sequence type: float, length: 20>'\n" in message_to_yaml(observation,
                                                                             no_arr=True)
    chunk = msg_type("pacts_interfaces/msg/ActionChunk")()
    stampers = set_message_fields(chunk, {"header": {"stamp": "now"}, "horizon": 2.0,
                                          "actions": [1, 2]})
    assert len(stampers) == 1 and chunk.horizon == 2 and list(chunk.actions) == [1.0, 2.0]
    with pytest.raises(CliError, match="field 'horizon' is a uint32, got 2.5"):
        set_message_fields(chunk, {"horizon": 2.5})
    with pytest.raises(CliError, match=r"field 'horizon' is a uint32: -1 is not in \[0, 4294"):
        set_message_fields(chunk, {"horizon": -1})
    with pytest.raises(CliError, match="field 'header.stamp.sec' is a int32, got 'x'"):
        set_message_fields(chunk, {"header": {"stamp": {"sec": "x"}}})


def test_send_goal_says_so_when_the_server_vanishes_mid_goal(tmp_path):
    env = make_fake_package(tmp_path)
    server = Process([sys.executable, "-P", "-m", "ros2_verbs.cli", "run", FAKE_PACKAGE,
                      "goal_server"], env=env)
    try:
        server.wait_for_line("goal server up")
        send = pacts_ros("action", "send_goal", "/fake/execute",
                         "pacts_interfaces/action/ExecuteGoal", "{goal: forever}")
        send.wait_for_line("Goal accepted with ID")
        server.proc.kill()  # SIGKILL: no goodbye on the graph, discovery must notice
        killed = time.monotonic()
        code = send.proc.wait(timeout=60)
        noticed = time.monotonic() - killed
    finally:
        if server.proc.poll() is None:
            server.proc.kill()
    time.sleep(0.2)  # the drain threads
    assert code == 1, (send.stdout, send.stderr)
    assert any("the action server of /fake/execute vanished while the goal ran" in line
               for line in send.stderr), send.stderr
    assert not [line for line in send.stderr if "Traceback" in line]
    assert noticed < 45.0  # Fast DDS drops a silent participant after its lease (20 s)


def lifecycle_output(args, expected: str, timeout: float = 30.0):
    """`lifecycle ARGS` until it prints `expected` or timeout passes; the last run. Each call is
    a fresh participant: one whose first discovery exchange is lost sees the graph only at the
    next announcement, perhaps after its spin time."""
    deadline = time.monotonic() + timeout
    while True:
        done = cli_run("lifecycle", *args)
        if done.stdout == expected or time.monotonic() >= deadline:
            return done


def test_lifecycle_verbs_print_as_ros2_lifecycle(tmp_path):
    use_test_domain()
    skill = Process([sys.executable, "-P", "-m", "ros2_verbs.cli", "run", "pacts_ros",
                     "skill_node", "--ros-args", "-r", "__node:=pack_red",
                     "-p", "checkpoint:=models/cube_packing/pack_red"],
                    env={"OMP_NUM_THREADS": "1"})
    try:
        assert wait_until(lambda: cli_run("lifecycle", "nodes").stdout == "/pack_red\n", 60.0)
        for args, expected in ((("nodes", "-c"), "1\n"),
                               (("get", "/pack_red"), "unconfigured [1]\n"),
                               (("get",), "/pack_red: unconfigured [1]\n")):
            done = lifecycle_output(args, expected)
            assert done.stdout == expected, (args, done.stdout, done.stderr)
        listing = cli_run("lifecycle", "list", "pack_red").stdout
        assert "- configure [1]\n\tStart: unconfigured\n\tGoal: configuring\n" in listing
        assert "- activate" not in listing  # only the transitions available now
        assert "- activate [3]\n\tStart: inactive\n\tGoal: activating\n" in cli_run(
            "lifecycle", "list", "pack_red", "-a").stdout
        done = cli_run("lifecycle", "set", "/pack_red", "configure")
        assert done.returncode == 0 and done.stdout == "Transitioning successful\n"
        assert cli_run("lifecycle", "set", "/pack_red", "3").stdout == \
            "Transitioning successful\n"  # by id: activate
        assert cli_run("lifecycle", "get", "/pack_red").stdout == "active [3]\n"
        bad = cli_run("lifecycle", "set", "/pack_red", "fly")
        assert bad.returncode == 1 and "Unknown transition requested, available ones are:" \
            in bad.stderr and "- deactivate [4]" in bad.stderr
        missing = cli_run("lifecycle", "get", "/nobody")
        assert missing.returncode == 1 and "Node not found" in missing.stderr
    finally:
        skill.interrupt(timeout=30.0)
    assert skill.proc.returncode == 0


def cli_run(*args: str):
    return subprocess.run([sys.executable, "-P", "-m", "ros2_verbs.cli", *args],
                          capture_output=True, text=True, timeout=60)
