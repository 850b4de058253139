"""rclpy.publisher.Publisher: serialises with rosbags' codec and writes raw CDR."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from cyclonedds.pub import DataWriter

from . import wire
from .duration import Duration
from .qos import QoSProfile, dds_qos
from .typesupport import registry

if TYPE_CHECKING:
    from .node import Node


class Publisher:
    def __init__(self, node: Node, msg_type: type, topic_name: str, qos_profile: QoSProfile,
                 callback_group: Any) -> None:
        typename = _message_type_name(msg_type)
        self.msg_type = msg_type
        self.topic_name = topic_name
        self.qos_profile = qos_profile
        self.callback_group = callback_group
        self._node = node
        self._codec = registry().codec(typename)
        context = node.context
        topic = context.topic(wire.topic_dds_name(topic_name), typename)
        user_data = f"typehash={registry().type_hash(typename)};".encode()
        self._writer = DataWriter(context.participant, topic,
                                  dds_qos(qos_profile, writer=True, user_data=user_data))
        self.gid = wire.guid_bytes(self._writer)

    @property
    def topic(self) -> str:
        return self.topic_name

    def publish(self, msg: Any) -> None:
        """Publish a message, or bytes that are already its CDR serialisation."""
        if isinstance(msg, bytes | bytearray | memoryview):
            wire.write(self._writer, msg)
        else:
            wire.write(self._writer, self._codec.serialize(msg))

    def get_subscription_count(self) -> int:
        return self._writer.get_publication_matched_status().current_count

    def wait_for_all_acked(self, timeout: Duration | None = None) -> bool:
        """Block until every reliable subscriber acknowledged all samples (None: forever)."""
        nanos = 2**62 if timeout is None or timeout.nanoseconds < 0 else timeout.nanoseconds
        return self._writer.wait_for_acks(nanos)

    def destroy(self) -> bool:
        return self._node.destroy_publisher(self)

    def _close(self) -> None:
        wire.delete(self._writer)


def _message_type_name(msg_type: Any) -> str:
    typename = getattr(msg_type, "__msgtype__", None)
    if not typename:
        raise TypeError(
            f"{msg_type!r} is not a message class: get one with "
            "pacts_ros.interfaces.msg_type('pkg/msg/Name')"
        )
    return typename


def wait_until(predicate: Any, timeout_sec: float | None, period: float = 0.01) -> bool:
    """Poll `predicate` until it holds or the timeout (None: forever) passes."""
    deadline = None if timeout_sec is None else time.monotonic() + timeout_sec
    while not predicate():
        if deadline is not None and time.monotonic() >= deadline:
            return False
        time.sleep(period)
    return True
