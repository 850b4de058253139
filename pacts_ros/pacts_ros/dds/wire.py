"""Thin helpers over cyclonedds-python: ROS topic names, raw CDR write/take, keyed waitsets.

Samples are written and taken as serialized bytes (the bytes rosbags' codec makes), which
skips cyclonedds-python's own, slower serializer.
"""

from __future__ import annotations

import ctypes as ct
from typing import Any

from cyclonedds._clayer import ddspy_take, ddspy_write
from cyclonedds.core import DDSException, Entity, InstanceState, SampleState, ViewState, WaitSet

ANY_STATE = SampleState.Any | ViewState.Any | InstanceState.Any
TOPIC_PREFIX = "rt"
REQUEST_PREFIX, REQUEST_SUFFIX = "rq", "Request"
REPLY_PREFIX, REPLY_SUFFIX = "rr", "Reply"


def topic_dds_name(ros_name: str) -> str:
    return TOPIC_PREFIX + ros_name


def request_dds_name(service: str) -> str:
    return REQUEST_PREFIX + service + REQUEST_SUFFIX


def reply_dds_name(service: str) -> str:
    return REPLY_PREFIX + service + REPLY_SUFFIX


def ros_topic_of(dds_name: str) -> str | None:
    return dds_name[2:] if dds_name.startswith(TOPIC_PREFIX + "/") else None


def ros_service_of(dds_name: str) -> str | None:
    """The service a request or reply topic belongs to, else None."""
    for prefix, suffix in ((REQUEST_PREFIX, REQUEST_SUFFIX), (REPLY_PREFIX, REPLY_SUFFIX)):
        if dds_name.startswith(prefix + "/") and dds_name.endswith(suffix):
            return dds_name[len(prefix) : -len(suffix)]
    return None


def write(writer: Entity, data: bytes | bytearray) -> None:
    code = ddspy_write(writer._ref, data)
    if code < 0:
        raise DDSException(code, f"writing on {writer!r}")


def take(reader: Entity, limit: int) -> list[tuple[bytes, Any]]:
    """Up to `limit` (bytes, SampleInfo) pairs; invalid samples (disposals) included."""
    result = ddspy_take(reader._ref, ANY_STATE, limit)
    if isinstance(result, int):
        raise DDSException(result, f"taking from {reader!r}")
    return result


def delete(entity: Entity | None) -> None:
    """Delete a DDS entity now instead of whenever Python collects it."""
    if entity is not None and getattr(entity, "_ref", None) in Entity._entities:
        entity.__del__()


def guid_bytes(entity: Entity) -> bytes:
    """The 16-byte DDSI GUID (what rmw_cyclonedds uses as the entity's Gid)."""
    return entity.guid.bytes


def user_data_value(qos: Any, key: str) -> str | None:
    """`key=value;` from an endpoint's user data, None when absent."""
    for policy in qos or []:
        if type(policy).__name__ == "Userdata":
            for part in policy.data.decode("utf-8", "replace").split(";"):
                name, _, value = part.partition("=")
                if name.strip() == key:
                    return value
    return None


class KeyedWaitSet(WaitSet):
    """A waitset that reports which of its conditions fired, by small integer keys."""

    def __init__(self, participant: Entity) -> None:
        super().__init__(participant)
        self._keys = (ct.c_void_p * 1)()
        self._keys_pointer = ct.cast(self._keys, ct.POINTER(ct.c_void_p))

    def attach_keyed(self, entity: Entity, key: int) -> None:
        if key <= 0:
            raise ValueError("waitset keys start at 1 (0 reads back as NULL)")
        code = self._waitset_attach(self._ref, entity._ref, key)
        if code < 0:
            raise DDSException(code, f"attaching {entity!r}")
        self.attached.append((entity, None))
        if len(self.attached) > len(self._keys):  # one result slot per attached condition
            self._keys = (ct.c_void_p * (2 * len(self.attached)))()
            self._keys_pointer = ct.cast(self._keys, ct.POINTER(ct.c_void_p))

    def detach_all(self) -> None:
        for entity, _ in self.attached:
            self._waitset_detach(self._ref, entity._ref)
        self.attached = []

    def wait_keys(self, timeout_ns: int) -> list[int]:
        keys = self._keys
        count = self._waitset_wait(self._ref, self._keys_pointer, len(keys), timeout_ns)
        if count < 0:
            raise DDSException(count, "waiting on a waitset")
        return [keys[i] for i in range(min(count, len(keys))) if keys[i]]
