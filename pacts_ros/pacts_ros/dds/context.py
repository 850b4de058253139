"""rclpy.context.Context: one DDS participant per context, shared by all of its nodes.

The participant is created with the first node (like rmw_cyclonedds) in ROS_DOMAIN_ID with the
loopback config of config.py, and deleted at shutdown so peers see it leave at once.
"""

from __future__ import annotations

import atexit
import itertools
import signal
import threading
import weakref
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from cyclonedds.core import DDSException, Policy, Qos
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.topic import Topic

from . import config, wire
from .arguments import RosArguments, parse_ros_args
from .exceptions import NotInitializedException
from .logging import get_logger, set_logger_level
from .typesupport import registry

if TYPE_CHECKING:
    from .graph import DiscoveryPublisher, GraphCache, NodeEntities

_domains: dict[int, list[Any]] = {}  # domain id -> [Domain, participants using it]
_domains_lock = threading.Lock()
_request_sequence = itertools.count(1)  # process-wide, as rmw_cyclonedds numbers requests
_contexts: weakref.WeakSet[Context] = weakref.WeakSet()


class Context:
    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._initialized = False
        self._shutdown = False
        self.argv: list[str] = []
        self.ros_arguments = RosArguments()
        self._domain_id: int | None = None
        self._participant: DomainParticipant | None = None
        self._participant_gid = b""
        self._topics: dict[tuple[str, str, bool], Topic] = {}
        self._nodes: list[Any] = []
        self._discovery: DiscoveryPublisher | None = None
        self._graph: GraphCache | None = None
        self._shutdown_callbacks: list[Callable[[], None]] = []
        self._client_service_ids = itertools.count(1)
        self._exit_hook = False
        self._released = False

    # ---- lifecycle ---------------------------------------------------------------------
    def init(self, args: list[str] | None = None, *, domain_id: int | None = None) -> None:
        with self._lock:
            if self._initialized and not self._released:
                raise RuntimeError("this context is already initialized")
            self.argv = list(args or [])
            self.ros_arguments = parse_ros_args(self.argv)
            for logger, level in self.ros_arguments.log_levels:
                set_logger_level(logger, level)
            self._domain_id = config.domain_id() if domain_id is None else int(domain_id)
            self._initialized, self._shutdown, self._released = True, False, False
            _contexts.add(self)
            if not self._exit_hook:
                atexit.register(self._at_exit)
                self._exit_hook = True

    def _at_exit(self) -> None:
        self._stop()
        self.release()

    def ok(self) -> bool:
        return self._initialized and not self._shutdown

    def check(self) -> None:
        if not self.ok():
            raise NotInitializedException(
                "rclpy.init() has not been called" if not self._initialized
                else "the context has been shut down"
            )

    def on_shutdown(self, callback: Callable[[], None]) -> None:
        self._shutdown_callbacks.append(callback)

    def shutdown(self) -> None:
        """Stop every executor of this context, then destroy its nodes and its participant.
        After a signal stopped the context, this still releases what it holds (no error)."""
        with self._lock:
            if not self._initialized or self._released:
                raise RuntimeError("the context is not initialized or already shut down")
        if not self._shutdown:
            self._stop()
        self.release()

    def try_shutdown(self) -> None:
        if self._initialized and not self._released:
            self.shutdown()

    def _stop(self) -> None:
        with self._lock:
            if not self.ok():
                return
            self._shutdown = True
            callbacks, self._shutdown_callbacks = self._shutdown_callbacks, []
        for callback in callbacks:
            callback()

    def stop_from_signal(self) -> None:
        """Only flag and wake (a signal handler may interrupt an executor mid-take);
        resources go at the following shutdown() or at exit."""
        self._stop()

    def release(self) -> None:
        with self._lock:
            for node in list(self._nodes):
                node.destroy_node()
            self._release_participant()
            self._released = self._initialized

    @property
    def domain_id(self) -> int:
        self.check()
        return self._domain_id  # type: ignore[return-value]

    # ---- DDS entities ----------------------------------------------------------------------
    @property
    def participant(self) -> DomainParticipant:
        with self._lock:
            self.check()
            if self._participant is None:
                self._participant = self._create_participant()
                self._participant_gid = wire.guid_bytes(self._participant)
            return self._participant

    @property
    def participant_gid(self) -> bytes:
        self.participant  # noqa: B018 - creates it when needed
        return self._participant_gid

    def _create_participant(self) -> DomainParticipant:
        domain_id = self.domain_id
        with _domains_lock:
            entry = _domains.get(domain_id)
            if entry is None:
                entry = [_create_domain(domain_id), 0]
                _domains[domain_id] = entry
            entry[1] += 1
        return DomainParticipant(domain_id, qos=Qos(Policy.Userdata(data=b"enclave=/;")))

    def _release_participant(self) -> None:
        for closable in (self._graph, self._discovery):
            if closable is not None:
                closable.close()
        self._graph = self._discovery = None
        self._topics.clear()
        if self._participant is not None:
            wire.delete(self._participant)
            self._participant = None
            with _domains_lock:
                entry = _domains.get(self._domain_id)  # type: ignore[arg-type]
                if entry is not None:
                    entry[1] -= 1
                    if entry[1] == 0:
                        wire.delete(entry[0])
                        del _domains[self._domain_id]  # type: ignore[arg-type]

    def topic(self, dds_name: str, typename: str, *, service_header: bool = False) -> Topic:
        """The participant's DDS topic for a name and ROS type (made once, then shared)."""
        key = (dds_name, typename, service_header)
        with self._lock:
            topic = self._topics.get(key)
            if topic is None:
                idl = registry().idl_class(typename, service_header=service_header)
                topic = Topic(self.participant, dds_name, idl)
                self._topics[key] = topic
            return topic

    def next_request_sequence(self) -> int:
        return next(_request_sequence)

    def next_client_service_id(self) -> str:
        """rmw_cyclonedds' client/service id: participant GUID prefix + a big-endian counter,
        printed as hex bytes joined by '.' (the first one padded to two characters)."""
        counter = next(self._client_service_ids)
        raw = self.participant_gid[:12] + counter.to_bytes(4, "big")
        return f"{raw[0]:2x}" + "".join(f".{b:x}" for b in raw[1:])

    # ---- graph -------------------------------------------------------------------------
    def register_node(self, node: Any) -> None:
        with self._lock:
            self._nodes.append(node)
        self.publish_graph()

    def unregister_node(self, node: Any) -> None:
        with self._lock:
            if node in self._nodes:
                self._nodes.remove(node)
        self.publish_graph()

    def publish_graph(self) -> None:
        from .graph import DiscoveryPublisher

        with self._lock:
            if not self.ok() or self._participant is None and not self._nodes:
                return
            if self._discovery is None:
                self._discovery = DiscoveryPublisher(self)
            snapshot: list[NodeEntities] = [n._graph_entities() for n in self._nodes]
            self._discovery.publish(snapshot)

    @property
    def graph(self) -> GraphCache:
        from .graph import GraphCache

        with self._lock:
            if self._graph is None:
                self._graph = GraphCache(self)
            return self._graph


def _create_domain(domain_id: int) -> Domain | None:
    """Our loopback-configured domain; None when Cyclone should configure it (CYCLONEDDS_URI)
    or when something else in this process already created it."""
    xml = config.cyclone_config()
    if xml is None:
        return None
    try:
        return Domain(domain_id, xml)
    except DDSException:
        get_logger("pacts_ros.dds").debug(
            f"domain {domain_id} already exists in this process; joining it as configured"
        )
        return None


_default_context = Context()


def get_default_context() -> Context:
    return _default_context


def install_signal_handlers() -> None:
    """SIGINT and SIGTERM shut every context down (spinning executors then return with
    ExternalShutdownException); SIGINT still raises KeyboardInterrupt as Python's default."""
    if threading.current_thread() is not threading.main_thread():
        return
    for signum in (signal.SIGINT, signal.SIGTERM):
        previous = signal.getsignal(signum)
        if getattr(previous, "_pacts_ros_handler", False):
            continue

        def handler(number: int, frame: Any, previous: Any = previous) -> None:
            for context in list(_contexts):
                context.stop_from_signal()
            if callable(previous):
                previous(number, frame)

        handler._pacts_ros_handler = True  # type: ignore[attr-defined]
        signal.signal(signum, handler)
