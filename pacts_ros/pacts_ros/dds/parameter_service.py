"""The six parameter services every rclpy node offers (what `ros2 param` talks to)."""

from __future__ import annotations

from typing import Any

from .exceptions import ParameterException
from .parameter import Parameter, to_parameter_value
from .parameter_store import set_parameters_result
from .qos import qos_profile_parameters
from .typesupport import registry


class ParameterService:
    def __init__(self, node: Any) -> None:
        self._node = node
        types = registry()
        for short, callback in (
            ("describe_parameters", self._describe),
            ("get_parameters", self._get),
            ("get_parameter_types", self._get_types),
            ("list_parameters", self._list),
            ("set_parameters", self._set),
            ("set_parameters_atomically", self._set_atomically),
        ):
            srv = types.service_class("rcl_interfaces/srv/" + _camel(short))
            node.create_service(srv, f"~/{short}", callback, qos_profile=qos_profile_parameters)

    def _get(self, request: Any, response: Any) -> Any:
        values = []
        for name in request.names:
            try:
                parameter = self._node.get_parameter(name)
            except ParameterException:
                parameter = Parameter(name, Parameter.Type.NOT_SET)
            values.append(to_parameter_value(parameter.value, parameter.type_))
        response.values = values
        return response

    def _get_types(self, request: Any, response: Any) -> Any:
        types = []
        for name in request.names:
            found = self._node.has_parameter(name)
            types.append(self._node.get_parameter(name).type_.value if found else 0)
        response.types = types
        return response

    def _describe(self, request: Any, response: Any) -> Any:
        descriptors = []
        for name in request.names:
            if self._node.has_parameter(name):
                descriptors.append(self._node.describe_parameter(name))
        response.descriptors = descriptors
        return response

    def _list(self, request: Any, response: Any) -> Any:
        response.result = self._node.list_parameters(list(request.prefixes), int(request.depth))
        return response

    def _set(self, request: Any, response: Any) -> Any:
        response.results = [self._apply([p]) for p in request.parameters]
        return response

    def _set_atomically(self, request: Any, response: Any) -> Any:
        response.result = self._apply(list(request.parameters))
        return response

    def _apply(self, messages: list[Any]) -> Any:
        try:
            parameters = [Parameter.from_parameter_msg(m) for m in messages]
            return self._node.set_parameters_atomically(parameters)
        except (ParameterException, ValueError) as exc:
            return set_parameters_result(False, str(exc))


def _camel(snake: str) -> str:
    return "".join(part.capitalize() for part in snake.split("_"))
