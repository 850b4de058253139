"""Running nodes: one node per process (`ros2 run`) or several in one container process."""

import sys
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node


def spin_nodes(factories: Sequence[Callable[[], Node]], args: list[str] | None = None,
               num_threads: int | None = None) -> int:
    """Init rclpy, build the nodes, spin them on one multi-threaded executor until Ctrl-C or
    SIGTERM, then destroy them; a node that fails to start is reported and ends the process."""
    rclpy.init(args=args if args is not None else sys.argv)
    nodes: list[Node] = []
    try:
        for factory in factories:
            nodes.append(factory())
        # Threads for callbacks of different nodes (and reentrant groups) to run side by side.
        executor = MultiThreadedExecutor(num_threads=num_threads or max(2, len(nodes) + 1))
        for node in nodes:
            executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in reversed(nodes):
            close = getattr(node, "close", None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
