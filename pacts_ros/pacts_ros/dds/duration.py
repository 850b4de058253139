"""rclpy.duration.Duration: a signed span of time in integer nanoseconds."""

from __future__ import annotations

from functools import total_ordering
from typing import Any

NANOS_PER_SECOND = 1_000_000_000


@total_ordering
class Duration:
    __slots__ = ("_nanoseconds",)

    def __init__(self, *, seconds: float = 0, nanoseconds: int = 0) -> None:
        self._nanoseconds = int(round(seconds * NANOS_PER_SECOND)) + int(nanoseconds)

    @property
    def nanoseconds(self) -> int:
        return self._nanoseconds

    def to_msg(self) -> Any:
        from .typesupport import registry

        seconds, nanos = divmod(self._nanoseconds, NANOS_PER_SECOND)
        return registry().message_class("builtin_interfaces/msg/Duration")(
            sec=seconds, nanosec=nanos
        )

    @classmethod
    def from_msg(cls, msg: Any) -> Duration:
        return cls(seconds=msg.sec, nanoseconds=msg.nanosec)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Duration):
            return NotImplemented
        return self._nanoseconds == other._nanoseconds

    def __lt__(self, other: Duration) -> bool:
        if not isinstance(other, Duration):
            return NotImplemented
        return self._nanoseconds < other._nanoseconds

    def __hash__(self) -> int:
        return hash(self._nanoseconds)

    def __add__(self, other: Duration) -> Duration:
        if not isinstance(other, Duration):
            return NotImplemented
        return Duration(nanoseconds=self._nanoseconds + other._nanoseconds)

    def __sub__(self, other: Duration) -> Duration:
        if not isinstance(other, Duration):
            return NotImplemented
        return Duration(nanoseconds=self._nanoseconds - other._nanoseconds)

    def __mul__(self, factor: float) -> Duration:
        return Duration(nanoseconds=int(self._nanoseconds * factor))

    def __repr__(self) -> str:
        return f"Duration(nanoseconds={self._nanoseconds})"
