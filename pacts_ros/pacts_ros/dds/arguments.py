"""The `--ros-args ... [--]` part of a command line, parsed as rcl parses it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .names import RemapRule

ROS_ARGS_FLAG = "--ros-args"
ROS_ARGS_END = "--"
_IGNORED_FLAGS = {
    "--enable-rosout-logs", "--disable-rosout-logs", "--enable-stdout-logs",
    "--disable-stdout-logs", "--enable-external-lib-logs", "--disable-external-lib-logs",
}
_IGNORED_WITH_VALUE = {"--log-file-name", "--log-config-file", "-e", "--enclave"}


class RosArgumentError(ValueError):
    """A malformed --ros-args section."""


@dataclass(frozen=True)
class ParameterOverride:
    """`-p [node:]name:=value`; the value already parsed as YAML."""

    name: str
    value: Any
    node: str | None = None


@dataclass
class RosArguments:
    """Everything a --ros-args section can say that this layer acts on, in command-line order."""

    parameter_sources: list[ParameterOverride | Path] = field(default_factory=list)
    remap_rules: list[RemapRule] = field(default_factory=list)
    log_levels: list[tuple[str, str]] = field(default_factory=list)  # (logger or '', level)

    def node_name_override(self, node_name: str) -> str | None:
        return self._special("__node", node_name) or self._special("__name", node_name)

    def namespace_override(self, node_name: str) -> str | None:
        return self._special("__ns", node_name)

    def _special(self, key: str, node_name: str) -> str | None:
        found = None
        for rule in self.remap_rules:
            if rule.source == key and rule.applies_to(node_name):
                found = rule.target
        return found

    def extend(self, other: RosArguments) -> RosArguments:
        return RosArguments(
            self.parameter_sources + other.parameter_sources,
            self.remap_rules + other.remap_rules,
            self.log_levels + other.log_levels,
        )


def split_ros_args(argv: list[str]) -> tuple[list[str], list[str]]:
    """(non-ROS arguments, ROS arguments without the --ros-args/-- markers)."""
    plain, ros = [], []
    inside = False
    for arg in argv:
        if arg == ROS_ARGS_FLAG:
            inside = True
        elif inside and arg == ROS_ARGS_END:
            inside = False
        elif inside:
            ros.append(arg)
        else:
            plain.append(arg)
    return plain, ros


def remove_ros_args(args: list[str]) -> list[str]:
    """rclpy.utilities.remove_ros_args."""
    return split_ros_args(list(args))[0]


def parse_ros_args(argv: list[str] | None) -> RosArguments:
    """Parse every --ros-args section of argv (argv[0] included or not, it is skipped)."""
    _, tokens = split_ros_args(list(argv or []))
    parsed = RosArguments()
    index = 0
    while index < len(tokens):
        flag = tokens[index]
        if flag in _IGNORED_FLAGS:
            index += 1
            continue
        if index + 1 >= len(tokens):
            raise RosArgumentError(f"--ros-args: {flag!r} needs a value")
        value = tokens[index + 1]
        index += 2
        if flag in ("-p", "--param"):
            parsed.parameter_sources.append(_parse_param(value))
        elif flag == "--params-file":
            path = Path(value)
            if not path.is_file():
                raise RosArgumentError(f"--params-file {value!r}: no such file")
            parsed.parameter_sources.append(path)
        elif flag in ("-r", "--remap"):
            parsed.remap_rules.append(_parse_remap(value))
        elif flag == "--log-level":
            logger, _, level = value.rpartition(":=")
            parsed.log_levels.append((logger, level))
        elif flag in _IGNORED_WITH_VALUE:
            continue
        else:
            raise RosArgumentError(f"--ros-args: unknown argument {flag!r}")
    return parsed


def _split_rule(text: str, what: str) -> tuple[str | None, str, str]:
    if ":=" not in text:
        raise RosArgumentError(f"{what} {text!r} must look like [node:]name:=value")
    left, _, right = text.partition(":=")
    node, sep, name = left.rpartition(":")
    if not name:
        raise RosArgumentError(f"{what} {text!r} has an empty name")
    return (node if sep else None), name, right


def _parse_param(text: str) -> ParameterOverride:
    node, name, raw = _split_rule(text, "-p")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError as exc:
        raise RosArgumentError(f"-p {text!r}: value is not valid YAML ({exc})") from exc
    return ParameterOverride(name=name, value=value, node=node)


def _parse_remap(text: str) -> RemapRule:
    node, source, target = _split_rule(text, "-r")
    if not target:
        raise RosArgumentError(f"-r {text!r} has an empty target")
    return RemapRule(source=source, target=target, node=node)
