"""rclpy.node.Node over Cyclone DDS."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from typing import Any

from .arguments import ParameterOverride, RosArguments, parse_ros_args
from .callback_groups import CallbackGroup, MutuallyExclusiveCallbackGroup
from .client import Client
from .clock import Clock, ROSClock
from .context import Context, get_default_context
from .graph import NodeEntities
from .guard_condition import GuardCondition
from .logging import RcutilsLogger, get_logger
from .names import (
    expand_name,
    node_fqn,
    normalize_namespace,
    remap_name,
    validate_node_name,
)
from .parameter import Parameter, load_parameter_file, node_pattern_matches
from .parameter_store import ParameterStore
from .publisher import Publisher
from .qos import (
    QoSProfile,
    as_profile,
    qos_profile_services_default,
)
from .service import Service
from .subscription import Subscription
from .timer import Rate, Timer
from .waitable import Waitable


class Node:
    def __init__(
        self,
        node_name: str,
        *,
        context: Context | None = None,
        cli_args: list[str] | None = None,
        namespace: str | None = None,
        use_global_arguments: bool = True,
        enable_rosout: bool = True,
        start_parameter_services: bool = True,
        parameter_overrides: list[Parameter] | None = None,
        allow_undeclared_parameters: bool = False,
        automatically_declare_parameters_from_overrides: bool = False,
    ) -> None:
        self._context = context or get_default_context()
        self._context.check()
        validate_node_name(node_name)
        arguments = self._context.ros_arguments if use_global_arguments else RosArguments()
        if cli_args:
            arguments = arguments.extend(parse_ros_args(cli_args))
        self._name = validate_node_name(arguments.node_name_override(node_name) or node_name)
        self._namespace = normalize_namespace(arguments.namespace_override(node_name) or namespace)
        self._remap_rules = arguments.remap_rules
        logger_name = ".".join([*self._namespace.strip("/").split("/"), self._name]).strip(".")
        self._logger = get_logger(logger_name)
        self._clock = ROSClock()
        self.default_callback_group: CallbackGroup = MutuallyExclusiveCallbackGroup()
        self._lock = threading.RLock()
        self._generation = 0
        self._executor: Any = None
        self._destroyed = False
        self._announced = False  # in ros_discovery_info yet: announce once, when complete
        self.publishers: list[Publisher] = []
        self.subscriptions: list[Subscription] = []
        self.services: list[Service] = []
        self.clients: list[Client] = []
        self.timers: list[Timer] = []
        self.guards: list[GuardCondition] = []
        overrides = self._collect_overrides(arguments, parameter_overrides or [])
        self._parameters = ParameterStore(
            self, overrides, allow_undeclared=allow_undeclared_parameters
        )
        self._context.participant  # noqa: B018 - join the domain now, as rcl does
        self.declare_parameter("use_sim_time", False)
        if automatically_declare_parameters_from_overrides:
            for name, value in overrides.items():
                if not self.has_parameter(name):
                    self.declare_parameter(name, value)
        if start_parameter_services:
            from .parameter_service import ParameterService

            self._parameter_service = ParameterService(self)
        self._announced = True
        self._context.register_node(self)

    # ---- identity ----------------------------------------------------------------------
    @property
    def context(self) -> Context:
        return self._context

    @property
    def executor(self) -> Any:
        return self._executor

    @executor.setter
    def executor(self, executor: Any) -> None:
        self._executor = executor

    def get_name(self) -> str:
        return self._name

    def get_namespace(self) -> str:
        return self._namespace

    def get_fully_qualified_name(self) -> str:
        return node_fqn(self._name, self._namespace)

    def get_logger(self) -> RcutilsLogger:
        return self._logger

    def get_clock(self) -> Clock:
        return self._clock

    def resolve_topic_name(self, topic: str, *, only_expand: bool = False) -> str:
        return self._resolve(topic, "topic", remap=not only_expand)

    def resolve_service_name(self, service: str, *, only_expand: bool = False) -> str:
        return self._resolve(service, "service", remap=not only_expand)

    def _resolve(self, name: str, what: str, remap: bool = True) -> str:
        expanded = expand_name(name, self._name, self._namespace, what)
        if not remap:
            return expanded
        return remap_name(expanded, self._remap_rules, self._name, self._namespace, what)

    # ---- entities ----------------------------------------------------------------------
    def create_publisher(self, msg_type: type, topic: str, qos_profile: QoSProfile | int, *,
                         callback_group: CallbackGroup | None = None,
                         **_rclpy_options: Any) -> Publisher:
        publisher = Publisher(self, msg_type, self._resolve(topic, "topic"),
                              as_profile(qos_profile),
                              callback_group or self.default_callback_group)
        return self._add(self.publishers, publisher)

    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], Any],
                            qos_profile: QoSProfile | int, *,
                            callback_group: CallbackGroup | None = None, raw: bool = False,
                            **_rclpy_options: Any) -> Subscription:
        subscription = Subscription(self, msg_type, self._resolve(topic, "topic"), callback,
                                    as_profile(qos_profile),
                                    callback_group or self.default_callback_group, raw=raw)
        return self._add(self.subscriptions, subscription)

    def create_service(self, srv_type: Any, srv_name: str,
                       callback: Callable[[Any, Any], Any], *,
                       qos_profile: QoSProfile = qos_profile_services_default,
                       callback_group: CallbackGroup | None = None) -> Service:
        service = Service(self, srv_type, self._resolve(srv_name, "service"), callback,
                          as_profile(qos_profile), callback_group or self.default_callback_group)
        return self._add(self.services, service)

    def create_client(self, srv_type: Any, srv_name: str, *,
                      qos_profile: QoSProfile = qos_profile_services_default,
                      callback_group: CallbackGroup | None = None) -> Client:
        client = Client(self, srv_type, self._resolve(srv_name, "service"),
                        as_profile(qos_profile), callback_group or self.default_callback_group)
        return self._add(self.clients, client)

    def create_timer(self, timer_period_sec: float, callback: Callable[[], Any] | None,
                     callback_group: CallbackGroup | None = None, clock: Clock | None = None,
                     autostart: bool = True) -> Timer:
        timer = Timer(self, int(round(timer_period_sec * 1e9)), callback,
                      callback_group or self.default_callback_group, clock or self._clock,
                      autostart=autostart)
        return self._add(self.timers, timer, graph=False)

    def create_guard_condition(self, callback: Callable[[], Any] | None,
                               callback_group: CallbackGroup | None = None) -> GuardCondition:
        guard = GuardCondition(self, callback, callback_group or self.default_callback_group)
        return self._add(self.guards, guard, graph=False)

    def create_rate(self, frequency: float, clock: Clock | None = None) -> Rate:
        return Rate(frequency)

    def _add(self, registry: list[Any], entity: Any, graph: bool = True) -> Any:
        with self._lock:
            if self._destroyed:
                entity._close()
                raise RuntimeError(f"node {self._name!r} has been destroyed")
            registry.append(entity)
        self._entities_changed(graph=graph)
        return entity

    def _remove(self, registry: list[Any], entity: Any, graph: bool = True) -> bool:
        with self._lock:
            if entity not in registry:
                return False
            registry.remove(entity)
        entity._close()
        self._entities_changed(graph=graph)
        return True

    def _entities_changed(self, graph: bool) -> None:
        with self._lock:
            self._generation += 1
        executor = self._executor
        if executor is not None:
            executor.wake()
        if graph and self._announced and not self._destroyed:
            self._context.publish_graph()

    def destroy_publisher(self, publisher: Publisher) -> bool:
        return self._remove(self.publishers, publisher)

    def destroy_subscription(self, subscription: Subscription) -> bool:
        return self._remove(self.subscriptions, subscription)

    def destroy_service(self, service: Service) -> bool:
        return self._remove(self.services, service)

    def destroy_client(self, client: Client) -> bool:
        return self._remove(self.clients, client)

    def destroy_timer(self, timer: Timer) -> bool:
        return self._remove(self.timers, timer, graph=False)

    def destroy_guard_condition(self, guard: GuardCondition) -> bool:
        return self._remove(self.guards, guard, graph=False)

    def destroy_rate(self, rate: Rate) -> bool:
        return True

    def destroy_node(self) -> bool:
        with self._lock:
            if self._destroyed:
                return False
            self._destroyed = True
            entities = [*self.publishers, *self.subscriptions, *self.services, *self.clients,
                        *self.timers, *self.guards]
            for registry in (self.publishers, self.subscriptions, self.services, self.clients,
                             self.timers, self.guards):
                registry.clear()
            self._generation += 1
        for entity in entities:
            entity._close()
        if self._executor is not None:
            self._executor.remove_node(self)
        self._context.unregister_node(self)
        return True

    def _waitables(self) -> Iterator[Waitable]:
        with self._lock:
            yield from [*self.subscriptions, *self.services, *self.clients, *self.timers,
                        *self.guards]

    def _graph_entities(self) -> NodeEntities:
        with self._lock:
            readers = [s.gid for s in self.subscriptions] + [s.reader_gid for s in self.services]
            readers += [c.reader_gid for c in self.clients]
            writers = [p.gid for p in self.publishers] + [s.writer_gid for s in self.services]
            writers += [c.writer_gid for c in self.clients]
        return NodeEntities(self._namespace, self._name, readers, writers)

    # ---- parameters --------------------------------------------------------------------
    def _collect_overrides(self, arguments: RosArguments,
                           explicit: list[Parameter]) -> dict[str, Any]:
        """Parameter files and -p rules that match this node, in command-line order."""
        fqn = self.get_fully_qualified_name()
        overrides: dict[str, Any] = {}
        for source in arguments.parameter_sources:
            if isinstance(source, ParameterOverride):
                if source.node is None or source.node in (self._name, fqn):
                    overrides[source.name] = source.value
                continue
            for pattern, values in load_parameter_file(source):
                if node_pattern_matches(pattern, fqn):
                    overrides.update(values)
        for parameter in explicit:
            overrides[parameter.name] = parameter.value
        return overrides

    def declare_parameter(self, name: str, value: Any = None, descriptor: Any = None,
                          ignore_override: bool = False) -> Parameter:
        return self._parameters.declare(name, value, descriptor, ignore_override)

    def declare_parameters(self, namespace: str, parameters: list[tuple[Any, ...]],
                           ignore_override: bool = False) -> list[Parameter]:
        declared = []
        for entry in parameters:
            name = f"{namespace}.{entry[0]}" if namespace else entry[0]
            value = entry[1] if len(entry) > 1 else None
            descriptor = entry[2] if len(entry) > 2 else None
            declared.append(self.declare_parameter(name, value, descriptor, ignore_override))
        return declared

    def undeclare_parameter(self, name: str) -> None:
        self._parameters.undeclare(name)

    def has_parameter(self, name: str) -> bool:
        return self._parameters.has(name)

    def get_parameter(self, name: str) -> Parameter:
        return self._parameters.get(name)

    def get_parameter_or(self, name: str, alternative_value: Parameter | None = None) -> Any:
        if self.has_parameter(name):
            return self.get_parameter(name)
        return alternative_value if alternative_value is not None else \
            Parameter(name, Parameter.Type.NOT_SET)

    def get_parameters(self, names: list[str]) -> list[Parameter]:
        return [self.get_parameter(name) for name in names]

    def get_parameters_by_prefix(self, prefix: str) -> dict[str, Parameter]:
        return self._parameters.by_prefix(prefix)

    def set_parameters(self, parameters: list[Parameter]) -> list[Any]:
        return [self._parameters.set_atomically([p]) for p in parameters]

    def set_parameters_atomically(self, parameters: list[Parameter]) -> Any:
        return self._parameters.set_atomically(parameters)

    def describe_parameter(self, name: str) -> Any:
        return self._parameters.descriptor(name)

    def describe_parameters(self, names: list[str]) -> list[Any]:
        return [self.describe_parameter(name) for name in names]

    def list_parameters(self, prefixes: list[str], depth: int) -> Any:
        return self._parameters.list(prefixes, depth)

    def add_on_set_parameters_callback(self, callback: Callable[[list[Parameter]], Any]) -> Any:
        self._parameters.on_set.insert(0, callback)
        return callback

    def remove_on_set_parameters_callback(self, callback: Callable[..., Any]) -> None:
        self._parameters.on_set.remove(callback)

    def add_post_set_parameters_callback(self, callback: Callable[[list[Parameter]], None]) -> Any:
        self._parameters.post_set.append(callback)
        return callback

    def remove_post_set_parameters_callback(self, callback: Callable[..., Any]) -> None:
        self._parameters.post_set.remove(callback)

    # ---- graph -------------------------------------------------------------------------
    def get_node_names_and_namespaces(self) -> list[tuple[str, str]]:
        return [(n.name, n.namespace) for n in self._context.graph.nodes()]

    def get_node_names(self) -> list[str]:
        return [name for name, _ in self.get_node_names_and_namespaces()]

    def get_fully_qualified_node_names(self) -> list[str]:
        return [node_fqn(name, ns) for name, ns in self.get_node_names_and_namespaces()]

    def get_topic_names_and_types(self, no_demangle: bool = False) -> list[tuple[str, list[str]]]:
        found = self._context.graph.topic_names_and_types()
        return sorted((name, sorted(types)) for name, types in found.items())

    def get_service_names_and_types(self) -> list[tuple[str, list[str]]]:
        found = self._context.graph.service_names_and_types()
        return sorted((name, sorted(types)) for name, types in found.items())

    def count_publishers(self, topic_name: str) -> int:
        return self._count(topic_name, writers=True)

    def count_subscribers(self, topic_name: str) -> int:
        return self._count(topic_name, writers=False)

    def _count(self, topic_name: str, writers: bool) -> int:
        dds_name = "rt" + self._resolve(topic_name, "topic")
        return sum(1 for e in self._context.graph.endpoints(writers=writers)
                   if e.topic == dds_name)

    def __repr__(self) -> str:
        return f"Node({self.get_fully_qualified_name()!r})"
