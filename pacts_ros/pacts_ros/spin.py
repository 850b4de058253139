"""Running nodes: one node per process (`ros2 run`) or several in one container process."""

import functools
import queue
import sys
import threading
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node


def spin_nodes(factories: Sequence[Callable[[], Node]], args: list[str] | None = None,
               num_threads: int | None = None) -> int:
    """Init rclpy, build the nodes, spin them until Ctrl-C or SIGTERM, then destroy them.

    Nodes share one multi-threaded executor, except those whose class sets
    `spin_on_own_thread = True` (a simulator whose OpenGL context belongs to the thread that
    made it): each of those is built, spun and closed on a thread of its own."""
    rclpy.init(args=args if args is not None else sys.argv)
    shared: list[Node] = []
    threads: list[threading.Thread] = []
    executor = None
    try:
        for factory in factories:
            if getattr(_node_class(factory), "spin_on_own_thread", False):
                threads.append(_start_on_own_thread(factory))
            else:
                shared.append(factory())
        # Threads for callbacks of different nodes (and reentrant groups) to run side by side.
        executor = MultiThreadedExecutor(num_threads=num_threads or max(2, len(shared) + 1))
        for node in shared:
            executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()  # ends every executor's spin
        for thread in threads:
            thread.join(timeout=10.0)
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        for node in reversed(shared):
            _close(node)
    return 0


def _node_class(factory: Callable[[], Node]) -> object:
    return factory.func if isinstance(factory, functools.partial) else factory


def _close(node: Node) -> None:
    close = getattr(node, "close", None)
    if close is not None:
        close()
    node.destroy_node()


def _start_on_own_thread(factory: Callable[[], Node]) -> threading.Thread:
    """Build the node on a new thread and spin it there; raises what its constructor raised."""
    built: queue.Queue = queue.Queue(maxsize=1)

    def run() -> None:
        try:
            node = factory()
        except BaseException as exc:  # handed to the starting thread, which raises it
            built.put(exc)
            return
        built.put(None)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            executor.spin()
        except ExternalShutdownException:
            pass
        finally:
            executor.shutdown(timeout_sec=1.0)
            _close(node)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    error = built.get()
    if error is not None:
        raise error
    return thread
