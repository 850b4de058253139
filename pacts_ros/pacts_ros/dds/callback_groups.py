"""rclpy.callback_groups: which callbacks a multi-threaded executor may run at the same time."""

from __future__ import annotations

import threading


class CallbackGroup:
    def can_execute(self) -> bool:
        raise NotImplementedError

    def beginning_execution(self) -> bool:
        raise NotImplementedError

    def ending_execution(self) -> None:
        raise NotImplementedError


class ReentrantCallbackGroup(CallbackGroup):
    """Any number of its callbacks may run at once."""

    def can_execute(self) -> bool:
        return True

    def beginning_execution(self) -> bool:
        return True

    def ending_execution(self) -> None:
        return None


class MutuallyExclusiveCallbackGroup(CallbackGroup):
    """At most one of its callbacks runs at a time (each node's default group)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()

    def can_execute(self) -> bool:
        return not self._lock.locked()

    def beginning_execution(self) -> bool:
        return self._lock.acquire(blocking=False)

    def ending_execution(self) -> None:
        self._lock.release()
