"""rclpy.service.Service over rmw_cyclonedds' layout: rq/<name>Request in, rr/<name>Reply out,
each payload behind a 16-byte (client writer handle, sequence number) header that the reply
echoes."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from cyclonedds.core import ReadCondition
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader

from . import wire
from .qos import QoSProfile, dds_qos
from .typesupport import DeserializationError, registry
from .waitable import Waitable

if TYPE_CHECKING:
    from .executors import Executor
    from .node import Node

REPLY_MATCH_TIMEOUT_S = 0.1  # what rmw_cyclonedds waits for the client's reply reader
TAKE_BATCH = 64


def service_type_name(srv_type: Any) -> str:
    typename = getattr(srv_type, "__srvtype__", None)
    if not typename:
        raise TypeError(
            f"{srv_type!r} is not a service class: get one with "
            "pacts_ros.interfaces.msg_type('pkg/srv/Name')"
        )
    return typename


class Service(Waitable):
    def __init__(self, node: Node, srv_type: Any, srv_name: str,
                 callback: Callable[[Any, Any], Any], qos_profile: QoSProfile,
                 callback_group: Any) -> None:
        super().__init__(callback_group)
        typename = service_type_name(srv_type)
        self.srv_type = srv_type
        self.srv_name = srv_name
        self.callback = callback
        self.qos_profile = qos_profile
        self._node = node
        types = registry()
        self._request_codec = types.codec(f"{typename}_Request")
        self._reply_codec = types.codec(f"{typename}_Response")
        context = node.context
        service_id = context.next_client_service_id()
        request_topic = context.topic(wire.request_dds_name(srv_name), f"{typename}_Request",
                                      service_header=True)
        reply_topic = context.topic(wire.reply_dds_name(srv_name), f"{typename}_Response",
                                    service_header=True)
        request_data = (f"serviceid={service_id};"
                        f"typehash={types.type_hash(typename + '_Request')};").encode()
        reply_data = (f"serviceid={service_id};"
                      f"typehash={types.type_hash(typename + '_Response')};").encode()
        self._reader = DataReader(context.participant, request_topic,
                                  dds_qos(qos_profile, writer=False, user_data=request_data))
        self._writer = DataWriter(context.participant, reply_topic,
                                  dds_qos(qos_profile, writer=True, user_data=reply_data))
        self._condition = ReadCondition(self._reader, wire.ANY_STATE)
        self._clients_seen: set[str] = set()
        self._writers_ready: set[int] = set()  # request writers whose reply reader we matched
        self.reader_gid = wire.guid_bytes(self._reader)
        self.writer_gid = wire.guid_bytes(self._writer)

    def condition(self) -> Any:
        return self._condition

    def collect(self) -> None:
        for data, info in wire.take(self._reader, TAKE_BATCH):
            if info.valid_data:
                self.pending.append((data, info.publication_handle))

    def execute_one(self, executor: Executor) -> None:
        if not self.pending:
            return
        data, client_writer = self.pending.popleft()
        try:
            guid, seq, request = self._request_codec.deserialize_with_header(data)
        except DeserializationError as exc:
            self._node.get_logger().error(f"dropped a request on {self.srv_name}: {exc}")
            return
        executor.invoke(
            self.callback_group, self.callback, request, self.srv_type.Response(),
            on_done=lambda response: self.send_response(response, (guid, seq, client_writer)),
        )

    def send_response(self, response: Any, header: tuple[int, int, int]) -> None:
        guid, seq, client_writer = header
        if getattr(response, "__msgtype__", None) != self._reply_codec.typename:
            raise TypeError(
                f"the callback of service {self.srv_name} returned {response!r}; it must "
                f"return the {self._reply_codec.typename} it was given"
            )
        data = self._reply_codec.serialize(response, header=(guid, seq))
        if self._wait_for_client(client_writer):
            wire.write(self._writer, data)

    def _wait_for_client(self, client_writer: int) -> bool:
        """Hold the reply until our reply writer has matched the caller's reply reader."""
        if client_writer in self._writers_ready:
            return True
        deadline = time.monotonic() + REPLY_MATCH_TIMEOUT_S
        while True:
            endpoint = self._reader.get_matched_publication_data(client_writer)
            if endpoint is None:
                return False  # the client is gone: nobody to answer
            client_id = wire.user_data_value(endpoint.qos, "clientid")
            if client_id is None or client_id in self._clients_seen:
                self._writers_ready.add(client_writer)
                return True
            for handle in self._writer.get_matched_subscriptions():
                matched = self._writer.get_matched_subscription_data(handle)
                if matched is not None:
                    self._clients_seen.add(wire.user_data_value(matched.qos, "clientid") or "")
            if client_id in self._clients_seen:
                self._writers_ready.add(client_writer)
                return True
            if time.monotonic() >= deadline:
                self._node.get_logger().warning(
                    f"service {self.srv_name}: the caller's reply reader never matched; "
                    "reply dropped"
                )
                return False
            time.sleep(0.01)

    def destroy(self) -> bool:
        return self._node.destroy_service(self)

    def _close(self) -> None:
        self.destroyed = True
        wire.delete(self._condition)
        wire.delete(self._reader)
        wire.delete(self._writer)
