"""ROS 2 name rules: validation, expansion of relative and `~` names, and remapping."""

from __future__ import annotations

import re
from dataclasses import dataclass

from .exceptions import (
    InvalidNamespaceException,
    InvalidNodeNameException,
    InvalidTopicNameException,
)

_NODE_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_TOKEN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def validate_node_name(name: str) -> str:
    if not _NODE_NAME.match(name or ""):
        raise InvalidNodeNameException(
            f"invalid node name {name!r}: use letters, digits and '_', not starting with a digit"
        )
    return name


def normalize_namespace(namespace: str | None) -> str:
    """'' / None -> '/', 'a/b' -> '/a/b'; raises for malformed namespaces."""
    namespace = (namespace or "").strip()
    if not namespace or namespace == "/":
        return "/"
    if not namespace.startswith("/"):
        namespace = "/" + namespace
    namespace = namespace.rstrip("/")
    for token in namespace[1:].split("/"):
        if not _TOKEN.match(token):
            raise InvalidNamespaceException(f"invalid namespace {namespace!r}: bad token {token!r}")
    return namespace


def node_fqn(name: str, namespace: str) -> str:
    return f"/{name}" if namespace == "/" else f"{namespace}/{name}"


def expand_name(name: str, node_name: str, namespace: str, what: str = "topic") -> str:
    """Fully qualified name of a topic or service as rcl expands it."""
    if not name:
        raise InvalidTopicNameException(f"empty {what} name")
    expanded = name.replace("{node}", node_name).replace("{ns}", namespace)
    expanded = expanded.replace("{namespace}", namespace)
    if expanded == "~":
        expanded = node_fqn(node_name, namespace)
    elif expanded.startswith("~/"):
        expanded = node_fqn(node_name, namespace) + expanded[1:]
    elif not expanded.startswith("/"):
        expanded = ("" if namespace == "/" else namespace) + "/" + expanded
    validate_full_name(expanded, what)
    return expanded


def validate_full_name(name: str, what: str = "topic") -> str:
    if not name.startswith("/") or (len(name) > 1 and name.endswith("/")):
        raise InvalidTopicNameException(
            f"invalid {what} name {name!r}: must be absolute without a trailing '/'"
        )
    if name == "/":
        raise InvalidTopicNameException(f"invalid {what} name '/'")
    for token in name[1:].split("/"):
        if not _TOKEN.match(token):
            raise InvalidTopicNameException(
                f"invalid {what} name {name!r}: token {token!r} must be letters, digits and '_' "
                "not starting with a digit"
            )
    return name


@dataclass(frozen=True)
class RemapRule:
    """`[node:]from:=to` from --ros-args -r."""

    source: str
    target: str
    node: str | None = None

    def applies_to(self, node_name: str) -> bool:
        return self.node is None or self.node == node_name


def remap_name(
    expanded: str, rules: list[RemapRule], node_name: str, namespace: str, what: str = "topic"
) -> str:
    """The first rule whose expanded source equals the expanded name wins (rcl's order)."""
    for rule in rules:
        if rule.source.startswith("__") or not rule.applies_to(node_name):
            continue
        if expand_name(rule.source, node_name, namespace, what) == expanded:
            return expand_name(rule.target, node_name, namespace, what)
    return expanded
