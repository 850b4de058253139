"""rclpy.client.Client: requests carry (request writer handle, sequence number); every client
reads every reply on the topic and keeps those that carry its own handle."""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Any

from cyclonedds.core import ReadCondition
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader

from . import wire
from .publisher import wait_until
from .qos import QoSProfile, dds_qos
from .service import service_type_name
from .task import Future
from .typesupport import SERVICE_HEADER, DeserializationError, registry
from .waitable import Waitable

if TYPE_CHECKING:
    from .executors import Executor
    from .node import Node

TAKE_BATCH = 64
_GUID_MASK = 0xFFFFFFFFFFFFFFFF  # the binding returns instance handles signed


class Client(Waitable):
    def __init__(self, node: Node, srv_type: Any, srv_name: str, qos_profile: QoSProfile,
                 callback_group: Any) -> None:
        super().__init__(callback_group)
        typename = service_type_name(srv_type)
        self.srv_type = srv_type
        self.srv_name = srv_name
        self.qos_profile = qos_profile
        self._node = node
        types = registry()
        self._request_codec = types.codec(f"{typename}_Request")
        self._reply_codec = types.codec(f"{typename}_Response")
        context = node.context
        client_id = context.next_client_service_id()
        request_topic = context.topic(wire.request_dds_name(srv_name), f"{typename}_Request",
                                      service_header=True)
        reply_topic = context.topic(wire.reply_dds_name(srv_name), f"{typename}_Response",
                                    service_header=True)
        request_data = (f"clientid={client_id};"
                        f"typehash={types.type_hash(typename + '_Request')};").encode()
        reply_data = (f"clientid={client_id};"
                      f"typehash={types.type_hash(typename + '_Response')};").encode()
        self._writer = DataWriter(context.participant, request_topic,
                                  dds_qos(qos_profile, writer=True, user_data=request_data))
        self._reader = DataReader(context.participant, reply_topic,
                                  dds_qos(qos_profile, writer=False, user_data=reply_data))
        self._condition = ReadCondition(self._reader, wire.ANY_STATE)
        self._guid = self._writer.instance_handle & _GUID_MASK
        self._lock = threading.Lock()
        self._waiting: dict[int, Future] = {}
        self.reader_gid = wire.guid_bytes(self._reader)
        self.writer_gid = wire.guid_bytes(self._writer)

    def condition(self) -> Any:
        return self._condition

    def call_async(self, request: Any) -> Future:
        data_header_seq = self._node.context.next_request_sequence()
        future = Future()
        data = self._request_codec.serialize(request, header=(self._guid, data_header_seq))
        with self._lock:
            self._waiting[data_header_seq] = future
        try:
            wire.write(self._writer, data)
        except Exception:
            with self._lock:
                self._waiting.pop(data_header_seq, None)
            raise
        return future

    def call(self, request: Any, timeout_sec: float | None = None) -> Any:
        """Blocking call: another thread must be spinning this node. None on timeout."""
        future = self.call_async(request)
        if not future.wait(timeout_sec):
            self.remove_pending_request(future)
            return None
        return future.result()

    def remove_pending_request(self, future: Future) -> None:
        with self._lock:
            for seq, waiting in list(self._waiting.items()):
                if waiting is future:
                    del self._waiting[seq]

    def collect(self) -> None:
        for data, info in wire.take(self._reader, TAKE_BATCH):
            if not info.valid_data or len(data) < 20:
                continue
            guid, seq = SERVICE_HEADER.unpack_from(data, 4)
            if guid == self._guid:  # replies to other clients share the topic
                self.pending.append((seq, data))

    def execute_one(self, executor: Executor) -> None:
        if not self.pending:
            return
        seq, data = self.pending.popleft()
        with self._lock:
            future = self._waiting.pop(seq, None)
        if future is None or future.done():
            return
        try:
            _, _, response = self._reply_codec.deserialize_with_header(data)
        except DeserializationError as exc:
            future.set_exception(exc)
            return
        future.set_result(response)

    def service_is_ready(self) -> bool:
        return (self._writer.get_publication_matched_status().current_count > 0
                and self._reader.get_subscription_matched_status().current_count > 0)

    def wait_for_service(self, timeout_sec: float | None = None) -> bool:
        return wait_until(self.service_is_ready, timeout_sec)

    def destroy(self) -> bool:
        return self._node.destroy_client(self)

    def _close(self) -> None:
        self.destroyed = True
        with self._lock:
            waiting, self._waiting = self._waiting, {}
        for future in waiting.values():
            future.cancel()
        wire.delete(self._condition)
        wire.delete(self._reader)
        wire.delete(self._writer)
