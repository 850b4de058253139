"""The pacts-ros verbs run, topic (list/echo/hz/pub) against nodes of this process."""

from __future__ import annotations

import re
import sys
import threading
import time

import numpy as np
import pytest
from dds_testing import FAKE_PACKAGE, make_fake_package, use_test_domain, wait_until
from pacts_ros.dds.context import Context
from pacts_ros.dds.executors import SingleThreadedExecutor
from pacts_ros.dds.node import Node
from pacts_ros.interfaces import msg_type

from pacts_ros import cli

String = msg_type("std_msgs/msg/String")
Observation = msg_type("pacts_interfaces/msg/Observation")


@pytest.fixture(scope="module")
def producer():
    """A node publishing /cli_rate at 20 Hz and recording what arrives on /cli_in*."""
    use_test_domain()
    context = Context()
    context.init([])
    node = Node("producer", context=context, start_parameter_services=False)
    publisher = node.create_publisher(String, "/cli_rate", 10)
    node.create_timer(0.05, lambda: publisher.publish(String(data="tick")))
    node.received = []
    node.create_subscription(String, "/cli_in", node.received.append, 10)
    node.create_subscription(Observation, "/cli_obs", node.received.append, 10)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    yield node
    executor.shutdown()
    thread.join(5.0)
    context.try_shutdown()


def test_run_calls_a_console_script_with_its_arguments(tmp_path, monkeypatch, capsys):
    make_fake_package(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(sys, "argv", sys.argv[:])
    assert cli.main(["run", FAKE_PACKAGE, "hello", "a", "--ros-args", "-p", "x:=1"]) == 0
    assert capsys.readouterr().out == "hello a --ros-args -p x:=1\n"
    assert cli.main(["run", FAKE_PACKAGE, "helo"]) == 1
    assert ("has no executable 'helo'; it has: crasher, hello, stubborn, talker"
            in capsys.readouterr().err)
    assert cli.main(["run", "no_such_package", "x"]) == 1
    assert "'no_such_package' is not installed" in capsys.readouterr().err


def test_topic_hz_measures_the_rate(producer, capsys):
    assert cli.main(["topic", "hz", "/cli_rate", "--duration", "2.6"]) == 0
    rates = [float(r) for r in re.findall(r"average rate: ([0-9.]+)", capsys.readouterr().out)]
    assert rates
    assert 12.0 < rates[-1] < 28.0  # 20 Hz timer; wide band: 2 shared cores, 1-2 s windows


def test_topic_echo_prints_yaml(producer, capsys):
    assert cli.main(["topic", "echo", "/cli_rate", "--once"]) == 0
    assert capsys.readouterr().out == "data: tick\n---\n"


def test_topic_pub_reaches_a_subscriber(producer, capsys):
    assert cli.main(["topic", "pub", "/cli_in", "std_msgs/msg/String", "{data: from cli}",
                     "--once"]) == 0
    assert "publishing #1: std_msgs.msg.String(data='from cli')" in capsys.readouterr().out
    assert cli.main(["topic", "pub", "/cli_obs", "pacts_interfaces/msg/Observation",
                     "{header: auto, state: [1, 2.5], state_names: [x, y]}", "-t", "1"]) == 0
    assert wait_until(lambda: len(producer.received) == 2)
    text, observation = producer.received
    assert text.data == "from cli"
    assert np.allclose(observation.state, [1.0, 2.5])
    assert abs(observation.header.stamp.sec - time.time()) < 60  # `auto` stamped it now


def test_topic_verbs_explain_bad_input(producer, capsys):
    assert cli.main(["topic", "pub", "/cli_in", "std_msgs/msg/String", "{dta: 1}"]) == 1
    assert "std_msgs/msg/String has no field 'dta'" in capsys.readouterr().err
    assert cli.main(["topic", "pub", "/cli_in", "std_msgs/msg/Strin", "{}"]) == 1
    assert "unknown message type: 'std_msgs/msg/Strin'" in capsys.readouterr().err
    assert cli.main(["topic", "echo", "/nobody_here", "--wait", "0.3"]) == 1
    assert "could not determine the type of topic /nobody_here" in capsys.readouterr().err
    assert cli.main(["topic", "pub", "/cli_in", "std_msgs/msg/String", "[1, 2]"]) == 1
    assert "must be a YAML mapping" in capsys.readouterr().err


def test_topic_list_shows_types(producer, capsys):
    assert cli.main(["topic", "list", "-t", "--spin-time", "1.0"]) == 0
    assert "/cli_rate [std_msgs/msg/String]" in capsys.readouterr().out.splitlines()
