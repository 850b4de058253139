"""Two real processes: this test and tests/dds_peer.py (a node written against
pacts_ros.backend), talking the ROS 2 wire protocol over loopback in a domain of their own."""

from __future__ import annotations

import threading

import pytest
import yaml
from dds_testing import (
    cli,
    rosbags_store,
    sample_messages,
    start_peer,
    to_rosbags,
    unpadded_equal,
    use_test_domain,
    wait_until,
)
from pacts_ros.dds.context import Context
from pacts_ros.dds.executors import SingleThreadedExecutor
from pacts_ros.dds.node import Node
from pacts_ros.dds.qos import qos_profile_latched
from pacts_ros.interfaces import msg_type

from pacts_ros import cli as pacts_cli

String = msg_type("std_msgs/msg/String")
Trigger = msg_type("std_srvs/srv/Trigger")
Perturb = msg_type("pacts_interfaces/srv/Perturb")


@pytest.fixture(scope="module")
def peer(tmp_path_factory):
    use_test_domain()
    params = tmp_path_factory.mktemp("params") / "peer.yaml"
    params.write_text(yaml.safe_dump({
        "/**": {"ros__parameters": {"threshold": 0.7}},
        "dds_peer": {"ros__parameters": {"env": "cube_packing", "names": ["x", "y"],
                                         "seed": 1}},
    }))
    process = start_peer("--params-file", str(params), "-p", "seed:=3")
    yield process
    assert process.interrupt() == 0  # SIGINT: the node shuts down cleanly


@pytest.fixture(scope="module")
def local(peer):
    """This process's node, spun by an executor thread for the whole module."""
    context = Context()
    context.init([])
    node = Node("tester", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    yield node
    executor.shutdown()
    context.try_shutdown()
    thread.join(5.0)


def call(node, srv, name, request, timeout=10.0):
    client = node.create_client(srv, name)
    assert client.wait_for_service(timeout), f"{name} never appeared"
    return client.call(request, timeout_sec=timeout)


def test_every_type_crosses_processes_with_rosbags_bytes(local):
    store = rosbags_store()
    samples = sample_messages(msg_type)
    decoded, raw = {}, {}
    publishers = {}
    for typename in samples:
        short = typename.rsplit("/", 1)[1]
        cls = msg_type(typename)
        local.create_subscription(cls, f"/echo_out/{short}",
                                  lambda m, t=typename: decoded.setdefault(t, m), 10)
        local.create_subscription(cls, f"/echo_out/{short}",
                                  lambda b, t=typename: raw.setdefault(t, b), 10, raw=True)
        publishers[typename] = local.create_publisher(cls, f"/echo_in/{short}", 10)
    assert wait_until(lambda: all(p.get_subscription_count() == 1
                                  for p in publishers.values()), 20)
    assert wait_until(lambda: all(s.get_publisher_count() == 1
                                  for s in local.subscriptions), 20)
    for typename, message in samples.items():
        publishers[typename].publish(message)
    assert wait_until(lambda: len(decoded) == len(raw) == len(samples), 20)
    for typename, message in samples.items():
        assert decoded[typename] == message, typename
        reference = bytes(store.serialize_cdr(to_rosbags(message, store), typename))
        assert unpadded_equal(bytes(raw[typename]), reference), typename


def test_service_round_trips_of_every_service_type(local):
    reply = call(local, Trigger, "/peer/trigger", Trigger.Request())
    assert reply.success and reply.message.endswith("env=cube_packing")
    SetGoal = msg_type("pacts_interfaces/srv/SetGoal")
    goal = call(local, SetGoal, "/peer/set_goal", SetGoal.Request(goal="(packed red)"))
    assert goal.accepted and list(goal.plan) == ["(packed red)", "done"]
    SetBool = msg_type("std_srvs/srv/SetBool")
    assert call(local, SetBool, "/peer/set_flag", SetBool.Request(data=True)).message == \
        "flag=True"
    echoed = call(local, Perturb, "/peer/echo", Perturb.Request(kind="unpack red"))
    assert echoed.success and echoed.message == "unpack red"


def test_two_concurrent_clients_get_only_their_own_replies(local):
    first = local.create_client(Perturb, "/peer/echo")
    second = local.create_client(Perturb, "/peer/echo")
    assert first.wait_for_service(10) and second.wait_for_service(10)
    for round_ in range(5):
        futures = []
        # 10 outstanding at once, interleaved on the one shared reply topic; 10 is the depth
        # of ROS's default service QoS (a bigger burst may be dropped, in ROS 2 as here).
        for i in range(5):
            futures.append(("a", i, first.call_async(Perturb.Request(kind=f"a-{round_}-{i}"))))
            futures.append(("b", i, second.call_async(Perturb.Request(kind=f"b-{round_}-{i}"))))
        assert wait_until(lambda: all(f.done() for _, _, f in futures), 10)  # noqa: B023
        for owner, i, future in futures:
            assert future.result().message == f"{owner}-{round_}-{i}"


def test_late_subscriber_receives_the_latched_status(local):
    received = []
    local.create_subscription(msg_type("pacts_interfaces/msg/PlanStatus"), "/peer/status",
                              received.append, qos_profile_latched)
    assert wait_until(lambda: received, 10)
    assert received[0].message == "latched" and received[0].goal == "(packed red)"


def test_node_list_comes_from_ros_discovery_info(local):
    result = cli("node", "list")
    assert result.returncode == 0, result.stderr
    names = result.stdout.split()
    assert "/dds_peer" in names and "/tester" in names
    assert not any(name.startswith("/_pacts_ros") for name in names)  # the CLI's own node


def test_parameters_from_yaml_files_and_overrides(local, capsys):
    def param(*args):
        code = pacts_cli.main(["param", *args])
        return code, capsys.readouterr().out.strip()

    assert param("get", "/dds_peer", "env") == (0, "String value is: cube_packing")
    assert param("get", "/dds_peer", "threshold") == (0, "Double value is: 0.7")
    assert param("get", "/dds_peer", "seed") == (0, "Integer value is: 3")  # -p wins: later
    assert param("get", "/dds_peer", "names") == (0, "String values are: ['x', 'y']")
    assert param("set", "/dds_peer", "seed", "5") == (0, "Set parameter successful")
    assert param("get", "/dds_peer", "seed") == (0, "Integer value is: 5")
    code, out = param("set", "/dds_peer", "seed", "five")
    assert code == 1 and "is of type {INTEGER}" in out
    code, out = param("list", "/dds_peer")
    assert code == 0 and {"env", "names", "seed", "threshold"} <= set(out.split())


def test_inconsistent_action_chunk_is_rejected_and_the_peer_keeps_serving(local, peer):
    verdicts = []
    local.create_subscription(String, "/peer/verdicts", lambda m: verdicts.append(m.data), 10)
    ActionChunk = msg_type("pacts_interfaces/msg/ActionChunk")
    publisher = local.create_publisher(ActionChunk, "/action", 10)
    assert wait_until(lambda: publisher.get_subscription_count() == 1, 10)
    assert wait_until(lambda: local.count_publishers("/peer/verdicts") == 1, 10)
    publisher.publish(ActionChunk(skill="pack_red", horizon=4, action_dim=2,
                                  actions=[0.0] * 5))
    publisher.publish(ActionChunk(skill="pack_red", horizon=1, action_dim=2,
                                  actions=[0.1, 0.2], execute_steps=1))
    assert wait_until(lambda: len(verdicts) == 2, 10)
    assert verdicts[0] == ("rejected: pacts_interfaces/msg/ActionChunk: horizon (4) x "
                           "action_dim (2) = 8, but actions holds 5 values (skill 'pack_red')")
    assert verdicts[1] == "accepted pack_red"
    assert any("rejected an action chunk" in line for line in peer.stderr)
    assert call(local, Trigger, "/peer/trigger", Trigger.Request()).success


def test_unknown_service_type_is_a_clear_error_and_the_peer_keeps_serving(local):
    result = cli("service", "call", "/peer/trigger", "nowhere_msgs/srv/Nope", "--wait", "1")
    assert result.returncode == 1
    assert "unknown service type: 'nowhere_msgs/srv/Nope' is not in rosbags'" in result.stderr
    assert "Traceback" not in result.stderr
    result = cli("service", "call", "/peer/trigger", "std_srvs/srv/Trigger")
    assert result.returncode == 0, result.stderr
    assert "success=True" in result.stdout


def test_topic_and_service_lists_name_types(local, capsys):
    assert pacts_cli.main(["topic", "list", "-t"]) == 0
    topics = capsys.readouterr().out
    assert "/peer/status [pacts_interfaces/msg/PlanStatus]" in topics
    assert pacts_cli.main(["service", "list", "-t"]) == 0
    services = capsys.readouterr().out
    assert "/peer/trigger [std_srvs/srv/Trigger]" in services
    assert "/dds_peer/get_parameters [rcl_interfaces/srv/GetParameters]" in services
