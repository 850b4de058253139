"""Record topics into a rosbag2 bag (MCAP storage, rosbags' writer), straight from the wire.

    recorder = BagRecorder(node, "run1", topics=["/observation", "/action"])
    rclpy.spin(node)          # or any executor spinning `node`
    recorder.close()

Samples are stored as the CDR bytes that arrived, so nothing is decoded; topics that appear
later are picked up by a discovery timer. `ros2 bag info`/`play` and rosbags read the result.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

from rosbags.rosbag2 import StoragePlugin, Writer

from .dds.graph import matching_reader_qos, publishers_of
from .dds.node import Node
from .dds.typesupport import UnknownTypeError, registry

BAG_VERSION = 9  # the rosbag2 format version ROS 2 Jazzy writes


class BagRecorder:
    def __init__(self, node: Node, output: str | Path, topics: list[str] | None = None, *,
                 discovery_period_s: float = 0.5, depth: int = 1000) -> None:
        """Record `topics` (None: every topic discovered) into the new bag directory `output`."""
        if topics is not None and not topics:
            raise ValueError("give at least one topic to record, or None for all of them")
        self._node = node
        self._topics = None if topics is None else {_absolute(t) for t in topics}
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
        self.discover()
        self._timer = node.create_timer(discovery_period_s, self.discover)

    @property
    def path(self) -> Path:
        return self._writer.path

    def discover(self) -> None:
        """Subscribe to wanted topics that have appeared since the last look."""
        if self._closed:
            return
        for topic, types in self._node.context.graph.topic_names_and_types().items():
            if topic in self._connections or topic in self._skipped:
                continue
            if self._topics is not None and topic not in self._topics:
                continue
            if not self._has_publisher(topic):
                continue
            self._subscribe(topic, sorted(types)[0])

    def _has_publisher(self, topic: str) -> bool:
        return bool(publishers_of(self._node.context.graph, topic))

    def _subscribe(self, topic: str, typename: str) -> None:
        types = registry()
        try:
            cls = types.message_class(typename)
            definition = types.message_definition(typename)
        except (UnknownTypeError, ValueError) as exc:
            self._skipped.add(topic)
            self._node.get_logger().warning(f"not recording {topic}: {exc}")
            return
        connection = self._writer.add_connection(
            topic, typename, msgdef=definition, rihs01=types.type_hash(typename),
            serialization_format="cdr",
        )
        self._connections[topic] = connection
        self.message_counts[topic] = 0
        qos = matching_reader_qos(self._node.context.graph, topic, self._depth)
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
