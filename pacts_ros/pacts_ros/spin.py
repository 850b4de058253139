"""Running nodes: one node per process (`ros2 run`) or several in one container process.

Each node is built, spun by a SingleThreadedExecutor and closed on a thread of its own: a
node's callbacks never run concurrently (no locks in node code), a slow one (a skill's 100 ms
sample) never holds up another node, and a simulator's OpenGL context stays on the thread that
made it. (rclpy's MultiThreadedExecutor busy-waits while a callback group is occupied.)
"""

import queue
import sys
import threading
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node


def spin_nodes(factories: Sequence[Callable[[], Node]], args: list[str] | None = None) -> int:
    """Init rclpy, build and spin the nodes until Ctrl-C or SIGTERM, then close and destroy
    them; raises what a node's constructor raised (after stopping those already running)."""
    rclpy.init(args=args if args is not None else sys.argv)
    threads: list[threading.Thread] = []
    try:
        for factory in factories:
            threads.append(_start_on_own_thread(factory))
        while any(thread.is_alive() for thread in threads):
            for thread in threads:
                thread.join(timeout=0.2)
    except KeyboardInterrupt:
        pass
    finally:
        rclpy.try_shutdown()  # ends every executor's spin
        for thread in threads:
            thread.join(timeout=10.0)
    return 0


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
            close = getattr(node, "close", None)
            if close is not None:
                close()
            node.destroy_node()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    error = built.get()
    if error is not None:
        raise error
    return thread
