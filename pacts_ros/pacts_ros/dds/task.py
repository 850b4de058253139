"""rclpy.task: Future (a result that arrives later) and Task (a coroutine run by an executor)."""

from __future__ import annotations

import threading
from collections.abc import Callable, Coroutine, Generator
from typing import Any


class Future:
    """Thread-safe; done callbacks run in the thread that completes the future."""

    def __init__(self, *, executor: Any = None) -> None:
        self._lock = threading.Lock()
        self._event = threading.Event()
        self._done = False
        self._cancelled = False
        self._result: Any = None
        self._exception: BaseException | None = None
        self._callbacks: list[Callable[[Future], None]] = []
        self._executor = executor

    def done(self) -> bool:
        return self._done

    def cancelled(self) -> bool:
        return self._cancelled

    def cancel(self) -> None:
        self._finish(cancelled=True)

    def result(self) -> Any:
        """The result, or None while not done (as rclpy); re-raises a stored exception."""
        if self._exception is not None:
            raise self._exception
        return self._result

    def exception(self) -> BaseException | None:
        return self._exception

    def set_result(self, result: Any) -> None:
        self._finish(result=result)

    def set_exception(self, exception: BaseException) -> None:
        self._finish(exception=exception)

    def _finish(
        self, *, result: Any = None, exception: BaseException | None = None,
        cancelled: bool = False,
    ) -> None:
        with self._lock:
            if self._done:
                return
            self._result = result
            self._exception = exception
            self._cancelled = cancelled
            self._done = True
            callbacks, self._callbacks = self._callbacks, []
        self._event.set()
        for callback in callbacks:
            callback(self)

    def add_done_callback(self, callback: Callable[[Future], None]) -> None:
        with self._lock:
            if not self._done:
                self._callbacks.append(callback)
                return
        callback(self)

    def wait(self, timeout: float | None = None) -> bool:
        """Block until done (needs another thread spinning the node that completes it)."""
        return self._event.wait(timeout)

    def __await__(self) -> Generator[Future, None, Any]:
        while not self._done:
            yield self
        return self.result()


class Task(Future):
    """Runs a coroutine callback step by step; each `await future` parks it until that future
    is done, then the executor resumes it."""

    def __init__(
        self, coroutine: Coroutine[Any, Any, Any], *, reschedule: Callable[[Task], None]
    ) -> None:
        super().__init__()
        self._coroutine = coroutine
        self._reschedule = reschedule
        self._step_lock = threading.Lock()

    def step(self) -> None:
        with self._step_lock:
            if self._done:
                return
            try:
                awaited = self._coroutine.send(None)
            except StopIteration as stop:
                self.set_result(stop.value)
                return
            except BaseException as exc:  # the coroutine's own error becomes the task's
                self.set_exception(exc)
                return
        if isinstance(awaited, Future):
            awaited.add_done_callback(lambda _: self._reschedule(self))
        else:
            self._reschedule(self)
