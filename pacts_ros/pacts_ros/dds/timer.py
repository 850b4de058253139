"""rclpy.timer.Timer (and Rate): periodic callbacks driven by the executor's wait timeout."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from .waitable import Waitable

if TYPE_CHECKING:
    from .executors import Executor
    from .node import Node


class Timer(Waitable):
    def __init__(self, node: Node, period_ns: int, callback: Callable[[], Any] | None,
                 callback_group: Any, clock: Any, autostart: bool = True) -> None:
        super().__init__(callback_group, max_pending=1)
        if period_ns < 0:
            raise ValueError(f"a timer period must not be negative, got {period_ns} ns")
        self._node = node
        self.timer_period_ns = int(period_ns)
        self.callback = callback
        self.clock = clock
        self._lock = threading.Lock()
        self._canceled = not autostart
        self._next_call_ns = time.monotonic_ns() + self.timer_period_ns

    def next_deadline_ns(self) -> int | None:
        return None if self._canceled else self._next_call_ns

    def collect(self) -> None:
        now = time.monotonic_ns()
        with self._lock:
            if self._canceled or now < self._next_call_ns:
                return
            # Calls missed while the executor was busy are skipped, not queued up.
            period = max(self.timer_period_ns, 1)
            missed = (now - self._next_call_ns) // period
            self._next_call_ns += (missed + 1) * period
        self.pending.append(now)

    def execute_one(self, executor: Executor) -> None:
        if not self.pending:
            return
        self.pending.popleft()
        if self.callback is not None:
            executor.invoke(self.callback_group, self.callback)

    @property
    def is_ready(self) -> bool:
        return not self._canceled and time.monotonic_ns() >= self._next_call_ns

    def is_canceled(self) -> bool:
        return self._canceled

    def cancel(self) -> None:
        self._canceled = True

    def reset(self) -> None:
        with self._lock:
            self._canceled = False
            self._next_call_ns = time.monotonic_ns() + self.timer_period_ns
        self._node._entities_changed(graph=False)

    def time_until_next_call(self) -> int | None:
        if self._canceled:
            return None
        return max(0, self._next_call_ns - time.monotonic_ns())

    def destroy(self) -> bool:
        return self._node.destroy_timer(self)

    def _close(self) -> None:
        self.destroyed = True
        self._canceled = True


class Rate:
    """rclpy.timer.Rate: sleep() keeps a loop in another thread at a fixed frequency."""

    def __init__(self, frequency: float) -> None:
        if frequency <= 0:
            raise ValueError(f"a rate needs a positive frequency, got {frequency}")
        self._period = 1.0 / frequency
        self._next = time.monotonic() + self._period

    def sleep(self) -> None:
        delay = self._next - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        self._next = max(self._next + self._period, time.monotonic())

    def destroy(self) -> None:
        return None
