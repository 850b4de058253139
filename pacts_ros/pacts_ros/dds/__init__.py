"""The rclpy subset PACTS nodes use, over Cyclone DDS, speaking the ROS 2 Jazzy wire protocol.

    import pacts_ros.dds as rclpy            # or: from pacts_ros.backend import rclpy
    rclpy.init(args=sys.argv); rclpy.spin(node); rclpy.shutdown()

Submodules mirror rclpy's: node, qos, executors, callback_groups, task, parameter, time,
duration, clock, logging, exceptions, utilities.
"""

from __future__ import annotations

from typing import Any

from . import (
    callback_groups,
    clock,
    duration,
    exceptions,
    executors,
    logging,
    node,
    parameter,
    qos,
    task,
    time,
    utilities,
)
from .context import Context, get_default_context, install_signal_handlers
from .executors import Executor, SingleThreadedExecutor
from .node import Node
from .task import Future

_global_executor: Executor | None = None


class InitContextManager:
    """What init() returns: `with rclpy.init(args=args): ...` shuts down on leaving."""

    def __init__(self, context: Context) -> None:
        self.context = context

    def __enter__(self) -> InitContextManager:
        return self

    def __exit__(self, *_exc: Any) -> None:
        self.context.try_shutdown()


def init(*, args: list[str] | None = None, context: Context | None = None,
         domain_id: int | None = None, signal_handler_options: Any = None
         ) -> InitContextManager:
    """Parse --ros-args from args and prepare the context (the participant comes with the
    first node). SIGINT/SIGTERM then stop the contexts: spinning ends."""
    context = context or get_default_context()
    context.init(args, domain_id=domain_id)
    if signal_handler_options is None or signal_handler_options:
        install_signal_handlers()
    return InitContextManager(context)


def ok(*, context: Context | None = None) -> bool:
    return (context or get_default_context()).ok()


def shutdown(*, context: Context | None = None, uninstall_handlers: bool | None = None) -> None:
    global _global_executor
    (context or get_default_context()).shutdown()
    if context is None or context is get_default_context():
        _global_executor = None


def try_shutdown(*, context: Context | None = None, uninstall_handlers: bool | None = None) -> None:
    global _global_executor
    (context or get_default_context()).try_shutdown()
    if context is None or context is get_default_context():
        _global_executor = None


def create_node(node_name: str, **kwargs: Any) -> Node:
    return Node(node_name, **kwargs)


def get_global_executor() -> Executor:
    global _global_executor
    if _global_executor is None or not _global_executor.context.ok():
        _global_executor = SingleThreadedExecutor()
    return _global_executor


def _with_executor(node: Node, executor: Executor | None) -> tuple[Executor, bool]:
    executor = executor or node.executor or get_global_executor()
    added = executor.add_node(node)
    return executor, added


def spin(node: Node, executor: Executor | None = None) -> None:
    executor, added = _with_executor(node, executor)
    try:
        executor.spin()
    finally:
        if added:
            executor.remove_node(node)


def spin_once(node: Node, *, executor: Executor | None = None,
              timeout_sec: float | None = None) -> None:
    executor, added = _with_executor(node, executor)
    try:
        executor.spin_once(timeout_sec=timeout_sec)
    finally:
        if added:
            executor.remove_node(node)


def spin_until_future_complete(node: Node, future: Future, executor: Executor | None = None,
                               timeout_sec: float | None = None) -> None:
    executor, added = _with_executor(node, executor)
    try:
        executor.spin_until_future_complete(future, timeout_sec=timeout_sec)
    finally:
        if added:
            executor.remove_node(node)


__all__ = [
    "Context", "Future", "Node", "callback_groups", "clock", "create_node", "duration",
    "exceptions", "executors", "get_default_context", "get_global_executor", "init", "logging",
    "node", "ok", "parameter", "qos", "shutdown", "spin", "spin_once",
    "spin_until_future_complete", "task", "time", "try_shutdown", "utilities",
]
