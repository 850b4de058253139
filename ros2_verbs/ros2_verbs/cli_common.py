"""What the pacts-ros verbs share: a hidden rclpy node per command, discovery waits, type names,
the reader QoS ros2 would pick, and YAML <-> messages (rosidl_runtime_py is not on PyPI)."""

from __future__ import annotations

import argparse
import array
import importlib
import itertools
import os
import sys
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import partial
from typing import Any

import numpy as np
import rclpy
import yaml
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSPresetProfiles,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.signals import SignalHandlerOptions
from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden
from rclpy.validate_full_topic_name import validate_full_topic_name
from rosidl_parser.definition import (
    AbstractNestedType,
    AbstractString,
    AbstractWString,
    NamespacedType,
)

from .interfaces import UnknownInterfaceError, msg_type, type_name_of

DEFAULT_SPIN_TIME = 4.0  # the longest wait for discovery: one Fast DDS announcement period (3 s)
QUICK_DISCOVERY_S = 0.3  # first remote node found this fast: the initial exchange worked
DISCOVERY_TRIES = 4  # fresh participants tried when none finds another node that fast
_serial = itertools.count()


class CliError(Exception):
    """A user error the CLI reports in one line and exits 1 for."""


# ----- the command's own node -----

@contextmanager
def cli_node(label: str, name: str | None = None) -> Iterator[Node]:
    """A node in a context of its own (init/shutdown per command), hidden from `node list` by
    its leading underscore, added to a single-threaded executor (`node.executor`).

    Fast DDS sometimes loses a new participant's first exchange with the others, and then
    finds them only at their next announcement, up to 3 s later. A participant that sees no
    other node within QUICK_DISCOVERY_S is therefore replaced by a fresh one (a new draw), up
    to DISCOVERY_TRIES times: a ros2 daemon would hide this, and there is none here."""
    for attempt in range(DISCOVERY_TRIES):
        context, node = _start(label, name)
        if attempt == DISCOVERY_TRIES - 1 or wait_for(lambda n=node: _remote_nodes(n),
                                                      QUICK_DISCOVERY_S, period=0.01):
            break
        _stop(context, node)
    try:
        yield node
    finally:
        _stop(context, node)


def _start(label: str, name: str | None) -> tuple[Context, Node]:
    context = Context()
    # No rclpy signal handlers: Ctrl-C stays Python's KeyboardInterrupt, which main() turns
    # into a quiet exit 0 after the verb's own cleanup (e.g. cancelling a goal) has run.
    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = Node(name or f"_pacts_ros_{label}_{os.getpid()}_{next(_serial)}", context=context,
                    start_parameter_services=False, enable_rosout=False)
    except BaseException:
        rclpy.try_shutdown(context=context)
        raise
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.cli_executor = executor  # node.executor is only a weak reference
    return context, node


def _stop(context: Context, node: Node) -> None:
    executor = node.executor
    try:
        if executor is not None:
            executor.remove_node(node)
            executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def _remote_nodes(node: Node) -> list[tuple[str, str]]:
    own = (node.get_name(), node.get_namespace())
    return [n for n in node.get_node_names_and_namespaces() if n != own]


def spin_until(node: Node, done: Callable[[], bool], timeout: float | None) -> bool:
    """Spin the node's executor until done() or timeout (None: forever); short waits keep
    Ctrl-C prompt."""
    deadline = None if timeout is None else time.monotonic() + timeout
    while not done():
        left = None if deadline is None else deadline - time.monotonic()
        if left is not None and left <= 0:
            return done()
        node.executor.spin_once(timeout_sec=0.05 if left is None else min(0.05, left))
    return True


def wait_future(node: Node, future: Any, timeout: float | None, what: str) -> Any:
    if not spin_until(node, future.done, timeout):
        raise CliError(f"no answer to {what} within {timeout:g} s")
    if future.exception() is not None:
        raise CliError(f"{what} failed: {future.exception()}")
    return future.result()


def add_spin_time(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME,
                        help="longest wait for discovery, in seconds (default %(default)s)")


def settle(node: Node, max_s: float) -> None:
    """Wait until discovery has shown the graph (the middleware fills it; nothing is spun), as
    well as a daemon-less command can tell. Fast DDS either finds the other participants within
    a few hundred ms, or, when its first exchange with them is lost, only at their next
    announcement (up to ~3 s later, one by one): so stop early only after a quick first find
    and a quiet spell, else wait max_s."""
    own = node.get_fully_qualified_name()
    start = time.monotonic()
    last_change, previous, first_remote = start, None, None
    while True:
        nodes = node.get_node_names_and_namespaces()
        snapshot = (sorted(nodes),
                    sorted((n, tuple(t)) for n, t in node.get_topic_names_and_types()),
                    sorted((n, tuple(t)) for n, t in node.get_service_names_and_types()))
        now = time.monotonic()
        if snapshot != previous:
            previous, last_change = snapshot, now
        if first_remote is None and any(ns.rstrip("/") + "/" + n != own for n, ns in nodes):
            first_remote = now - start
        elapsed = now - start
        quick = first_remote is not None and first_remote <= QUICK_DISCOVERY_S
        if elapsed >= max_s or (quick and elapsed >= 0.5 and now - last_change >= 0.3):
            return
        time.sleep(0.02)


def wait_for(predicate: Callable[[], Any], timeout: float, period: float = 0.05) -> Any:
    """predicate()'s first truthy value within timeout (graph queries need no spinning)."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() >= deadline:
            return value
        time.sleep(period)


# ----- names and types -----

def full_name(name: str, kind: str = "topic") -> str:
    """/name of a topic or service given with or without its leading slash."""
    name = name if name.startswith("/") else "/" + name
    try:
        validate_full_topic_name(name, is_service=kind == "service")
    except Exception as exc:  # rclpy's InvalidTopicNameException / InvalidServiceNameException
        raise CliError(f"invalid {kind} name {name!r}: {exc}") from None
    return name


def node_full_name(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def is_hidden(name: str) -> bool:
    return topic_or_service_is_hidden(name)


def node_names(node: Node, include_hidden: bool = False) -> list[str]:
    names = {ns.rstrip("/") + "/" + n for n, ns in node.get_node_names_and_namespaces()}
    return sorted(n for n in names if include_hidden or not n.rsplit("/", 1)[-1].startswith("_"))


def load_interface(name: str, kind: str) -> Any:
    """The class of a message ('msg'), service ('srv') or action ('action') type; `pkg/Name` is
    read as `pkg/<kind>/Name` the way ros2 does. Unknown names become CliError."""
    label = {"msg": "message", "srv": "service", "action": "action"}[kind]
    parts = name.strip("/").split("/")
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or not all(parts):
        raise CliError(f"the passed {label} type {name!r} is invalid: expected "
                       f"'package/{kind}/Name'")
    if parts[1] != kind:
        raise CliError(f"the passed {label} type {name!r} is invalid: it is not a {kind} type")
    try:
        return msg_type("/".join(parts))
    except (UnknownInterfaceError, ValueError) as exc:
        raise CliError(f"unknown {label} type: {exc}") from None


def interface_name(cls: Any) -> str:
    """pkg/msg|srv|action/Name of a rosidl class."""
    return type_name_of(cls)


def type_hash_string(type_hash: Any) -> str:
    """RIHS01_<hex> of an rclpy TypeHash (what rosbag2 stores as a connection's type hash)."""
    return f"RIHS{type_hash.version:02d}_{bytes(type_hash.value).hex()}"


# ----- QoS -----

def add_qos_arguments(parser: argparse.ArgumentParser, default_profile: str) -> None:
    profiles = [k for k in QoSPresetProfiles.short_keys() if k not in ("unknown",)]
    parser.add_argument("--qos-profile", choices=profiles,
                        help=f"QoS preset profile (default: {default_profile}, adapted to the "
                             "publishers where reading)")
    parser.add_argument("--qos-depth", metavar="N", type=int, help="queue size")
    parser.add_argument("--qos-history", choices=["system_default", "keep_last", "keep_all"])
    parser.add_argument("--qos-reliability",
                        choices=["system_default", "reliable", "best_effort"])
    parser.add_argument("--qos-durability",
                        choices=["system_default", "transient_local", "volatile"])


def _copy(profile: QoSProfile) -> QoSProfile:
    return QoSProfile(history=profile.history, depth=profile.depth,
                      reliability=profile.reliability, durability=profile.durability,
                      lifespan=profile.lifespan, deadline=profile.deadline,
                      liveliness=profile.liveliness,
                      liveliness_lease_duration=profile.liveliness_lease_duration)


def _apply_qos_arguments(profile: QoSProfile, args: argparse.Namespace) -> QoSProfile:
    if getattr(args, "qos_history", None):
        profile.history = HistoryPolicy[args.qos_history.upper()]
    if getattr(args, "qos_depth", None) is not None:
        profile.depth = args.qos_depth
    if getattr(args, "qos_reliability", None):
        profile.reliability = ReliabilityPolicy[args.qos_reliability.upper()]
    if getattr(args, "qos_durability", None):
        profile.durability = DurabilityPolicy[args.qos_durability.upper()]
    return profile


def qos_from_arguments(args: argparse.Namespace, default_profile: str) -> QoSProfile:
    """--qos-profile (or the verb's default preset), then the single --qos-* policies."""
    name = getattr(args, "qos_profile", None) or default_profile
    return _apply_qos_arguments(_copy(QoSPresetProfiles.get_from_short_key(name)), args)


def qos_given(args: argparse.Namespace | None) -> bool:
    return args is not None and any(getattr(args, f"qos_{key}", None) is not None
                                    for key in ("reliability", "durability", "depth", "history"))


def reader_qos(node: Node, topic: str, args: argparse.Namespace | None = None, *,
               default_profile: str = "sensor_data", depth: int | None = None,
               warn: bool = False) -> QoSProfile:
    """The QoS ros2 topic echo and rosbag2 subscribe with: the user's --qos-* policies if any
    are given, else the preset adapted to the discovered publishers (reliable only if every one
    is, transient_local only if every one is, so that all of them can serve the reader)."""
    if qos_given(args):
        return qos_from_arguments(args, default_profile)
    name = getattr(args, "qos_profile", None) or default_profile
    profile = _copy(QoSPresetProfiles.get_from_short_key(name))
    if depth is not None:
        profile.depth = depth
    offered = [p.qos_profile for p in node.get_publishers_info_by_topic(topic)]
    if not offered:
        return profile
    reliable = sum(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = sum(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    if warn and 0 < reliable < len(offered):
        print("Some, but not all, publishers are offering QoSReliabilityPolicy.RELIABLE. "
              "Falling back to QoSReliabilityPolicy.BEST_EFFORT as it will connect to all "
              "publishers")
    if warn and 0 < latched < len(offered):
        print("Some, but not all, publishers are offering QoSDurabilityPolicy.TRANSIENT_LOCAL. "
              "Falling back to QoSDurabilityPolicy.VOLATILE as it will connect to all "
              "publishers")
    profile.reliability = (ReliabilityPolicy.RELIABLE if reliable == len(offered)
                           else ReliabilityPolicy.BEST_EFFORT)
    profile.durability = (DurabilityPolicy.TRANSIENT_LOCAL if latched == len(offered)
                          else DurabilityPolicy.VOLATILE)
    return profile


# ----- YAML -> messages -----

def parse_yaml_values(text: str, what: str) -> dict[str, Any]:
    """A YAML mapping given on the command line (ros2 takes the same strings)."""
    try:
        values = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as exc:
        problem = " ".join(str(exc).split())
        raise CliError(f"{what} is not valid YAML ({problem}): {text!r}") from None
    if values is None:
        return {}
    if not isinstance(values, dict):
        raise CliError(f"{what} needs to be a dictionary in YAML format (e.g. "
                       f"\"{{data: 1}}\"), got {text!r}")
    return values


def set_message_fields(message: Any, values: dict[str, Any]) -> list[Callable[[Any], None]]:
    """Fill a message from YAML data the way rosidl_runtime_py.set_message_fields does (that
    package is not on PyPI): nested messages take mappings, arrays and sequences take lists
    (of mappings for messages); a Header `auto` or a Time `now` is left for the returned
    setters, which the caller calls with a builtin_interfaces/msg/Time at send time."""
    stampers: list[Callable[[Any], None]] = []
    _fill(message, values, "", stampers)
    return stampers


def stamp_now(stampers: list[Callable[[Any], None]]) -> None:
    if stampers:
        now = time.time_ns()
        Time = msg_type("builtin_interfaces/msg/Time")
        for stamper in stampers:
            stamper(Time(sec=now // 1_000_000_000, nanosec=now % 1_000_000_000))


_TIME, _HEADER = "builtin_interfaces/msg/Time", "std_msgs/msg/Header"
_FLOATS = {"float", "double", "long double"}
_INTEGERS = {f"{sign}int{bits}": ((0, 2 ** bits - 1) if sign else (-2 ** (bits - 1),
                                                                   2 ** (bits - 1) - 1))
             for sign in ("", "u") for bits in (8, 16, 32, 64)}
_INTEGERS["char"] = (0, 255)


def _fill(message: Any, values: Any, path: str, stampers: list) -> Any:
    typename = type_name_of(message)
    if not isinstance(values, dict):
        where = f"field {path.rstrip('.')!r}" if path else "the message"
        raise CliError(f"{where} is a {typename}: give a mapping of its fields, got {values!r}")
    fields = message.get_fields_and_field_types()
    slots = dict(zip(fields, message.SLOT_TYPES, strict=True))
    for name, value in values.items():
        where = f"{path}{name}"
        if name not in slots:
            raise CliError(f"{typename} has no field {where!r}; its fields are: "
                           f"{', '.join(fields) or '(none)'}")
        current = getattr(message, name)
        new = _field_value(message, name, slots[name], current, value, where, stampers)
        if new is not current:
            try:
                setattr(message, name, new)
            except (AssertionError, TypeError, ValueError, OverflowError) as exc:
                raise CliError(f"field {where!r}: {exc}") from None
    return message


def _message_class(slot: NamespacedType) -> Any:
    return getattr(importlib.import_module(".".join(slot.namespaces)), slot.name)


def _field_value(owner: Any, name: str, slot: Any, current: Any, value: Any, where: str,
                 stampers: list) -> Any:
    if isinstance(slot, NamespacedType):
        nested = "/".join([*slot.namespaces, slot.name])
        if value in ("now", "auto") and nested == _TIME:
            stampers.append(partial(setattr, owner, name))
            return current
        if value in ("now", "auto") and nested == _HEADER:
            stampers.append(partial(setattr, current, "stamp"))
            return current
        return _fill(_message_class(slot)(), value, where + ".", stampers)
    if isinstance(slot, AbstractNestedType):
        if not isinstance(value, list):
            raise CliError(f"field {where!r} is a sequence: give a YAML list, got {value!r}")
        size = getattr(slot, "size", None)  # a fixed array
        bound = getattr(slot, "maximum_size", None)  # a bounded sequence
        if size is not None and len(value) != size:
            raise CliError(f"field {where!r} is an array of {size} values, got {len(value)}")
        if bound is not None and len(value) > bound:
            raise CliError(f"field {where!r} holds at most {bound} values, got {len(value)}")
        element = slot.value_type
        if isinstance(element, NamespacedType):
            cls = _message_class(element)
            return [_fill(cls(), item, f"{where}[{i}].", stampers) for i, item in enumerate(value)]
        items = [_scalar(element, item, f"{where}[{i}]") for i, item in enumerate(value)]
        try:
            if isinstance(current, np.ndarray):
                return np.array(items, dtype=current.dtype)
            if isinstance(current, array.array):
                return array.array(current.typecode, items)
        except (TypeError, ValueError, OverflowError) as exc:
            raise CliError(f"field {where!r}: {exc}") from None
        return items
    return _scalar(slot, value, where)


def _scalar(slot: Any, value: Any, where: str) -> Any:
    """A primitive field's value from YAML, converting only what cannot lose meaning."""
    kind = getattr(slot, "typename", None)
    wrong = f"field {where!r} is a {kind or 'string'}, got {value!r}"
    if isinstance(slot, (AbstractString, AbstractWString)):
        bound = getattr(slot, "maximum_size", None)
        if isinstance(value, str) and bound is not None and len(value) > bound:
            raise CliError(f"field {where!r} holds at most {bound} characters, got {value!r}")
        if isinstance(value, str):
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return str(value)  # `data: 42` means the text 42, as with ros2
        raise CliError(wrong + " (quote it to pass text)")
    if kind == "boolean":
        if isinstance(value, bool):
            return value
        raise CliError(wrong + " (use true or false)")
    if kind in _FLOATS:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        raise CliError(wrong)
    if kind in _INTEGERS:
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, int) and not isinstance(value, bool):
            low, high = _INTEGERS[kind]
            if not low <= value <= high:  # generated messages check this only on request
                raise CliError(f"field {where!r} is a {kind}: {value} is not in [{low}, {high}]")
            return value
        raise CliError(wrong)
    if kind == "octet":
        if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 256:
            return bytes([value])
        if isinstance(value, bytes) and len(value) == 1:
            return value
        if isinstance(value, str) and len(value) == 1 and ord(value) < 256:
            return bytes([ord(value)])  # how message_to_yaml (and ros2 echo) prints a byte
        raise CliError(wrong + " (a byte is an integer 0..255)")
    return value


# ----- messages -> YAML -----

def message_to_ordereddict(message: Any, *, truncate_length: int | None = None,
                           no_arr: bool = False, no_str: bool = False) -> OrderedDict:
    """Fields in .msg order as plain data, as rosidl_runtime_py's function of this name gives
    `ros2 topic echo` (not on PyPI): arrays become lists, long ones cut at truncate_length."""
    data = OrderedDict()
    for name, slot in zip(message.get_fields_and_field_types(), message.SLOT_TYPES, strict=True):
        data[name] = _convert(getattr(message, name), slot, truncate_length, no_arr, no_str)
    return data


def _convert(value: Any, slot: Any, truncate: int | None, no_arr: bool, no_str: bool) -> Any:
    if isinstance(value, bytes):
        text = "".join(chr(c) for c in value)
        return text[:truncate] + "..." if truncate is not None and len(text) > truncate else text
    if isinstance(value, str):
        if no_str:
            return f"<string length: <{len(value)}>>"
        return value[:truncate] + "..." if truncate is not None and len(value) > truncate else value
    if isinstance(value, (list, tuple, array.array, np.ndarray)):
        if no_arr and slot is not None:
            return _array_summary(value, slot)
        cut = truncate is not None and len(value) > truncate
        items = [_convert(v, None, truncate, no_arr, no_str)
                 for v in (value[:truncate] if cut else value)]
        return items + ["..."] if cut else items
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (bool, int, float)):
        return value
    return message_to_ordereddict(value, truncate_length=truncate, no_arr=no_arr, no_str=no_str)


def _array_summary(value: Any, slot: Any) -> str:
    element = slot.value_type
    name = ("/".join([*element.namespaces, element.name]) if isinstance(element, NamespacedType)
            else "string" if isinstance(element, AbstractString)
            else "wstring" if isinstance(element, AbstractWString)
            else getattr(element, "typename", "unknown"))
    kind = type(slot).__name__
    if kind == "Array":
        return f"<array type: {name}[{slot.size}]>"
    if kind == "BoundedSequence":
        return f"<sequence type: {name}[{slot.maximum_size}], length: {len(value)}>"
    return f"<sequence type: {name}, length: {len(value)}>"


class _Dumper(yaml.SafeDumper):
    """Keeps OrderedDict in field order, as ros2's registered representer does."""


def _represent_ordereddict(dumper: yaml.SafeDumper, data: OrderedDict) -> yaml.MappingNode:
    items = [(dumper.represent_data(k), dumper.represent_data(v)) for k, v in data.items()]
    return yaml.MappingNode("tag:yaml.org,2002:map", items)


_Dumper.add_representer(OrderedDict, _represent_ordereddict)


def message_to_yaml(message: Any, *, truncate_length: int | None = None, no_arr: bool = False,
                    no_str: bool = False, flow_style: bool = False) -> str:
    """The YAML text ros2 prints for a message (block style, no line wrapping, unicode kept);
    a field value that is not a message (`topic echo --field`) is dumped the same way."""
    if hasattr(message, "get_fields_and_field_types"):
        data: Any = message_to_ordereddict(message, truncate_length=truncate_length,
                                           no_arr=no_arr, no_str=no_str)
    else:
        data = _convert(message, None, truncate_length, no_arr, no_str)
    return yaml.dump(data, Dumper=_Dumper, allow_unicode=True, width=sys.maxsize,
                     default_flow_style=flow_style)


def print_names_and_types(found: list[tuple[str, list[str]]], show_types: bool,
                          count: bool) -> int:
    """What `topic|service|action list` print: a count, or a name a line (with its types)."""
    if count:
        print(len(found))
        return 0
    for name, types in found:
        print(f"{name} [{', '.join(types)}]" if show_types else name)
    return 0
