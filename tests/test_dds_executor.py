"""Executors, timers, callback groups, coroutine callbacks, parameters and names of
pacts_ros.dds nodes, within one process (the participant talks to itself over loopback)."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from dds_testing import use_test_domain, wait_until
from pacts_ros.dds.callback_groups import ReentrantCallbackGroup
from pacts_ros.dds.context import Context
from pacts_ros.dds.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterNotDeclaredException,
)
from pacts_ros.dds.executors import (
    ExternalShutdownException,
    MultiThreadedExecutor,
    SingleThreadedExecutor,
)
from pacts_ros.dds.node import Node
from pacts_ros.dds.parameter import Parameter
from pacts_ros.dds.parameter_store import set_parameters_result
from pacts_ros.dds.qos import QoSProfile, qos_profile_latched
from pacts_ros.dds.task import Future
from pacts_ros.interfaces import msg_type

String = msg_type("std_msgs/msg/String")
Trigger = msg_type("std_srvs/srv/Trigger")
Perturb = msg_type("pacts_interfaces/srv/Perturb")


@pytest.fixture(scope="module")
def context():
    use_test_domain()
    ctx = Context()
    ctx.init(["test", "--ros-args", "-p", "seed:=3", "-p", "other:seed:=9",
              "-r", "chatter:=/remapped"])
    yield ctx
    ctx.try_shutdown()


@pytest.fixture
def node(context, request):
    created = Node(request.node.name.split("[")[0][:40], context=context,
                   start_parameter_services=False)
    yield created
    created.destroy_node()


def spin_for(executor, predicate, timeout=5.0):
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return predicate()


def test_publish_subscribe_and_timer_in_one_executor(context, node):
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    received, ticks = [], []
    node.create_subscription(String, "/loop", lambda m: received.append(m.data), 10)
    publisher = node.create_publisher(String, "/loop", 10)
    node.create_timer(0.02, lambda: ticks.append(time.monotonic()))
    assert wait_until(lambda: publisher.get_subscription_count() == 1)
    for i in range(5):
        publisher.publish(String(data=f"m{i}"))
    assert spin_for(executor, lambda: len(received) == 5 and len(ticks) >= 10)
    assert received == [f"m{i}" for i in range(5)]
    gaps = np.diff(ticks)
    assert 0.005 < np.median(gaps) < 0.06  # 20 ms period; loose: 2 shared cores


def test_spin_once_runs_exactly_one_callback(context, node):
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    received = []
    node.create_subscription(String, "/one_at_a_time", lambda m: received.append(m.data), 10)
    publisher = node.create_publisher(String, "/one_at_a_time", 10)
    assert wait_until(lambda: publisher.get_subscription_count() == 1)
    for i in range(3):
        publisher.publish(String(data=f"m{i}"))
    time.sleep(0.2)  # all three are waiting in the reader
    while not received:
        executor.spin_once(timeout_sec=0.1)
    assert received == ["m0"]
    assert spin_for(executor, lambda: len(received) == 3)
    assert received == ["m0", "m1", "m2"]


def test_remaps_and_node_relative_names(context):
    node = Node("pack_red", namespace="skills", context=context, start_parameter_services=False)
    try:
        assert node.get_fully_qualified_name() == "/skills/pack_red"
        assert node.create_publisher(String, "~/beliefs", 1).topic_name == \
            "/skills/pack_red/beliefs"
        # rcl expands a rule's relative source in the node's namespace, like the name itself
        assert node.create_publisher(String, "chatter", 1).topic_name == "/remapped"
        assert node.create_publisher(String, "/chatter", 1).topic_name == "/chatter"
        assert node.create_publisher(String, "/skills/chatter", 1).topic_name == "/remapped"
    finally:
        node.destroy_node()


def test_multithreaded_executor_lets_a_service_call_a_service(context, node):
    group = ReentrantCallbackGroup()
    inner_client = node.create_client(Trigger, "/inner", callback_group=group)

    def inner(_request, response):
        response.success, response.message = True, "inner"
        return response

    def outer(_request, response):
        result = inner_client.call(Trigger.Request(), timeout_sec=5.0)  # blocks this worker
        response.success, response.message = True, f"outer+{result.message}"
        return response

    node.create_service(Trigger, "/inner", inner, callback_group=group)
    node.create_service(Trigger, "/outer", outer, callback_group=group)
    client = node.create_client(Trigger, "/outer", callback_group=group)
    executor = MultiThreadedExecutor(num_threads=3, context=context)
    executor.add_node(node)
    assert client.wait_for_service(5.0) and inner_client.wait_for_service(5.0)
    future = client.call_async(Trigger.Request())
    executor.spin_until_future_complete(future, timeout_sec=10.0)
    executor.shutdown()
    assert future.result().message == "outer+inner"


def test_mutually_exclusive_group_never_overlaps(context, node):
    running, overlaps, calls = [0], [0], [0]
    lock = threading.Lock()

    def slow():
        with lock:
            running[0] += 1
            overlaps[0] = max(overlaps[0], running[0])
        time.sleep(0.01)
        with lock:
            running[0] -= 1
            calls[0] += 1

    node.create_timer(0.005, slow)
    node.create_timer(0.005, slow)  # both in the node's default (mutually exclusive) group
    executor = MultiThreadedExecutor(num_threads=4, context=context)
    executor.add_node(node)
    assert spin_for(executor, lambda: calls[0] >= 10)
    executor.shutdown()
    assert overlaps[0] == 1


def test_coroutine_callbacks_await_futures(context, node):
    helper = node.create_client(Perturb, "/helper")
    node.create_service(Perturb, "/helper",
                        lambda req, resp: (setattr(resp, "message", req.kind.upper()), resp)[1])

    async def front(request, response):
        answer = await helper.call_async(Perturb.Request(kind=request.kind))
        response.success, response.message = True, f"via helper: {answer.message}"
        return response

    node.create_service(Perturb, "/front", front)
    client = node.create_client(Perturb, "/front")
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    assert client.wait_for_service(5.0) and helper.wait_for_service(5.0)
    future = client.call_async(Perturb.Request(kind="unpack red"))
    executor.spin_until_future_complete(future, timeout_sec=10.0)
    assert future.result().message == "via helper: UNPACK RED"


def test_spin_until_future_complete_times_out(context, node):
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    started = time.monotonic()
    future = Future()
    executor.spin_until_future_complete(future, timeout_sec=0.3)
    assert not future.done()
    assert 0.25 < time.monotonic() - started < 2.0


def test_guard_condition_and_callback_errors_reach_spin(context, node):
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    fired = []
    guard = node.create_guard_condition(lambda: fired.append(True))
    guard.trigger()
    assert spin_for(executor, lambda: fired)

    def broken():
        raise RuntimeError("callback failed")

    node.create_timer(0.01, broken)
    with pytest.raises(RuntimeError, match="callback failed"):
        spin_for(executor, lambda: False, timeout=2.0)


def test_undecodable_bytes_are_logged_and_the_node_keeps_serving(context, node, capfd):
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    Observation = msg_type("pacts_interfaces/msg/Observation")
    received = []
    subscription = node.create_subscription(Observation, "/raw_obs", received.append, 10)
    publisher = node.create_publisher(Observation, "/raw_obs", 10)
    assert wait_until(lambda: publisher.get_subscription_count() == 1)
    # Cyclone refuses to write malformed CDR, and matching XTypes information keeps wrong
    # types apart; a peer without type information (rmw_cyclonedds) with another definition
    # of the type can still deliver such bytes. Hand them to the subscription as DDS would.
    subscription.pending.append(b"\x00\x01\x00\x00\xff\xff\xff\x7f")
    executor._enqueue(subscription)
    publisher.publish(Observation(state=[1.0]))
    assert spin_for(executor, lambda: len(received) == 1)
    assert "dropped a message on /raw_obs: could not decode pacts_interfaces/msg/Observation" \
        in capfd.readouterr().err


def test_transient_local_reaches_a_late_subscriber(context, node):
    publisher = node.create_publisher(String, "/latched_local", qos_profile_latched)
    publisher.publish(String(data="first"))
    publisher.publish(String(data="last"))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    received = []
    node.create_subscription(String, "/latched_local", lambda m: received.append(m.data),
                             qos_profile_latched)
    assert spin_for(executor, lambda: received)
    assert received == ["last"]  # depth 1: only the newest sample is kept for late joiners
    volatile = []
    node.create_subscription(String, "/latched_local", lambda m: volatile.append(m.data),
                             QoSProfile(depth=1))
    spin_for(executor, lambda: False, timeout=0.3)
    assert volatile == []


def test_parameters_follow_rclpy_rules(context):
    node = Node("params", context=context, start_parameter_services=False,
                parameter_overrides=[Parameter("threshold", value=0.8)])
    other = Node("other", context=context, start_parameter_services=False)
    typed = Node("typed", context=context, start_parameter_services=False,
                 parameter_overrides=[Parameter("mode", value=1)])
    try:
        assert node.declare_parameter("seed", 0).value == 3  # from -p seed:=3
        assert other.declare_parameter("seed", 0).value == 9  # from -p other:seed:=9
        assert node.declare_parameter("threshold", 0.5).value == 0.8
        assert node.declare_parameter("skill", "pack_red").value == "pack_red"
        with pytest.raises(InvalidParameterTypeException, match="expecting type STRING"):
            typed.declare_parameter("mode", "fast")  # static typing, as rclpy Jazzy
        result = node.set_parameters([Parameter("seed", value="seven")])[0]
        assert not result.successful and "is of type {INTEGER}" in result.reason
        node.add_on_set_parameters_callback(lambda ps: set_parameters_result(
            all(p.value >= 0 for p in ps if p.name.startswith("seed")), "seed must be >= 0"))
        rejected = node.set_parameters([Parameter("seed", value=-1)])[0]
        assert not rejected.successful and rejected.reason == "seed must be >= 0"
        assert node.set_parameters([Parameter("seed", value=11)])[0].successful
        assert node.get_parameter("seed").value == 11
        with pytest.raises(InvalidParameterValueException, match="seed must be >= 0"):
            node.declare_parameter("seed_min", -1)
        with pytest.raises(ParameterNotDeclaredException):
            node.get_parameter("missing")
        listed = node.list_parameters([], 0)
        assert {"seed", "threshold", "skill", "use_sim_time"} <= set(listed.names)
    finally:
        for created in (node, other, typed):
            created.destroy_node()


def test_signal_shutdown_stops_spin_with_external_shutdown(context):
    own = Context()
    own.init([])
    node = Node("spinner", context=own, start_parameter_services=False)
    executor = SingleThreadedExecutor(context=own)
    executor.add_node(node)
    outcome = []

    def spin():
        try:
            executor.spin()
        except ExternalShutdownException:
            outcome.append(time.monotonic())

    thread = threading.Thread(target=spin)
    thread.start()
    time.sleep(0.2)
    stopped = time.monotonic()
    own.stop_from_signal()
    thread.join(5.0)
    assert outcome and outcome[0] - stopped < 1.0
    own.shutdown()  # after a signal, shutdown() still releases the participant, quietly
    assert not own.ok()
    with pytest.raises(RuntimeError, match="already shut down"):
        own.shutdown()
