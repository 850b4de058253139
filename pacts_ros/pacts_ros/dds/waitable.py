"""What an executor waits on: a DDS condition, plus a queue of work taken from it."""

from __future__ import annotations

from collections import deque
from typing import Any

from .callback_groups import CallbackGroup


class Waitable:
    """collect() runs in the executor's waiting thread and moves ready data into `pending`;
    execute_one() runs one unit of work under the callback group."""

    def __init__(self, callback_group: CallbackGroup, max_pending: int | None = None) -> None:
        self.callback_group = callback_group
        self.pending: deque[Any] = deque(maxlen=max_pending)
        self.queued = False  # guarded by the executor's lock
        self.destroyed = False

    def condition(self) -> Any:
        """The DDS entity to attach to a waitset, or None (timers)."""
        return None

    def collect(self) -> None:
        raise NotImplementedError

    def execute_one(self, executor: Any) -> None:
        raise NotImplementedError
