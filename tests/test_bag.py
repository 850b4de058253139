"""rosbag2 MCAP bags written from the wire by BagRecorder / `bag record` over rclpy, read back
independently by rosbags' AnyReader (with the definitions stored in the bag), and played."""

from __future__ import annotations

import array
import sys

import numpy as np
import pytest
import rclpy
import yaml
from pacts_ros.spin import BackgroundSpin
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros2_verbs.bag import BagRecorder
from ros2_verbs.cli_common import type_hash_string
from ros2_verbs.interfaces import msg_type
from ros_testing import (
    Process,
    rosbags_store,
    sample_messages,
    to_rosbags,
    use_test_domain,
    wait_until,
)
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability

from ros2_verbs import cli

Observation = msg_type("pacts_interfaces/msg/Observation")
PlanStatus = msg_type("pacts_interfaces/msg/PlanStatus")
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Spun:
    """A node in a context of its own, spun by a background thread."""

    def __init__(self, name: str) -> None:
        self.context = Context()
        rclpy.init(args=[], context=self.context)
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.spinner = BackgroundSpin(self.executor)

    def close(self) -> None:
        self.spinner.stop()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def producer():
    use_test_domain()
    spun = Spun("bag_producer")
    yield spun.node
    spun.close()


def same(got, want, where: str = "") -> None:
    """Field-by-field equality of a rosbags message and to_rosbags() of what was sent."""
    if hasattr(want, "__dataclass_fields__"):
        assert type(got).__name__ == type(want).__name__, where
        for name in want.__dataclass_fields__:
            if name != "__msgtype__":
                same(getattr(got, name), getattr(want, name), f"{where}.{name}")
    elif isinstance(want, (np.ndarray, array.array)):
        assert np.array_equal(np.asarray(got), np.asarray(want)), where
    elif isinstance(want, list):
        assert len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            same(g, w, f"{where}[{i}]")
    elif isinstance(want, bytes):  # a `byte` field
        assert int(got) == want[0], where
    else:
        assert got == want, where


def read_bag(path):
    with AnyReader([path]) as reader:  # decodes with the definitions stored in the bag
        connections = {c.topic: c for c in reader.connections}
        messages: dict[str, list] = {}
        for connection, _stamp, raw in reader.messages():
            messages.setdefault(connection.topic, []).append(
                reader.deserialize(raw, connection.msgtype))
    return connections, messages


def test_recorder_writes_an_mcap_bag_that_rosbags_reads_back(producer, tmp_path):
    samples = sample_messages(msg_type)
    publishers = {name: producer.create_publisher(type(message), "/bag/" + name.split("/")[-1],
                                                  100)
                  for name, message in samples.items() if name != "pacts_interfaces/msg/PlanStatus"}
    status = producer.create_publisher(PlanStatus, "/bag/status", LATCHED)
    status.publish(samples["pacts_interfaces/msg/PlanStatus"])  # before the recorder exists
    recorder_side = Spun("bag_recorder")
    try:
        recorder = BagRecorder(recorder_side.node, tmp_path / "run", topics=None,
                               discovery_period_s=0.1)
        wanted = {"/bag/status", *("/bag/" + n.split("/")[-1] for n in publishers)}
        assert wait_until(lambda: wanted <= set(recorder.message_counts), 15)
        assert wait_until(lambda: all(p.get_subscription_count() == 1
                                      for p in publishers.values()), 15)
        rng = np.random.default_rng(3)
        sent = [rng.standard_normal(6).astype(np.float32) for _ in range(30)]
        observations = publishers["pacts_interfaces/msg/Observation"]
        for state in sent:
            observations.publish(Observation(state=state, state_names=list("abcdef")))
        for name, publisher in publishers.items():
            if name != "pacts_interfaces/msg/Observation":
                publisher.publish(samples[name])
        assert wait_until(lambda: recorder.message_counts["/bag/Observation"] == 30
                          and all(recorder.message_counts[t] == 1 for t in wanted
                                  if t != "/bag/Observation"), 15)
        recorder.close()
        assert recorder.path == tmp_path / "run"
    finally:
        recorder_side.close()

    bag = tmp_path / "run"
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["version"] == 9 and metadata["storage_identifier"] == "mcap"
    assert list(bag.glob("*.mcap"))
    connections, messages = read_bag(bag)
    for name in samples:
        topic = "/bag/status" if name.endswith("PlanStatus") else "/bag/" + name.split("/")[-1]
        assert connections[topic].msgtype == name
        # the hash a ROS 2 publisher announces for the type, as rosbag2 stores it
        offered = producer.get_publishers_info_by_topic(topic)[0].topic_type_hash
        assert connections[topic].digest == type_hash_string(offered)
    status_qos = connections["/bag/status"].ext.offered_qos_profiles
    assert [q.durability for q in status_qos] == [QosDurability.TRANSIENT_LOCAL]

    store = rosbags_store()
    got_states = messages["/bag/Observation"]
    assert len(got_states) == 30
    for got, want in zip(got_states, sent, strict=True):
        assert np.array_equal(got.state, want) and got.state_names == list("abcdef")
    for name, message in samples.items():
        if name == "pacts_interfaces/msg/Observation":
            continue
        topic = "/bag/status" if name.endswith("PlanStatus") else "/bag/" + name.split("/")[-1]
        (got,) = messages[topic]
        same(got, to_rosbags(message, store), name)


def test_bag_record_info_play_verbs(producer, tmp_path, capsys):
    publisher = producer.create_publisher(Observation, "/bag/timed", 10)
    counter = iter(range(10**6))
    timer = producer.create_timer(0.05, lambda: publisher.publish(
        Observation(state=[float(next(counter))], state_names=["n"])))
    out = tmp_path / "cli_bag"
    assert cli.main(["bag", "record", "-o", str(out), "/bag/timed", "--duration", "1.5"]) == 0
    assert f"wrote {out} (/bag/timed: " in capsys.readouterr().out
    producer.destroy_timer(timer)

    assert cli.main(["bag", "info", str(out)]) == 0
    info = capsys.readouterr().out
    _connections, messages = read_bag(out)
    recorded = [float(m.state[0]) for m in messages["/bag/timed"]]
    assert len(recorded) >= 5  # 20 Hz for ~1 s after discovery; loose for 2 shared cores
    assert recorded == sorted(recorded)
    (mcap,) = out.glob("*.mcap")
    lines = info.splitlines()
    assert lines[0] == "" and lines[1] == f"Files:             {mcap.name}"
    assert "Storage id:        mcap" in lines
    assert f"Messages:          {len(recorded)}" in lines
    assert (f"Topic information: Topic: /bag/timed | Type: pacts_interfaces/msg/Observation | "
            f"Count: {len(recorded)} | Serialization Format: cdr") in lines
    assert any(line.startswith("Duration:          ") and line.endswith("s") for line in lines)

    played: list[float] = []
    producer.create_subscription(Observation, "/bag/timed",
                                 lambda m: played.append(float(m.state[0])),
                                 QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    assert cli.main(["bag", "play", str(out), "--rate", "4", "-w", "1"]) == 0
    assert wait_until(lambda: len(played) == len(recorded), 10)
    assert played == recorded

    assert cli.main(["bag", "record", "-o", str(out), "/bag/timed"]) == 1
    assert "exists already" in capsys.readouterr().err
    assert cli.main(["bag", "record", "-o", str(tmp_path / "x")]) == 1
    assert "name the topics to record, or pass -a/--all" in capsys.readouterr().err
    assert cli.main(["bag", "info", str(tmp_path / "nothing")]) == 1
    assert "no rosbag2 bag at" in capsys.readouterr().err


def test_bag_record_closes_the_bag_on_ctrl_c(producer, tmp_path):
    status = producer.create_publisher(PlanStatus, "/bag/ctrl_c", LATCHED)
    status.publish(PlanStatus(goal="(packed red)", message="latched"))
    out = tmp_path / "interrupted"
    record = Process([sys.executable, "-P", "-m", "ros2_verbs.cli", "bag", "record", "-a",
                      "-o", str(out)])
    record.wait_for_line("Subscribed to topic '/bag/ctrl_c'", stream="stderr")
    assert record.interrupt() == 0
    assert not [line for line in record.stderr if "Traceback" in line]
    connections, _messages = read_bag(out)  # a closed bag: metadata written, MCAP readable
    assert connections["/bag/ctrl_c"].msgtype == "pacts_interfaces/msg/PlanStatus"
    assert not any("/_action/" in topic for topic in connections)
