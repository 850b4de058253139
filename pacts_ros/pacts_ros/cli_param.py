"""`pacts-ros param get|set|list` through a node's rcl_interfaces parameter services."""

from __future__ import annotations

import argparse
from typing import Any

import yaml

from .cli_common import CliError, cli_node
from .dds.executors import SingleThreadedExecutor
from .dds.parameter import Parameter, parameter_value_to_string, to_parameter_value
from .dds.typesupport import registry


def register(verbs: Any) -> None:
    parser = verbs.add_parser("param", help="get and set node parameters")
    commands = parser.add_subparsers(dest="command", required=True)
    get = commands.add_parser("get", help="print a parameter")
    get.add_argument("node_name")
    get.add_argument("parameter_name")
    setter = commands.add_parser("set", help="set a parameter (value parsed as YAML)")
    setter.add_argument("node_name")
    setter.add_argument("parameter_name")
    setter.add_argument("value")
    listing = commands.add_parser("list", help="list the parameters of a node")
    listing.add_argument("node_name")
    for sub, func in ((get, get_param), (setter, set_param), (listing, list_params)):
        sub.add_argument("--wait", type=float, default=5.0,
                         help="seconds to wait for the node's parameter services")
        sub.set_defaults(func=func)


def _call(node_name: str, service: str, request_fields: dict[str, Any], wait: float) -> Any:
    fqn = node_name if node_name.startswith("/") else "/" + node_name
    srv = registry().service_class(f"rcl_interfaces/srv/{service}")
    with cli_node("param") as node:
        client = node.create_client(srv, f"{fqn}/{_snake(service)}")
        if not client.wait_for_service(timeout_sec=wait):
            raise CliError(f"node {fqn} not found (no {fqn}/{_snake(service)} service after "
                           f"{wait:g} s)")
        future = client.call_async(srv.Request(**request_fields))
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        executor.spin_until_future_complete(future, timeout_sec=10.0)
        if not future.done():
            raise CliError(f"node {fqn} did not answer {service}")
        return future.result()


def _snake(camel: str) -> str:
    return "".join(f"_{c.lower()}" if c.isupper() else c for c in camel).lstrip("_")


def get_param(args: argparse.Namespace, _extra: list[str]) -> int:
    response = _call(args.node_name, "GetParameters", {"names": [args.parameter_name]}, args.wait)
    value = response.values[0]
    print(parameter_value_to_string(value))
    return 0 if value.type != Parameter.Type.NOT_SET.value else 1


def set_param(args: argparse.Namespace, _extra: list[str]) -> int:
    try:
        value = yaml.safe_load(args.value)
        parameter = Parameter(args.parameter_name, value=value)
    except (yaml.YAMLError, TypeError, ValueError) as exc:
        raise CliError(f"cannot use {args.value!r} as a parameter value: {exc}") from None
    message = registry().message_class("rcl_interfaces/msg/Parameter")(
        name=parameter.name, value=to_parameter_value(parameter.value, parameter.type_))
    response = _call(args.node_name, "SetParameters", {"parameters": [message]}, args.wait)
    result = response.results[0]
    if result.successful:
        print("Set parameter successful")
        return 0
    print(f"Setting parameter failed: {result.reason}")
    return 1


def list_params(args: argparse.Namespace, _extra: list[str]) -> int:
    response = _call(args.node_name, "ListParameters", {}, args.wait)
    for name in response.result.names:
        print(f"  {name}")
    return 0
