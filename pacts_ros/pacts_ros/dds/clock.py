"""rclpy.clock: clocks that read the system (ROS time without /clock) or a steady source."""

from __future__ import annotations

import time as _time

from .clock_type import ClockType
from .duration import Duration
from .time import Time


class Clock:
    def __init__(self, *, clock_type: ClockType = ClockType.SYSTEM_TIME) -> None:
        self.clock_type = ClockType(clock_type)

    def now(self) -> Time:
        # Without use_sim_time, ROS time is system time; steady time never jumps.
        if self.clock_type == ClockType.STEADY_TIME:
            return Time(nanoseconds=_time.monotonic_ns(), clock_type=self.clock_type)
        return Time(nanoseconds=_time.time_ns(), clock_type=self.clock_type)

    def sleep_for(self, rel_time: Duration) -> bool:
        if rel_time.nanoseconds > 0:
            _time.sleep(rel_time.nanoseconds / 1e9)
        return True

    def __repr__(self) -> str:
        return f"Clock(clock_type={self.clock_type.name})"


class ROSClock(Clock):
    def __init__(self) -> None:
        super().__init__(clock_type=ClockType.ROS_TIME)

    @property
    def ros_time_is_active(self) -> bool:
        return False
