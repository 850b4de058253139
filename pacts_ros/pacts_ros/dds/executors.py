"""rclpy.executors: wait on the DDS conditions of some nodes and run their callbacks.

One waitset per executor. The waiting thread moves samples from DDS into each entity's pending
queue (bounded by the QoS depth for keep_last) and queues the entity; running an entity runs
one callback, so spin_once() runs exactly one, and entities take turns. Coroutine callbacks
become Tasks that park on awaited futures and resume on the executor.
"""

from __future__ import annotations

import inspect
import os
import threading
import time
import weakref
from collections import deque
from collections.abc import Callable, Coroutine
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING, Any

from cyclonedds.core import DDSException
from cyclonedds.core import GuardCondition as DdsGuardCondition

from .callback_groups import CallbackGroup
from .context import Context, get_default_context
from .task import Future, Task
from .waitable import Waitable
from .wire import KeyedWaitSet

if TYPE_CHECKING:
    from .node import Node

WAKE_KEY = 1
# Signal handlers run only between bytecodes: never block in C for longer than this.
MAX_WAIT_NS = 200_000_000
# spin() runs up to this many queued callbacks of one entity before the next one's turn.
SPIN_BURST = 32


class ExternalShutdownException(Exception):
    """The context was shut down (e.g. by SIGINT/SIGTERM) while spinning."""


class ShutdownException(Exception):
    """This executor was shut down while spinning."""


class _TaskStep(Waitable):
    """A parked coroutine that may continue."""

    def __init__(self, task: Task, callback_group: CallbackGroup) -> None:
        super().__init__(callback_group)
        self.task = task
        self.pending.append(True)

    def collect(self) -> None:
        return None

    def execute_one(self, executor: Executor) -> None:
        self.pending.clear()
        self.task.step()
        if self.task.done() and self.task.exception() is not None:
            raise self.task.exception()  # type: ignore[misc]


class Executor:
    def __init__(self, *, context: Context | None = None) -> None:
        self._context = context or get_default_context()
        self._lock = threading.RLock()
        self._nodes: list[Node] = []
        self._ready: deque[Waitable] = deque()
        self._waitset: KeyedWaitSet | None = None
        self._wake: DdsGuardCondition | None = None
        self._keyed: dict[int, Waitable] = {}
        self._timers: list[Any] = []
        self._attached: tuple[int, ...] | None = None
        self._is_shutdown = False
        self_ref = weakref.ref(self)
        self._context.on_shutdown(lambda: (e := self_ref()) is not None and e.wake())

    @property
    def context(self) -> Context:
        return self._context

    # ---- nodes -------------------------------------------------------------------------
    def add_node(self, node: Node) -> bool:
        with self._lock:
            if node in self._nodes:
                return False
            current = node.executor
            if current is not None and current is not self:
                raise RuntimeError(f"node {node.get_name()!r} already belongs to an executor")
            self._nodes.append(node)
            node.executor = self
        self.wake()
        return True

    def remove_node(self, node: Node) -> None:
        with self._lock:
            if node in self._nodes:
                self._nodes.remove(node)
                if node.executor is self:
                    node.executor = None
        self.wake()

    def get_nodes(self) -> list[Node]:
        with self._lock:
            return list(self._nodes)

    def wake(self) -> None:
        wake = self._wake
        if wake is not None:
            wake.set(True)

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        self._is_shutdown = True
        self.wake()
        for node in self.get_nodes():
            self.remove_node(node)
        return True

    # ---- spinning ----------------------------------------------------------------------
    def spin(self) -> None:
        while self._context.ok() and not self._is_shutdown:
            try:
                work = self._next_work(None)
            except ShutdownException:
                return
            if work is not None:
                self._execute(work, burst=SPIN_BURST)

    def spin_once(self, timeout_sec: float | None = None) -> None:
        try:
            work = self._next_work(timeout_sec)
        except ShutdownException:
            return  # as rclpy: shutting the executor down just ends spinning
        if work is not None:
            self._execute(work)

    def spin_until_future_complete(self, future: Future, timeout_sec: float | None = None) -> None:
        future.add_done_callback(lambda _: self.wake())
        deadline = None if timeout_sec is None or timeout_sec < 0 else \
            time.monotonic() + timeout_sec
        while self._context.ok() and not self._is_shutdown and not future.done():
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0:
                return
            self.spin_once(remaining)

    def spin_once_until_future_complete(self, future: Future,
                                        timeout_sec: float | None = None) -> None:
        future.add_done_callback(lambda _: self.wake())
        self.spin_once(timeout_sec)

    def create_task(self, callback: Callable[..., Any] | Coroutine[Any, Any, Any],
                    *args: Any) -> Task:
        """Run a coroutine (or a function) on this executor; the Task holds its result."""
        coroutine = callback if inspect.iscoroutine(callback) else _as_coroutine(callback, args)
        task = Task(coroutine, reschedule=lambda t: self._schedule(t, _ANY_GROUP))
        self._schedule(task, _ANY_GROUP)
        return task

    def invoke(self, group: CallbackGroup, function: Callable[..., Any], *args: Any,
               on_done: Callable[[Any], None] | None = None) -> None:
        """Call an entity's callback; a coroutine it returns continues as a Task."""
        result = function(*args)
        if not inspect.iscoroutine(result):
            if on_done is not None:
                on_done(result)
            return
        task = Task(result, reschedule=lambda t: self._schedule(t, group))
        if on_done is not None:
            task.add_done_callback(lambda t: t.exception() is None and on_done(t.result()))
        task.step()
        if task.done() and task.exception() is not None:
            raise task.exception()  # type: ignore[misc]

    def _schedule(self, task: Task, group: CallbackGroup) -> None:
        self._enqueue(_TaskStep(task, group))
        self.wake()

    # ---- internals ---------------------------------------------------------------------
    def _enqueue(self, waitable: Waitable) -> None:
        with self._lock:
            if not waitable.queued:
                waitable.queued = True
                self._ready.append(waitable)

    def _next_work(self, timeout_sec: float | None) -> Waitable | None:
        with self._lock:
            if self._ready:
                return self._ready.popleft()
        self._collect(timeout_sec)
        with self._lock:
            return self._ready.popleft() if self._ready else None

    def _execute(self, waitable: Waitable, burst: int = 1) -> None:
        """Run up to `burst` queued callbacks of one entity (spin_once runs exactly one)."""
        with self._lock:
            waitable.queued = False
        if waitable.destroyed:
            return
        try:
            waitable.execute_one(self)
            for _ in range(burst - 1):
                if not waitable.pending or waitable.destroyed:
                    break
                waitable.execute_one(self)
        except DDSException:
            if not waitable.destroyed:
                raise  # a destroyed entity's last reply has nowhere to go
        finally:
            if waitable.pending and not waitable.destroyed:
                self._enqueue(waitable)

    def _check_running(self) -> None:
        if self._is_shutdown:
            raise ShutdownException()
        if not self._context.ok():
            raise ExternalShutdownException()

    def _collect(self, timeout_sec: float | None) -> None:
        """Wait until something is ready (or the timeout passes) and queue it."""
        self._check_running()
        self._sync_waitset()
        now = time.monotonic_ns()
        limit = MAX_WAIT_NS if timeout_sec is None or timeout_sec < 0 else \
            max(0, int(timeout_sec * 1e9))
        deadline = now + limit
        for timer in self._timers:
            due = timer.next_deadline_ns()
            if due is not None:
                deadline = min(deadline, due)
        assert self._waitset is not None and self._wake is not None
        keys = self._waitset.wait_keys(min(max(0, deadline - now), MAX_WAIT_NS))
        self._check_running()
        for key in keys:
            if key == WAKE_KEY:
                self._wake.take()
                continue
            waitable = self._keyed.get(key)
            if waitable is not None and not waitable.destroyed:
                try:
                    waitable.collect()
                except DDSException:
                    if not waitable.destroyed:
                        raise
                    continue  # destroyed by another thread while we were taking from it
                if waitable.pending:
                    self._enqueue(waitable)
        for timer in self._timers:
            timer.collect()
            if timer.pending:
                self._enqueue(timer)

    def _sync_waitset(self) -> None:
        """(Re)attach the conditions of our nodes when their entities changed."""
        with self._lock:
            nodes = list(self._nodes)
            state = tuple(n._generation for n in nodes) + tuple(id(n) for n in nodes)
            if self._waitset is None:
                participant = self._context.participant
                self._waitset = KeyedWaitSet(participant)
                self._wake = DdsGuardCondition(participant)
            elif state == self._attached:
                return
            self._waitset.detach_all()
            self._waitset.attach_keyed(self._wake, WAKE_KEY)
            self._keyed, self._timers = {}, []
            key = WAKE_KEY
            for node in nodes:
                for waitable in node._waitables():
                    condition = waitable.condition()
                    if condition is None:
                        self._timers.append(waitable)
                        continue
                    key += 1
                    self._waitset.attach_keyed(condition, key)
                    self._keyed[key] = waitable
            self._attached = state


class SingleThreadedExecutor(Executor):
    """Runs every callback in the spinning thread."""


class MultiThreadedExecutor(Executor):
    """Runs callbacks on a thread pool; a MutuallyExclusiveCallbackGroup runs one at a time,
    a ReentrantCallbackGroup any number."""

    def __init__(self, num_threads: int | None = None, *, context: Context | None = None) -> None:
        super().__init__(context=context)
        self._num_threads = num_threads or os.cpu_count() or 2
        self._pool = ThreadPoolExecutor(self._num_threads, thread_name_prefix="pacts_ros")
        self._errors: deque[BaseException] = deque()

    def spin_once(self, timeout_sec: float | None = None) -> None:
        self._raise_worker_error()
        with self._lock:
            dispatchable = bool(self._ready) and self._dispatch()
        if not dispatchable:
            try:
                self._collect(timeout_sec)
            except ShutdownException:
                return
            with self._lock:
                self._dispatch()
        self._raise_worker_error()

    def _dispatch(self) -> bool:
        """Hand every runnable entity to the pool; keep the others queued, in order."""
        blocked: set[int] = set()
        kept: deque[Waitable] = deque()
        started = False
        while self._ready:
            waitable = self._ready.popleft()
            group = waitable.callback_group
            if id(group) in blocked or not group.beginning_execution():
                blocked.add(id(group))
                kept.append(waitable)
                continue
            waitable.queued = False
            self._pool.submit(self._run, waitable)
            started = True
        self._ready = kept
        return started

    def _run(self, waitable: Waitable) -> None:
        try:
            if not waitable.destroyed:
                waitable.execute_one(self)
        except BaseException as exc:  # surfaced from spin() in the spinning thread
            self._errors.append(exc)
        finally:
            waitable.callback_group.ending_execution()
            if waitable.pending and not waitable.destroyed:
                self._enqueue(waitable)
            self.wake()

    def _raise_worker_error(self) -> None:
        if self._errors:
            raise self._errors.popleft()

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        super().shutdown(timeout_sec)
        self._pool.shutdown(wait=timeout_sec is None or timeout_sec > 0)
        return True


class _AnyGroup(CallbackGroup):
    """Tasks created with create_task() run whenever a thread is free."""

    def can_execute(self) -> bool:
        return True

    def beginning_execution(self) -> bool:
        return True

    def ending_execution(self) -> None:
        return None


_ANY_GROUP = _AnyGroup()


async def _call(function: Callable[..., Any], args: tuple[Any, ...]) -> Any:
    result = function(*args)
    if inspect.isawaitable(result):
        result = await result
    return result


def _as_coroutine(function: Callable[..., Any], args: tuple[Any, ...]) -> Coroutine[Any, Any, Any]:
    return _call(function, args)
