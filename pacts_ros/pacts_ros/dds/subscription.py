"""rclpy.subscription.Subscription: takes raw CDR, decodes it when the callback runs."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from cyclonedds.core import ReadCondition
from cyclonedds.sub import DataReader

from . import wire
from .publisher import _message_type_name
from .qos import HistoryPolicy, QoSProfile, dds_qos
from .typesupport import DeserializationError, registry
from .waitable import Waitable

if TYPE_CHECKING:
    from .executors import Executor
    from .node import Node

TAKE_BATCH = 256  # samples moved from DDS per wake-up


class Subscription(Waitable):
    def __init__(self, node: Node, msg_type: type, topic_name: str,
                 callback: Callable[[Any], Any], qos_profile: QoSProfile, callback_group: Any,
                 raw: bool = False) -> None:
        keep_last = qos_profile.history != HistoryPolicy.KEEP_ALL
        super().__init__(callback_group, qos_profile.depth if keep_last else None)
        typename = _message_type_name(msg_type)
        self.msg_type = msg_type
        self.topic_name = topic_name
        self.callback = callback
        self.qos_profile = qos_profile
        self.raw = raw
        self._node = node
        self._codec = registry().codec(typename)
        context = node.context
        topic = context.topic(wire.topic_dds_name(topic_name), typename)
        user_data = f"typehash={registry().type_hash(typename)};".encode()
        self._reader = DataReader(context.participant, topic,
                                  dds_qos(qos_profile, writer=False, user_data=user_data))
        self._condition = ReadCondition(self._reader, wire.ANY_STATE)
        self.gid = wire.guid_bytes(self._reader)

    @property
    def topic(self) -> str:
        return self.topic_name

    def condition(self) -> Any:
        return self._condition

    def collect(self) -> None:
        for data, info in wire.take(self._reader, TAKE_BATCH):
            if info.valid_data:
                self.pending.append(data)

    def execute_one(self, executor: Executor) -> None:
        if not self.pending:
            return
        data = self.pending.popleft()
        if self.raw:
            executor.invoke(self.callback_group, self.callback, data)
            return
        try:
            message = self._codec.deserialize(data)
        except DeserializationError as exc:
            self._node.get_logger().error(f"dropped a message on {self.topic_name}: {exc}")
            return
        executor.invoke(self.callback_group, self.callback, message)

    def get_publisher_count(self) -> int:
        return self._reader.get_subscription_matched_status().current_count

    def destroy(self) -> bool:
        return self._node.destroy_subscription(self)

    def _close(self) -> None:
        self.destroyed = True
        wire.delete(self._condition)
        wire.delete(self._reader)
