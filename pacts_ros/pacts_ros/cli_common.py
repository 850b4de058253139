"""What the pacts-ros verbs share: a hidden CLI node, graph settling, and YAML <-> messages."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import yaml

from .dds.context import Context
from .dds.graph import wait_for_topic_types
from .dds.messages import Message
from .dds.node import Node
from .dds.typesupport import UnknownTypeError, registry


class CliError(Exception):
    """A user error the CLI reports in one line and exits 1 for."""


@contextmanager
def cli_node(label: str) -> Iterator[Node]:
    """A node in a context of its own, hidden from `node list` by its leading underscore."""
    context = Context()
    context.init([])
    node = Node(f"_pacts_ros_{label}_{os.getpid()}", context=context,
                start_parameter_services=False)
    try:
        yield node
    finally:
        context.try_shutdown()


def topic_type(node: Node, topic: str, wait_s: float) -> str:
    """The one ROS type of a topic as discovered; waits up to wait_s for it to appear."""
    types = wait_for_topic_types(node.context.graph, topic, wait_s)
    if len(types) > 1:
        raise CliError(f"topic {topic} carries several types: {', '.join(sorted(types))}")
    if not types:
        raise CliError(
            f"could not determine the type of topic {topic}: nobody publishes or "
            f"subscribes to it (waited {wait_s:g} s); pass the type explicitly"
        )
    return next(iter(types))


def load_message_class(name: str, kind: str) -> Any:
    """A message ('msg') or service ('srv') class; unknown names become CliError."""
    types = registry()
    label = "service" if kind == "srv" else "message"
    try:
        full = types.canonical_name(name, kind)
        return types.service_class(full) if kind == "srv" else types.message_class(full)
    except UnknownTypeError as exc:
        raise CliError(f"unknown {label} type: {exc}") from None
    except ValueError as exc:
        raise CliError(f"bad {label} type: {exc}") from None


def parse_yaml_argument(text: str, what: str) -> dict[str, Any]:
    try:
        values = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as exc:
        raise CliError(f"{what} is not valid YAML: {exc}") from None
    if values is None:
        return {}
    if not isinstance(values, dict):
        raise CliError(f"{what} must be a YAML mapping of field names to values, got {text!r}")
    return values


def fill_message(message: Message, values: dict[str, Any], path: str = "") -> Message:
    """Set fields from a YAML mapping; nested messages take mappings, `now`/`auto` stamp times."""
    for name, value in values.items():
        where = f"{path}{name}"
        if name not in message._field_set:
            raise CliError(f"{message.__msgtype__} has no field {where!r}; fields are "
                           f"{', '.join(message._fields)}")
        try:
            setattr(message, name, _field_value(type(message), name, value, where))
        except (TypeError, ValueError) as exc:
            raise CliError(f"field {where!r}: {exc}") from None
    return message


def _field_value(owner: type[Message], name: str, value: Any, where: str) -> Any:
    nested = owner._nested.get(name)
    if nested is None:
        return value
    if isinstance(value, list):
        if not all(isinstance(item, dict) for item in value):
            raise CliError(f"field {where!r} holds {nested.__msgtype__} messages: give mappings")
        return [fill_message(nested(), item, f"{where}[{i}].") for i, item in enumerate(value)]
    if value in ("now", "auto") and nested.__msgtype__ in (
        "builtin_interfaces/msg/Time", "std_msgs/msg/Header"
    ):
        stamp = time.time_ns()
        now = registry().message_class("builtin_interfaces/msg/Time")(
            sec=stamp // 1_000_000_000, nanosec=stamp % 1_000_000_000)
        return now if nested.__msgtype__ == "builtin_interfaces/msg/Time" else nested(stamp=now)
    if not isinstance(value, dict):
        raise CliError(f"field {where!r} is a {nested.__msgtype__}: give a mapping")
    return fill_message(nested(), value, where + ".")


def message_to_data(message: Any) -> Any:
    """Plain YAML-able data of a message (what `topic echo` prints)."""
    if isinstance(message, Message):
        return {name: message_to_data(getattr(message, name)) for name in message._fields}
    if isinstance(message, np.ndarray):
        return message.tolist()
    if isinstance(message, list):
        return [message_to_data(item) for item in message]
    return message


def message_to_yaml(message: Any) -> str:
    return yaml.safe_dump(message_to_data(message), sort_keys=False, default_flow_style=False,
                          allow_unicode=True, width=1000)
