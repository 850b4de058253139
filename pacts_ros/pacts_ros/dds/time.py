"""rclpy.time.Time: a point in time on one clock, in integer nanoseconds since its epoch."""

from __future__ import annotations

from functools import total_ordering
from typing import Any

from .clock_type import ClockType
from .duration import NANOS_PER_SECOND, Duration


@total_ordering
class Time:
    __slots__ = ("_nanoseconds", "clock_type")

    def __init__(
        self,
        *,
        seconds: float = 0,
        nanoseconds: int = 0,
        clock_type: ClockType = ClockType.SYSTEM_TIME,
    ) -> None:
        total = int(round(seconds * NANOS_PER_SECOND)) + int(nanoseconds)
        if total < 0:
            raise ValueError("a Time cannot be before its clock's epoch")
        self._nanoseconds = total
        self.clock_type = ClockType(clock_type)

    @property
    def nanoseconds(self) -> int:
        return self._nanoseconds

    def seconds_nanoseconds(self) -> tuple[int, int]:
        return divmod(self._nanoseconds, NANOS_PER_SECOND)

    def to_msg(self) -> Any:
        from .typesupport import registry

        seconds, nanos = self.seconds_nanoseconds()
        return registry().message_class("builtin_interfaces/msg/Time")(sec=seconds, nanosec=nanos)

    @classmethod
    def from_msg(cls, msg: Any, clock_type: ClockType = ClockType.ROS_TIME) -> Time:
        return cls(seconds=msg.sec, nanoseconds=msg.nanosec, clock_type=clock_type)

    def _check(self, other: Time) -> None:
        if self.clock_type != other.clock_type:
            raise TypeError("cannot compare or subtract times from different clocks")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Time):
            return NotImplemented
        self._check(other)
        return self._nanoseconds == other._nanoseconds

    def __lt__(self, other: Time) -> bool:
        if not isinstance(other, Time):
            return NotImplemented
        self._check(other)
        return self._nanoseconds < other._nanoseconds

    def __hash__(self) -> int:
        return hash((self._nanoseconds, self.clock_type))

    def __add__(self, other: Duration) -> Time:
        if not isinstance(other, Duration):
            return NotImplemented
        return Time(nanoseconds=self._nanoseconds + other.nanoseconds, clock_type=self.clock_type)

    __radd__ = __add__

    def __sub__(self, other: Time | Duration) -> Any:
        if isinstance(other, Time):
            self._check(other)
            return Duration(nanoseconds=self._nanoseconds - other._nanoseconds)
        if isinstance(other, Duration):
            return Time(
                nanoseconds=self._nanoseconds - other.nanoseconds, clock_type=self.clock_type
            )
        return NotImplemented

    def __repr__(self) -> str:
        return f"Time(nanoseconds={self._nanoseconds}, clock_type={self.clock_type.name})"
