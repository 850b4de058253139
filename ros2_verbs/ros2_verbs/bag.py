"""Record topics into a rosbag2 bag (MCAP storage, version 9, rosbags' writer), straight from the
wire, with an rclpy node.

    recorder = BagRecorder(node, "run1", topics=["/observation", "/action"])
    rclpy.spin(node)          # or any executor spinning `node`
    recorder.close()

Samples are stored as the CDR bytes that arrived (raw subscriptions), so nothing is decoded;
topics that appear later are picked up by a discovery timer. Each connection carries the type's
definition and RIHS01 hash from a rosbags typestore filled with the installed .msg files, and
the offered QoS of its publishers, so `ros2 bag info`/`play`, rosbags and `pacts-ros bag` read
the result.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from .interfaces import UnknownInterfaceError, msg_type

BAG_VERSION = 9  # the rosbag2 format version ROS 2 Jazzy writes
_store_lock = threading.Lock()
_store: Any = None


class BagRecorder:
    def __init__(self, node: Node, output: str | Path, topics: list[str] | None = None, *,
                 discovery_period_s: float = 0.5, depth: int = 1000,
                 include_hidden: bool = False) -> None:
        """Record `topics` (None: every topic discovered) into the new bag directory `output`."""
        if topics is not None and not topics:
            raise ValueError("give at least one topic to record, or None for all of them")
        self._node = node
        self._topics = None if topics is None else {_absolute(t) for t in topics}
        self._include_hidden = include_hidden
        self._depth = depth
        self._lock = threading.Lock()
        self._writer = Writer(Path(output), version=BAG_VERSION,
                              storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self._subscriptions: list[Any] = []
        self._skipped: set[str] = set()
        self._closed = False
        self.message_counts: dict[str, int] = {}
        self._timer = None
        try:
            self.discover()
            if not self._all_subscribed():
                self._timer = node.create_timer(discovery_period_s, self.discover)
        except BaseException:  # Ctrl-C while subscribing, say: still leave a readable bag
            self.close()
            raise

    @property
    def path(self) -> Path:
        return self._writer.path

    def _all_subscribed(self) -> bool:
        return self._topics is not None and self._topics <= set(self._connections) | self._skipped

    def discover(self) -> None:
        """Subscribe to wanted topics that have publishers and appeared since the last look."""
        with self._lock:
            if self._closed:
                return
        for topic, types in self._node.get_topic_names_and_types():
            if topic in self._connections or topic in self._skipped:
                continue
            if self._topics is None:
                if topic_or_service_is_hidden(topic) and not self._include_hidden:
                    continue
            elif topic not in self._topics:
                continue
            publishers = self._node.get_publishers_info_by_topic(topic)
            if publishers:
                self._subscribe(topic, types[0], publishers)
        if self._timer is not None and self._all_subscribed():
            self._node.get_logger().info("All requested topics are subscribed. "
                                         "Stopping discovery...")
            self._node.destroy_timer(self._timer)
            self._timer = None

    def _subscribe(self, topic: str, typename: str, publishers: list[Any]) -> None:
        try:
            cls = msg_type(typename)
            store = typestore_with(typename)
        except (UnknownInterfaceError, ValueError, LookupError) as exc:
            self._skipped.add(topic)
            self._node.get_logger().warning(f"not recording {topic}: {exc}")
            return
        offered = [p.qos_profile for p in publishers]
        with self._lock:
            if self._closed:
                return
            connection = self._writer.add_connection(
                topic, typename, typestore=store, serialization_format="cdr",
                offered_qos_profiles=[to_rosbags_qos(q) for q in offered])
            self._connections[topic] = connection
            self.message_counts[topic] = 0
        qos = QoSProfile(
            depth=self._depth,
            reliability=ReliabilityPolicy.RELIABLE if all(
                q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
            else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if all(
                q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
            else DurabilityPolicy.VOLATILE)
        self._subscriptions.append(self._node.create_subscription(
            cls, topic, lambda data, t=topic: self._write(t, data), qos, raw=True))
        self._node.get_logger().info(f"Subscribed to topic '{topic}'")

    def _write(self, topic: str, data: bytes) -> None:
        with self._lock:
            if self._closed:
                return
            self._writer.write(self._connections[topic], time.time_ns(), data)
            self.message_counts[topic] += 1

    def close(self) -> None:
        """Stop recording and write the bag's metadata."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
        for subscription in self._subscriptions:
            self._node.destroy_subscription(subscription)
        with self._lock:
            self._writer.close()

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *_exc: Any) -> None:
        self.close()


def _absolute(topic: str) -> str:
    return topic if topic.startswith("/") else "/" + topic


def typestore_with(typename: str) -> Any:
    """The shared rosbags Jazzy typestore, with `typename` and the types it uses registered from
    the installed .msg files where the store lacks them (our own interfaces, for instance)."""
    global _store
    with _store_lock:
        if _store is None:
            _store = get_typestore(Stores.ROS2_JAZZY)
        _register(_store, typename, set())
        return _store


def _register(store: Any, typename: str, seen: set[str]) -> None:
    if typename in store.types or typename in seen:
        return
    seen.add(typename)
    package, kind, name = typename.split("/")
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise LookupError(f"no package {package} provides {typename}") from None
    path = share / kind / f"{name}.{kind}"
    if not path.is_file():
        raise LookupError(f"no definition of {typename} at {path}")
    found = get_types_from_msg(path.read_text(), typename)
    for _consts, fields in found.values():
        for _field_name, (_node_type, detail) in fields:
            for used in _used_names(detail):
                _register(store, used, seen)
    store.register(found)


def _used_names(detail: Any) -> list[str]:
    """Message names inside a rosbags field description (nested in arrays and sequences)."""
    if isinstance(detail, str):
        return [detail] if detail.count("/") == 2 else []
    if isinstance(detail, tuple):
        return [n for part in detail for n in _used_names(part)]
    return []


def _qos_time(duration: Any) -> QosTime:
    seconds, nanoseconds = divmod(int(duration.nanoseconds), 1_000_000_000)
    return QosTime(sec=seconds, nsec=nanoseconds)


def to_rosbags_qos(profile: QoSProfile) -> Qos:
    """rclpy's QoS as rosbags' (the enums share rmw's numbering), for offered_qos_profiles."""
    return Qos(history=QosHistory(int(profile.history)), depth=int(profile.depth),
               reliability=QosReliability(int(profile.reliability)),
               durability=QosDurability(int(profile.durability)),
               deadline=_qos_time(profile.deadline), lifespan=_qos_time(profile.lifespan),
               liveliness=QosLiveliness(int(profile.liveliness)),
               liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
               avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))
