"""`pacts-ros param list|get|set|describe|dump` through the rcl_interfaces parameter services
every rclpy node offers, printed as ros2 param prints them."""

from __future__ import annotations

import argparse
import sys
from typing import Any

import yaml
from rcl_interfaces.msg import Parameter, ParameterType
from rclpy.parameter import PARAMETER_SEPARATOR_STRING, get_parameter_value
from rclpy.parameter_client import AsyncParameterClient

from .cli_common import (
    CliError,
    add_spin_time,
    cli_node,
    node_full_name,
    node_names,
    settle,
    wait_future,
)

_LABELS = {
    ParameterType.PARAMETER_BOOL: ("Boolean value is:", "bool_value"),
    ParameterType.PARAMETER_INTEGER: ("Integer value is:", "integer_value"),
    ParameterType.PARAMETER_DOUBLE: ("Double value is:", "double_value"),
    ParameterType.PARAMETER_STRING: ("String value is:", "string_value"),
    ParameterType.PARAMETER_BYTE_ARRAY: ("Byte values are:", "byte_array_value"),
    ParameterType.PARAMETER_BOOL_ARRAY: ("Boolean values are:", "bool_array_value"),
    ParameterType.PARAMETER_INTEGER_ARRAY: ("Integer values are:", "integer_array_value"),
    ParameterType.PARAMETER_DOUBLE_ARRAY: ("Double values are:", "double_array_value"),
    ParameterType.PARAMETER_STRING_ARRAY: ("String values are:", "string_array_value"),
}
_TYPE_NAMES = {
    ParameterType.PARAMETER_NOT_SET: "not set",
    ParameterType.PARAMETER_BOOL: "boolean",
    ParameterType.PARAMETER_INTEGER: "integer",
    ParameterType.PARAMETER_DOUBLE: "double",
    ParameterType.PARAMETER_STRING: "string",
    ParameterType.PARAMETER_BYTE_ARRAY: "byte array",
    ParameterType.PARAMETER_BOOL_ARRAY: "boolean array",
    ParameterType.PARAMETER_INTEGER_ARRAY: "integer array",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "double array",
    ParameterType.PARAMETER_STRING_ARRAY: "string array",
}


def register(verbs: Any) -> None:
    parser = verbs.add_parser("param", help="get and set node parameters")
    commands = parser.add_subparsers(dest="command", required=True)

    listing = commands.add_parser("list", help="output a list of available parameters")
    listing.add_argument("node_name", nargs="?", help="name of the ROS node (default: all)")
    listing.add_argument("--param-prefixes", nargs="+", default=[],
                         help="only list parameters with the provided prefixes")
    listing.add_argument("--param-type", action="store_true",
                         help="print parameter types with parameter names")
    listing.add_argument("--include-hidden-nodes", action="store_true",
                         help="consider hidden nodes as well")
    add_spin_time(listing)
    listing.set_defaults(func=list_params)

    get = commands.add_parser("get", help="get a parameter")
    get.add_argument("node_name", help="name of the ROS node")
    get.add_argument("parameter_name", help="name of the parameter")
    get.add_argument("--hide-type", action="store_true", help="hide the type information")
    get.set_defaults(func=get_param)

    setter = commands.add_parser("set", help="set a parameter")
    setter.add_argument("node_name", help="name of the ROS node")
    setter.add_argument("parameter_name", help="name of the parameter")
    setter.add_argument("value", help="value of the parameter, in YAML (e.g. 0.5, true, [1, 2])")
    setter.set_defaults(func=set_param)

    describe = commands.add_parser("describe", help="show descriptive information about "
                                   "declared parameters")
    describe.add_argument("node_name", help="name of the ROS node")
    describe.add_argument("parameter_names", nargs="+", help="names of the parameters")
    describe.set_defaults(func=describe_params)

    dump = commands.add_parser("dump", help="show all of the parameters of a node in a YAML "
                               "file format")
    dump.add_argument("node_name", help="name of the ROS node")
    dump.set_defaults(func=dump_params)

    for sub in (get, setter, describe, dump):
        sub.add_argument("--timeout", type=float, default=5.0,
                         help="seconds to wait for the node's parameter services "
                              "(default %(default)s)")


def _client(node: Any, node_name: str, needed: str, wait: float) -> AsyncParameterClient:
    """A client of the node's parameter services once they are up; `needed` is the service
    the verb calls first, named when they are not."""
    client = AsyncParameterClient(node, node_name)
    if not client.wait_for_services(timeout_sec=wait):
        raise CliError(f"Node not found: {node_name} (no {node_name}/{needed} service within "
                       f"{wait:g} s)")
    return client


def _answer(node: Any, node_name: str, service: str, future: Any) -> Any:
    return wait_future(node, future, 10.0, f"{node_name}/{service}")


def parameter_value(value: Any) -> Any:
    """The Python value of an rcl_interfaces ParameterValue (arrays as lists, as ros2 dumps)."""
    if value.type == ParameterType.PARAMETER_NOT_SET:
        return None
    item = getattr(value, _LABELS[value.type][1])
    return list(item) if value.type >= ParameterType.PARAMETER_BYTE_ARRAY else item


def list_params(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("param") as node:
        settle(node, args.spin_time)
        nodes = node_names(node, include_hidden=args.include_hidden_nodes)
        if args.node_name:
            wanted = node_full_name(args.node_name)
            if wanted not in nodes:
                raise CliError(f"Node not found: {wanted}")
            nodes = [wanted]
        services = {n for n, _ in node.get_service_names_and_types()}
        for full in nodes:
            if f"{full}/list_parameters" not in services:
                continue
            client = _client(node, full, "list_parameters", 5.0)
            names = sorted(_answer(node, full, "list_parameters", client.list_parameters(
                list(args.param_prefixes))).result.names)
            types = {}
            if args.param_type and names:
                described = _answer(node, full, "describe_parameters",
                                    client.describe_parameters(names))
                types = {d.name: _TYPE_NAMES.get(d.type, str(d.type))
                         for d in described.descriptors}
            if not args.node_name:
                print(f"{full}:")
            for name in names:
                print(f"  {name} (type: {types[name]})" if args.param_type else f"  {name}")
    return 0


def get_param(args: argparse.Namespace, _extra: list[str]) -> int:
    full = node_full_name(args.node_name)
    with cli_node("param") as node:
        client = _client(node, full, "get_parameters", args.timeout)
        response = _answer(node, full, "get_parameters",
                           client.get_parameters([args.parameter_name]))
    if not response.values:
        raise CliError(f"Parameter not set: {args.parameter_name}")
    value = response.values[0]
    if value.type == ParameterType.PARAMETER_NOT_SET:
        print("Parameter not set.")
        return 0
    if value.type not in _LABELS:
        raise CliError(f"Unknown parameter type '{value.type}'")
    label, field = _LABELS[value.type]
    print(getattr(value, field) if args.hide_type else f"{label} {getattr(value, field)}")
    return 0


def set_param(args: argparse.Namespace, _extra: list[str]) -> int:
    full = node_full_name(args.node_name)
    parameter = Parameter(name=args.parameter_name, value=get_parameter_value(args.value))
    with cli_node("param") as node:
        client = _client(node, full, "set_parameters", args.timeout)
        response = _answer(node, full, "set_parameters", client.set_parameters([parameter]))
    result = response.results[0]
    if result.successful:
        print("Set parameter successful" + (f": {result.reason}" if result.reason else ""))
        return 0
    print("Setting parameter failed" + (f": {result.reason}" if result.reason else ""),
          file=sys.stderr)
    return 1


def describe_params(args: argparse.Namespace, _extra: list[str]) -> int:
    full = node_full_name(args.node_name)
    with cli_node("param") as node:
        client = _client(node, full, "describe_parameters", args.timeout)
        response = _answer(node, full, "describe_parameters",
                           client.describe_parameters(args.parameter_names))
    for descriptor in response.descriptors:
        print(f"Parameter name: {descriptor.name}")
        print(f"  Type: {_TYPE_NAMES.get(descriptor.type, descriptor.type)}")
        if descriptor.description:
            print(f"  Description: {descriptor.description}")
        print("  Constraints:")
        if descriptor.read_only:
            print("    Read only: true")
        if descriptor.dynamic_typing:
            print("    Dynamic typing: true")
        if descriptor.additional_constraints:
            print(f"    Additional constraints: {descriptor.additional_constraints}")
        for r in descriptor.integer_range:
            print(f"    Min value: {r.from_value}\n    Max value: {r.to_value}\n"
                  f"    Step: {r.step}")
        for r in descriptor.floating_point_range:
            print(f"    Min value: {r.from_value}\n    Max value: {r.to_value}\n"
                  f"    Step: {r.step}")
    return 0


def _insert(tree: dict[str, Any], name: str, value: Any) -> None:
    head, sep, rest = name.partition(PARAMETER_SEPARATOR_STRING)
    if sep:
        _insert(tree.setdefault(head, {}), rest, value)
    else:
        tree[name] = value


def dump_params(args: argparse.Namespace, _extra: list[str]) -> int:
    full = node_full_name(args.node_name)
    with cli_node("param") as node:
        client = _client(node, full, "list_parameters", args.timeout)
        names = sorted(_answer(node, full, "list_parameters",
                               client.list_parameters()).result.names)
        values = _answer(node, full, "get_parameters",
                         client.get_parameters(names)).values if names else []
    parameters: dict[str, Any] = {}
    for name, value in zip(names, values, strict=True):
        _insert(parameters, name, parameter_value(value))
    print(yaml.dump({full: {"ros__parameters": parameters}}, default_flow_style=False))
    return 0
