"""rclpy.parameter: typed parameter values, their rcl_interfaces messages, and YAML files."""

from __future__ import annotations

import fnmatch
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .typesupport import registry


class Parameter:
    """A named, typed value; rclpy's type rules (int and float are distinct types)."""

    class Type(Enum):
        NOT_SET = 0
        BOOL = 1
        INTEGER = 2
        DOUBLE = 3
        STRING = 4
        BYTE_ARRAY = 5
        BOOL_ARRAY = 6
        INTEGER_ARRAY = 7
        DOUBLE_ARRAY = 8
        STRING_ARRAY = 9

        @classmethod
        def from_parameter_value(cls, value: Any) -> Parameter.Type:
            if value is None:
                return cls.NOT_SET
            if isinstance(value, bool | np.bool_):
                return cls.BOOL
            if isinstance(value, int | np.integer):
                return cls.INTEGER
            if isinstance(value, float | np.floating):
                return cls.DOUBLE
            if isinstance(value, str):
                return cls.STRING
            if isinstance(value, bytes):
                return cls.BYTE_ARRAY
            if isinstance(value, list | tuple | np.ndarray):
                items = list(value)
                if all(isinstance(v, bool | np.bool_) for v in items) and items:
                    return cls.BOOL_ARRAY
                if all(isinstance(v, int | np.integer) and not isinstance(v, bool)
                       for v in items) and items:
                    return cls.INTEGER_ARRAY
                if all(isinstance(v, float | np.floating) for v in items) and items:
                    return cls.DOUBLE_ARRAY
                if all(isinstance(v, str) for v in items):
                    return cls.STRING_ARRAY  # an empty list reads as a string array, as in rcl
            raise TypeError(
                f"{value!r} is not a parameter value: use bool, int, float, str, bytes or a "
                "list of one of bool/int/float/str"
            )

        def check(self, value: Any) -> bool:
            try:
                return Parameter.Type.from_parameter_value(value) == self
            except TypeError:
                return False

    def __init__(self, name: str, type_: Parameter.Type | None = None, value: Any = None) -> None:
        if type_ is None:
            type_ = Parameter.Type.from_parameter_value(value)
        if not isinstance(type_, Parameter.Type):
            raise TypeError(f"type_ must be a Parameter.Type, got {type_!r}")
        if value is not None and not type_.check(value) and not (
            type_ == Parameter.Type.STRING_ARRAY and list(value) == []
        ):
            raise ValueError(f"parameter {name!r}: {value!r} is not of type {type_.name}")
        self._name = name
        self._type = type_
        self._value = _normalized(value)

    @property
    def name(self) -> str:
        return self._name

    @property
    def type_(self) -> Parameter.Type:
        return self._type

    @property
    def value(self) -> Any:
        return self._value

    def get_parameter_value(self) -> Any:
        return to_parameter_value(self._value, self._type)

    def to_parameter_msg(self) -> Any:
        cls = registry().message_class("rcl_interfaces/msg/Parameter")
        return cls(name=self._name, value=self.get_parameter_value())

    @classmethod
    def from_parameter_msg(cls, msg: Any) -> Parameter:
        return cls(msg.name, Parameter.Type(msg.value.type), from_parameter_value(msg.value))

    def __repr__(self) -> str:
        return f"Parameter(name={self._name!r}, type_={self._type.name}, value={self._value!r})"


def _normalized(value: Any) -> Any:
    """Plain Python values (numpy scalars and arrays become bool/int/float and lists)."""
    if isinstance(value, np.ndarray | tuple):
        return [_normalized(v) for v in value]
    if isinstance(value, list):
        return [_normalized(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


_VALUE_FIELDS = {
    Parameter.Type.BOOL: "bool_value",
    Parameter.Type.INTEGER: "integer_value",
    Parameter.Type.DOUBLE: "double_value",
    Parameter.Type.STRING: "string_value",
    Parameter.Type.BYTE_ARRAY: "byte_array_value",
    Parameter.Type.BOOL_ARRAY: "bool_array_value",
    Parameter.Type.INTEGER_ARRAY: "integer_array_value",
    Parameter.Type.DOUBLE_ARRAY: "double_array_value",
    Parameter.Type.STRING_ARRAY: "string_array_value",
}


def to_parameter_value(value: Any, type_: Parameter.Type | None = None) -> Any:
    """rcl_interfaces/msg/ParameterValue of a Python value."""
    type_ = type_ or Parameter.Type.from_parameter_value(value)
    msg = registry().message_class("rcl_interfaces/msg/ParameterValue")(type=type_.value)
    if type_ == Parameter.Type.BYTE_ARRAY:
        msg.byte_array_value = np.frombuffer(bytes(value), np.uint8)
    elif type_ != Parameter.Type.NOT_SET:
        setattr(msg, _VALUE_FIELDS[type_], value)
    return msg


def from_parameter_value(msg: Any) -> Any:
    """Python value of an rcl_interfaces/msg/ParameterValue."""
    type_ = Parameter.Type(msg.type)
    if type_ == Parameter.Type.NOT_SET:
        return None
    value = getattr(msg, _VALUE_FIELDS[type_])
    if type_ == Parameter.Type.BYTE_ARRAY:
        return bytes(np.asarray(value, np.uint8))
    return _normalized(value)


def parameter_value_to_string(msg: Any) -> str:
    """How `ros2 param get` prints a value."""
    type_ = Parameter.Type(msg.type)
    labels = {
        Parameter.Type.BOOL: "Boolean value is",
        Parameter.Type.INTEGER: "Integer value is",
        Parameter.Type.DOUBLE: "Double value is",
        Parameter.Type.STRING: "String value is",
        Parameter.Type.BYTE_ARRAY: "Byte values are",
        Parameter.Type.BOOL_ARRAY: "Boolean values are",
        Parameter.Type.INTEGER_ARRAY: "Integer values are",
        Parameter.Type.DOUBLE_ARRAY: "Double values are",
        Parameter.Type.STRING_ARRAY: "String values are",
    }
    if type_ == Parameter.Type.NOT_SET:
        return "Parameter not set."
    return f"{labels[type_]}: {from_parameter_value(msg)}"


class ParameterFileError(ValueError):
    """A parameter YAML file that does not follow the ROS 2 layout."""


def load_parameter_file(path: Path) -> list[tuple[str, dict[str, Any]]]:
    """[(node name pattern, {dotted name: value})] from a `node: {ros__parameters: ...}` file."""
    try:
        document = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as exc:
        raise ParameterFileError(f"{path}: not valid YAML ({exc})") from exc
    if document is None:
        return []
    if not isinstance(document, dict):
        raise ParameterFileError(f"{path}: the top level must map node names to parameters")
    entries: list[tuple[str, dict[str, Any]]] = []
    _collect_nodes(document, [], entries, path)
    return entries


def _collect_nodes(
    mapping: dict[str, Any], prefix: list[str], out: list[tuple[str, dict[str, Any]]], path: Path
) -> None:
    for key, value in mapping.items():
        key = str(key).strip("/")
        if key == "ros__parameters":
            if not prefix:
                raise ParameterFileError(f"{path}: 'ros__parameters' needs a node name above it")
            if not isinstance(value, dict):
                raise ParameterFileError(f"{path}: 'ros__parameters' must be a mapping")
            out.append(("/" + "/".join(prefix), _flatten(value, "", path)))
        elif isinstance(value, dict):
            _collect_nodes(value, prefix + [p for p in key.split("/") if p], out, path)
        else:
            raise ParameterFileError(
                f"{path}: {'/'.join(prefix + [key])!r} is not under a 'ros__parameters' key"
            )


def _flatten(mapping: dict[str, Any], prefix: str, path: Path) -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, name + ".", path))
        else:
            try:
                Parameter.Type.from_parameter_value(value)
            except TypeError as exc:
                raise ParameterFileError(f"{path}: parameter {name!r}: {exc}") from exc
            flat[name] = value
    return flat


def node_pattern_matches(pattern: str, fqn: str) -> bool:
    """rcl's rule: a `**` token stands for any number of name tokens, `*` within a token for
    any characters of that token."""
    return _tokens_match(pattern.strip("/").split("/"), fqn.strip("/").split("/"))


def _tokens_match(pattern: list[str], name: list[str]) -> bool:
    if not pattern:
        return not name
    if pattern[0] == "**":
        return any(_tokens_match(pattern[1:], name[i:]) for i in range(len(name) + 1))
    return bool(name) and fnmatch.fnmatchcase(name[0], pattern[0]) and _tokens_match(
        pattern[1:], name[1:]
    )
