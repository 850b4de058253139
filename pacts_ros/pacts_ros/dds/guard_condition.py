"""rclpy.guard_condition.GuardCondition: trigger() from any thread runs the callback in spin."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from cyclonedds.core import GuardCondition as DdsGuardCondition

from . import wire
from .waitable import Waitable

if TYPE_CHECKING:
    from .executors import Executor
    from .node import Node


class GuardCondition(Waitable):
    def __init__(self, node: Node, callback: Callable[[], Any] | None, callback_group: Any) -> None:
        super().__init__(callback_group)
        self._node = node
        self.callback = callback
        self._guard = DdsGuardCondition(node.context.participant)

    def trigger(self) -> None:
        self._guard.set(True)

    def condition(self) -> Any:
        return self._guard

    def collect(self) -> None:
        if self._guard.take():
            self.pending.append(True)

    def execute_one(self, executor: Executor) -> None:
        if self.pending:
            self.pending.popleft()
            if self.callback is not None:
                executor.invoke(self.callback_group, self.callback)

    def destroy(self) -> bool:
        return self._node.destroy_guard_condition(self)

    def _close(self) -> None:
        self.destroyed = True
        wire.delete(self._guard)
