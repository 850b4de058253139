"""A node's declared parameters, with rclpy Jazzy's rules: static typing unless the descriptor
allows dynamic typing, read-only parameters, and on-set / post-set callbacks."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from .exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterAlreadyDeclaredException,
    ParameterNotDeclaredException,
)
from .parameter import Parameter
from .typesupport import registry


def _descriptor_class() -> Any:
    return registry().message_class("rcl_interfaces/msg/ParameterDescriptor")


def set_parameters_result(successful: bool, reason: str = "") -> Any:
    cls = registry().message_class("rcl_interfaces/msg/SetParametersResult")
    return cls(successful=successful, reason=reason)


class ParameterStore:
    def __init__(self, node: Any, overrides: dict[str, Any], *, allow_undeclared: bool) -> None:
        self._node = node
        self._overrides = overrides
        self._allow_undeclared = allow_undeclared
        self._lock = threading.RLock()
        self._values: dict[str, Parameter] = {}
        self._descriptors: dict[str, Any] = {}
        self.on_set: list[Callable[[list[Parameter]], Any]] = []
        self.post_set: list[Callable[[list[Parameter]], None]] = []

    @property
    def overrides(self) -> dict[str, Any]:
        return dict(self._overrides)

    def declare(self, name: str, value: Any, descriptor: Any, ignore_override: bool) -> Parameter:
        if not name:
            raise ValueError("a parameter needs a name")
        with self._lock:
            if name in self._values:
                raise ParameterAlreadyDeclaredException(name)
            descriptor = descriptor if descriptor is not None else _descriptor_class()()
            if isinstance(value, Parameter.Type):
                declared_type, value = value, None
            else:
                declared_type = Parameter.Type.from_parameter_value(value)
            if not ignore_override and name in self._overrides:
                override = self._overrides[name]
                override_type = Parameter.Type.from_parameter_value(override)
                if (declared_type not in (Parameter.Type.NOT_SET, override_type)
                        and not descriptor.dynamic_typing):
                    raise InvalidParameterTypeException(
                        name, override, declared_type.name, override_type.name
                    )
                value = override
            parameter = Parameter(name, value=value)
            descriptor.name = name
            descriptor.type = (
                declared_type if declared_type != Parameter.Type.NOT_SET else parameter.type_
            ).value
            result = self._run_on_set([parameter])
            if not result.successful:
                raise InvalidParameterValueException(name, value, result.reason)
            self._values[name] = parameter
            self._descriptors[name] = descriptor
        self._run_post_set([parameter])
        return parameter

    def undeclare(self, name: str) -> None:
        with self._lock:
            if name not in self._values:
                raise ParameterNotDeclaredException(name)
            if self._descriptors[name].read_only:
                raise InvalidParameterValueException(name, None, "it is read-only")
            del self._values[name]
            del self._descriptors[name]

    def has(self, name: str) -> bool:
        return name in self._values

    def get(self, name: str) -> Parameter:
        parameter = self._values.get(name)
        if parameter is not None:
            return parameter
        if self._allow_undeclared:
            return Parameter(name, Parameter.Type.NOT_SET)
        raise ParameterNotDeclaredException(name)

    def by_prefix(self, prefix: str) -> dict[str, Parameter]:
        start = f"{prefix}." if prefix else ""
        return {name[len(start):]: p for name, p in self._values.items() if name.startswith(start)}

    def descriptor(self, name: str) -> Any:
        if name not in self._descriptors:
            raise ParameterNotDeclaredException(name)
        return self._descriptors[name]

    def set_atomically(self, parameters: list[Parameter]) -> Any:
        with self._lock:
            for parameter in parameters:
                reason = self._rejection(parameter)
                if reason:
                    return set_parameters_result(False, reason)
            result = self._run_on_set(parameters)
            if not result.successful:
                return result
            for parameter in parameters:
                self._values[parameter.name] = parameter
                if parameter.name not in self._descriptors:
                    self._descriptors[parameter.name] = _descriptor_class()(
                        name=parameter.name, type=parameter.type_.value
                    )
        self._run_post_set(parameters)
        return set_parameters_result(True)

    def _rejection(self, parameter: Parameter) -> str:
        name = parameter.name
        if name not in self._values:
            if self._allow_undeclared:
                return ""
            raise ParameterNotDeclaredException(name)
        descriptor = self._descriptors[name]
        if descriptor.read_only:
            return f"Trying to set a read-only parameter: {name}."
        declared = Parameter.Type(descriptor.type)
        if (not descriptor.dynamic_typing and declared != Parameter.Type.NOT_SET
                and parameter.type_ != declared):
            return (f"Wrong parameter type, parameter {{{name}}} is of type {{{declared.name}}}, "
                    f"setting it to {{{parameter.type_.name}}} is not allowed.")
        return ""

    def list(self, prefixes: list[str], depth: int) -> Any:
        names, groups = [], set()
        for name in sorted(self._values):
            if prefixes:
                owners = [p for p in prefixes if name == p or name.startswith(p + ".")]
                if not owners:
                    continue
                relative = name[len(max(owners, key=len)) + 1:]
            else:
                relative = name
            if depth and relative.count(".") >= depth:
                continue
            names.append(name)
            if "." in name:
                groups.add(name.rsplit(".", 1)[0])
        cls = registry().message_class("rcl_interfaces/msg/ListParametersResult")
        return cls(names=names, prefixes=sorted(groups))

    def _run_on_set(self, parameters: list[Parameter]) -> Any:
        for callback in self.on_set:
            result = callback(list(parameters))
            if result is None or not getattr(result, "successful", False):
                return result if result is not None else set_parameters_result(
                    False, "an on-set-parameters callback returned nothing"
                )
        return set_parameters_result(True)

    def _run_post_set(self, parameters: list[Parameter]) -> None:
        for callback in self.post_set:
            callback(list(parameters))
