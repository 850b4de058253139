"""The ROS graph over DDS: our ros_discovery_info announcements and a cache of everyone's.

Topics and services come from DDS built-in discovery (what `ros2 topic list` reads); nodes come
from the ParticipantEntitiesInfo snapshots every ROS participant publishes on
`ros_discovery_info` (what `ros2 node list` reads).
"""

from __future__ import annotations

import threading
import time
from collections import defaultdict
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from cyclonedds.builtin import (
    BuiltinDataReader,
    BuiltinTopicDcpsParticipant,
    BuiltinTopicDcpsPublication,
    BuiltinTopicDcpsSubscription,
)
from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader

from . import wire
from .idl import ros_type_name
from .qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    dds_qos,
    qos_profile_latched,
)
from .typesupport import registry

if TYPE_CHECKING:
    from .context import Context

DISCOVERY_TOPIC = "ros_discovery_info"
DISCOVERY_TYPE = "rmw_dds_common/msg/ParticipantEntitiesInfo"
_ALIVE = SampleState.Any | ViewState.Any | InstanceState.Alive
_MAX_SAMPLES = 4096  # per read; discovery data of a whole robot fits


@dataclass
class NodeEntities:
    """One node's announced endpoints (Gids are 16-byte DDSI GUIDs)."""

    namespace: str
    name: str
    readers: list[bytes] = field(default_factory=list)
    writers: list[bytes] = field(default_factory=list)


@dataclass(frozen=True)
class Endpoint:
    """A discovered DDS reader or writer."""

    gid: bytes
    participant: bytes
    topic: str  # DDS topic name
    dds_type: str
    qos: Any

    @property
    def ros_type(self) -> str | None:
        ros = ros_type_name(self.dds_type)
        if ros is None:
            return None
        for suffix in ("_Request", "_Response"):
            if "/srv/" in ros and ros.endswith(suffix):
                return ros[: -len(suffix)]
        return ros


def _gid_message(gid: bytes) -> Any:
    import numpy as np

    cls = registry().message_class("rmw_dds_common/msg/Gid")
    return cls(data=np.frombuffer(gid.ljust(16, b"\0")[:16], np.uint8))


class DiscoveryPublisher:
    """Announces this participant's nodes; republishes the whole snapshot on every change."""

    def __init__(self, context: Context) -> None:
        self._context = context
        self._lock = threading.Lock()
        self._codec = registry().codec(DISCOVERY_TYPE)
        topic = context.topic(DISCOVERY_TOPIC, DISCOVERY_TYPE)
        user_data = f"typehash={registry().type_hash(DISCOVERY_TYPE)};".encode()
        self._writer = DataWriter(
            context.participant, topic, dds_qos(qos_profile_latched, writer=True,
                                                user_data=user_data)
        )

    def publish(self, nodes: list[NodeEntities]) -> None:
        info_cls = registry().message_class(DISCOVERY_TYPE)
        node_cls = registry().message_class("rmw_dds_common/msg/NodeEntitiesInfo")
        message = info_cls(
            gid=_gid_message(self._context.participant_gid),
            node_entities_info_seq=[
                node_cls(
                    node_namespace=n.namespace,
                    node_name=n.name,
                    reader_gid_seq=[_gid_message(g) for g in n.readers],
                    writer_gid_seq=[_gid_message(g) for g in n.writers],
                )
                for n in nodes
            ],
        )
        with self._lock:
            wire.write(self._writer, self._codec.serialize(message))

    def close(self) -> None:
        wire.delete(self._writer)


class GraphCache:
    """What this participant has discovered; every query first drains new discovery data."""

    def __init__(self, context: Context) -> None:
        participant = context.participant
        self._lock = threading.Lock()
        self._participants = BuiltinDataReader(participant, BuiltinTopicDcpsParticipant)
        self._publications = BuiltinDataReader(participant, BuiltinTopicDcpsPublication)
        self._subscriptions = BuiltinDataReader(participant, BuiltinTopicDcpsSubscription)
        self._alive = {
            reader: ReadCondition(reader, _ALIVE)
            for reader in (self._participants, self._publications, self._subscriptions)
        }
        self._codec = registry().codec(DISCOVERY_TYPE)
        profile = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                             durability=qos_profile_latched.durability)
        self._discovery = DataReader(
            participant, context.topic(DISCOVERY_TOPIC, DISCOVERY_TYPE),
            dds_qos(profile, writer=False),
        )
        self._snapshots: dict[bytes, list[NodeEntities]] = {}

    def _alive_samples(self, reader: BuiltinDataReader) -> list[Any]:
        return reader.read(N=_MAX_SAMPLES, condition=self._alive[reader])

    def _refresh(self) -> set[bytes]:
        """Drain discovery snapshots; returns the GUIDs of live participants."""
        for data, info in wire.take(self._discovery, _MAX_SAMPLES):
            if not info.valid_data:
                continue
            try:
                message = self._codec.deserialize(data)
            except ValueError:
                continue  # a peer speaking another layout (e.g. Humble's 24-byte Gids)
            gid = bytes(message.gid.data)
            self._snapshots[gid] = [
                NodeEntities(
                    namespace=n.node_namespace,
                    name=n.node_name,
                    readers=[bytes(g.data) for g in n.reader_gid_seq],
                    writers=[bytes(g.data) for g in n.writer_gid_seq],
                )
                for n in message.node_entities_info_seq
            ]
        alive = {p.key.bytes for p in self._alive_samples(self._participants)}
        for gid in list(self._snapshots):
            if gid not in alive:
                del self._snapshots[gid]
        return alive

    def nodes(self) -> list[NodeEntities]:
        with self._lock:
            self._refresh()
            return [node for snapshot in self._snapshots.values() for node in snapshot]

    def endpoints(self, *, writers: bool) -> list[Endpoint]:
        reader = self._publications if writers else self._subscriptions
        with self._lock:
            samples = self._alive_samples(reader)
        return [
            Endpoint(
                gid=s.key.bytes,
                participant=s.participant_key.bytes,
                topic=s.topic_name,
                dds_type=s.type_name,
                qos=s.qos,
            )
            for s in samples
        ]

    def topic_names_and_types(self) -> dict[str, set[str]]:
        """ROS topic -> ROS type names, from every discovered reader and writer."""
        found: dict[str, set[str]] = defaultdict(set)
        for endpoint in self.endpoints(writers=True) + self.endpoints(writers=False):
            topic = wire.ros_topic_of(endpoint.topic)
            if topic is not None and endpoint.ros_type:
                found[topic].add(endpoint.ros_type)
        return dict(found)

    def service_names_and_types(self) -> dict[str, set[str]]:
        found: dict[str, set[str]] = defaultdict(set)
        for endpoint in self.endpoints(writers=True) + self.endpoints(writers=False):
            service = wire.ros_service_of(endpoint.topic)
            if service is not None and endpoint.ros_type:
                found[service].add(endpoint.ros_type)
        return dict(found)

    def close(self) -> None:
        for reader in (self._participants, self._publications, self._subscriptions,
                       self._discovery):
            wire.delete(reader)


def settle(graph: GraphCache, max_s: float, quiet_s: float = 0.3, min_s: float = 0.3) -> None:
    """Wait until discovery stops changing (or max_s passes): all a daemon-less CLI can do."""
    start = time.monotonic()
    last_change = start
    previous: Any = None
    while True:
        now = time.monotonic()
        snapshot = (
            sorted((n.namespace, n.name, len(n.readers), len(n.writers)) for n in graph.nodes()),
            sorted((e.topic, e.dds_type) for e in graph.endpoints(writers=True)),
            sorted((e.topic, e.dds_type) for e in graph.endpoints(writers=False)),
        )
        if snapshot != previous:
            previous, last_change = snapshot, now
        elapsed = now - start
        if elapsed >= max_s or (elapsed >= min_s and now - last_change >= quiet_s):
            return
        time.sleep(0.05)


def wait_for_topic_types(graph: GraphCache, topic: str, wait_s: float) -> set[str]:
    """The ROS types seen on a topic; waits up to wait_s for the first endpoint."""
    deadline = time.monotonic() + wait_s
    while True:
        types = graph.topic_names_and_types().get(topic, set())
        if types or time.monotonic() >= deadline:
            return types
        time.sleep(0.05)


def wait_for_publisher(graph: GraphCache, topic: str, wait_s: float) -> bool:
    deadline = time.monotonic() + wait_s
    while not publishers_of(graph, topic):
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.05)
    return True


def publishers_of(graph: GraphCache, topic: str) -> list[Endpoint]:
    return [e for e in graph.endpoints(writers=True) if e.topic == wire.topic_dds_name(topic)]


def matching_reader_qos(graph: GraphCache, topic: str, depth: int) -> QoSProfile:
    """A reader profile every current publisher can serve (rosbag2 and ros2 CLI adapt the
    same way): reliable only if all are, transient_local only if all are."""
    writers = publishers_of(graph, topic)
    reliable = bool(writers) and all(_has_policy(e.qos, "Reliability.Reliable") for e in writers)
    latched = bool(writers) and all(
        _has_policy(e.qos, "Durability.TransientLocal") for e in writers
    )
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _has_policy(qos: Any, name: str) -> bool:
    return any(type(policy).__name__ == name for policy in qos or [])
