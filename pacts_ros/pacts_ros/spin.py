"""Running nodes: one node per process (`ros2 run`) or several in one container process.

Each node is spun by a SingleThreadedExecutor of its own: a node's callbacks never run
concurrently (no locks in node code) and a slow one (a skill's 100 ms sample) never holds up
another node. The last node runs on the main thread (a one-node process is plain
`rclpy.spin`); the others are built, spun and closed on a thread each, so a simulator's OpenGL
context stays on the thread that made it. (rclpy's MultiThreadedExecutor busy-waits while a
callback group is occupied.)

A node whose callback raises ends the whole process with exit code 1, naming the node: a
container never lives on with one of its components silently gone.
"""

import queue
import sys
import threading
import traceback
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node


def spin_nodes(factories: Sequence[Callable[[], Node]], args: list[str] | None = None) -> int:
    """Init rclpy, build and spin the nodes until Ctrl-C or SIGTERM, then close and destroy
    them; raises what a node's constructor raised (after stopping those already running)."""
    rclpy.init(args=args if args is not None else sys.argv)
    threads: list[threading.Thread] = []
    failed: list[str] = []  # nodes whose callback raised
    node = None
    try:
        for factory in factories[:-1]:
            threads.append(_start_on_own_thread(factory, failed))
        node = factories[-1]()
        _spin(node, failed)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()  # ends the other threads' spins
        for thread in threads:
            thread.join(timeout=10.0)
        if node is not None:
            _close(node)
    return 1 if failed else 0


def _spin(node: Node, failed: list[str]) -> None:
    try:
        rclpy.spin(node)
    except ExternalShutdownException:
        pass
    except Exception:
        _report_failure(node.get_fully_qualified_name(), failed)


def _report_failure(name: str, failed: list[str]) -> None:
    """Print the traceback of the exception being handled, naming the node, and note it."""
    print(f"[ERROR] [{name}]: a callback raised; the process ends:\n{traceback.format_exc()}",
          file=sys.stderr, flush=True)
    failed.append(name)


def _close(node: Node) -> None:
    close = getattr(node, "close", None)
    if close is not None:
        close()
    node.destroy_node()


def _start_on_own_thread(factory: Callable[[], Node], failed: list[str]) -> threading.Thread:
    """Build the node on a new thread and spin it there; raises what its constructor raised.
    A callback that raises ends the process (rclpy shut down, the node named in `failed`)."""
    built: queue.Queue = queue.Queue(maxsize=1)

    def run() -> None:
        try:
            node = factory()
        except BaseException as exc:  # handed to the starting thread, which raises it
            built.put(exc)
            return
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        built.put(None)
        try:
            executor.spin()
        except ExternalShutdownException:
            pass
        except Exception:
            _report_failure(node.get_fully_qualified_name(), failed)
            rclpy.try_shutdown()  # ends the main thread's spin too
        _close(node)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    error = built.get()
    if error is not None:
        raise error
    return thread


class BackgroundSpin:
    """Spins `executor` on a daemon thread until stop(), which joins the thread before it shuts
    the executor down: rclpy's Executor.shutdown() from another thread destroys the guard
    condition under a running wait, and the spinning thread can then loop holding the GIL."""

    def __init__(self, executor: Executor):
        self.executor = executor
        self.error: BaseException | None = None
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        try:
            while not self._stop.is_set() and self.executor.context.ok():
                self.executor.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:
            pass
        except Exception as exc:  # a failing callback: kept for the owner to raise
            self.error = exc

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        self.thread.join(timeout)
        self.executor.shutdown()
