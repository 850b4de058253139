"""rosbag2 MCAP bags written from the wire by BagRecorder / `bag record`, read back by rosbags."""

from __future__ import annotations

import threading

import numpy as np
import pytest
import yaml
from dds_testing import use_test_domain, wait_until
from pacts_ros.bag import BagRecorder
from pacts_ros.dds.context import Context
from pacts_ros.dds.executors import SingleThreadedExecutor
from pacts_ros.dds.node import Node
from pacts_ros.dds.qos import qos_profile_latched
from pacts_ros.interfaces import msg_type
from rosbags.highlevel import AnyReader

from pacts_ros import cli

Observation = msg_type("pacts_interfaces/msg/Observation")
PlanStatus = msg_type("pacts_interfaces/msg/PlanStatus")


class Spun:
    """A node in a context of its own, spun by a background thread."""

    def __init__(self, name: str) -> None:
        self.context = Context()
        self.context.init([])
        self.node = Node(name, context=self.context, start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.executor.shutdown()
        self.thread.join(5.0)
        self.context.try_shutdown()


@pytest.fixture
def producer():
    use_test_domain()
    spun = Spun("bag_producer")
    yield spun.node
    spun.close()


def test_recorder_writes_an_mcap_bag_that_rosbags_reads_back(producer, tmp_path):
    observations = producer.create_publisher(Observation, "/bag/observation", 100)
    status = producer.create_publisher(PlanStatus, "/bag/status", qos_profile_latched)
    status.publish(PlanStatus(goal="(packed red)", state=PlanStatus.PLANNING,
                              message="latched before recording"))
    recorder_side = Spun("bag_recorder")
    try:
        recorder = BagRecorder(recorder_side.node, tmp_path / "run", topics=None,
                               discovery_period_s=0.1)
        assert wait_until(lambda: {"/bag/observation", "/bag/status"}
                          <= set(recorder.message_counts), 10)
        assert wait_until(lambda: observations.get_subscription_count() == 1, 10)
        rng = np.random.default_rng(3)
        sent = [rng.standard_normal(6).astype(np.float32) for _ in range(30)]
        for state in sent:
            observations.publish(Observation(state=state, state_names=list("abcdef")))
        assert wait_until(lambda: recorder.message_counts["/bag/observation"] == 30, 10)
        recorder.close()
    finally:
        recorder_side.close()
    bag = tmp_path / "run"
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["version"] == 9 and metadata["storage_identifier"] == "mcap"
    assert list(bag.glob("*.mcap"))
    with AnyReader([bag]) as reader:  # decodes with the definitions stored in the bag
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == {"/bag/observation": "pacts_interfaces/msg/Observation",
                         "/bag/status": "pacts_interfaces/msg/PlanStatus"}
        states, statuses = [], []
        for connection, _stamp, raw in reader.messages():
            message = reader.deserialize(raw, connection.msgtype)
            (states if connection.topic == "/bag/observation" else statuses).append(message)
    assert len(states) == 30
    for got, want in zip(states, sent, strict=True):
        assert np.array_equal(got.state, want) and got.state_names == list("abcdef")
    assert [s.message for s in statuses] == ["latched before recording"]


def test_bag_record_and_info_verbs(producer, tmp_path, capsys):
    publisher = producer.create_publisher(Observation, "/bag/timed", 10)
    producer.create_timer(0.05, lambda: publisher.publish(Observation(state=[1.0])))
    out = tmp_path / "cli_bag"
    assert cli.main(["bag", "record", "-o", str(out), "/bag/timed", "--duration", "1.5"]) == 0
    assert f"wrote {out} (/bag/timed: " in capsys.readouterr().out
    assert cli.main(["bag", "info", str(out)]) == 0
    info = capsys.readouterr().out
    count = int(info.split("Count: ")[1].split(" ")[0])
    assert "Topic: /bag/timed | Type: pacts_interfaces/msg/Observation" in info
    assert count >= 5  # 20 Hz for ~1 s after discovery; loose for 2 shared cores
    assert cli.main(["bag", "record", "-o", str(out), "/bag/timed"]) == 1
    assert "exists already" in capsys.readouterr().err
    assert cli.main(["bag", "record", "-o", str(tmp_path / "x")]) == 1
    assert "name the topics to record, or pass -a/--all" in capsys.readouterr().err
