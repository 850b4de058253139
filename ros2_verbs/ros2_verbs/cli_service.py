"""`pacts-ros service list|type|call`, with ros2 service's arguments and output."""

from __future__ import annotations

import argparse
import time
from typing import Any

from .cli_common import (
    CliError,
    add_spin_time,
    cli_node,
    full_name,
    interface_name,
    is_hidden,
    load_interface,
    parse_yaml_values,
    print_names_and_types,
    set_message_fields,
    settle,
    spin_until,
    stamp_now,
    wait_for,
    wait_future,
)


def register(verbs: Any) -> None:
    parser = verbs.add_parser("service", help="inspect and call services")
    commands = parser.add_subparsers(dest="command", required=True)

    listing = commands.add_parser("list", help="output a list of available services")
    listing.add_argument("-t", "--show-types", action="store_true",
                         help="additionally show the service type")
    listing.add_argument("-c", "--count-services", action="store_true",
                         help="only display the number of services discovered")
    listing.add_argument("--include-hidden-services", action="store_true")
    add_spin_time(listing)
    listing.set_defaults(func=list_services)

    kind = commands.add_parser("type", help="output a service's type")
    kind.add_argument("service_name", help="name of the ROS service to get type (e.g. '/talker"
                      "/list_parameters')")
    add_spin_time(kind)
    kind.set_defaults(func=service_type)

    call = commands.add_parser("call", help="call a service")
    call.add_argument("service_name", help="name of the ROS service to call to (e.g. "
                      "'/add_two_ints')")
    call.add_argument("service_type", help="type of the ROS service (e.g. "
                      "'std_srvs/srv/Empty')")
    call.add_argument("values", nargs="?", default="{}",
                      help="values to fill the service request with in YAML format (e.g. "
                           "'{a: 1, b: 2}'), otherwise the service request is made with "
                           "default values")
    call.add_argument("-r", "--rate", metavar="N", type=float,
                      help="repeat the call at a specific rate in Hz")
    call.add_argument("--wait", type=float, default=5.0,
                      help="seconds to wait for the service to appear (default %(default)s)")
    call.add_argument("--timeout", type=float, default=10.0,
                      help="seconds to wait for each response (default %(default)s)")
    call.set_defaults(func=call_service)


def list_services(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("service") as node:
        settle(node, args.spin_time)
        found = sorted((n, t) for n, t in node.get_service_names_and_types()
                       if args.include_hidden_services or not is_hidden(n))
    return print_names_and_types(found, args.show_types, args.count_services)


def _types_of(node: Any, service: str) -> list[str]:
    return next((t for n, t in node.get_service_names_and_types() if n == service), [])


def _server_types(node: Any, service: str) -> list[str]:
    """Types the servers of a service offer (the graph's service list has clients' too)."""
    found: set[str] = set()
    for node_name, namespace in node.get_node_names_and_namespaces():
        try:
            served = node.get_service_names_and_types_by_node(node_name, namespace)
        except Exception:  # the node left meanwhile (rclpy's NodeNameNonExistentError)
            continue
        found.update(t for n, types in served if n == service for t in types)
    return sorted(found)


def service_type(args: argparse.Namespace, _extra: list[str]) -> int:
    name = full_name(args.service_name, "service")
    with cli_node("service") as node:
        types = wait_for(lambda: _types_of(node, name), args.spin_time)
    if not types:
        raise CliError(f"unknown service {name!r} (waited {args.spin_time:g} s)")
    for kind in types:
        print(kind)
    return 0


def call_service(args: argparse.Namespace, _extra: list[str]) -> int:
    name = full_name(args.service_name, "service")
    if args.rate is not None and args.rate <= 0:
        raise CliError("--rate must be positive")
    srv = load_interface(args.service_type, "srv")
    request = srv.Request()
    stampers = set_message_fields(request, parse_yaml_values(args.values, "the passed value"))
    with cli_node("service_call") as node:
        client = node.create_client(srv, name)
        if not client.service_is_ready():
            print("waiting for service to become available...", flush=True)

            def other_type() -> bool:
                offered = _server_types(node, name)
                return bool(offered) and interface_name(srv) not in offered

            wait_for(lambda: client.service_is_ready() or other_type(), args.wait)
            if other_type():
                raise CliError(f"service {name} has type {', '.join(_server_types(node, name))}, "
                               f"not {interface_name(srv)}")
            if not client.service_is_ready():
                raise CliError(f"service {name} of type {interface_name(srv)} is not "
                               f"available (waited {args.wait:g} s)")
        while True:
            stamp_now(stampers)
            print(f"requester: making request: {request!r}\n", flush=True)
            started = time.monotonic()
            response = wait_future(node, client.call_async(request), args.timeout,
                                   f"the call of {name}")
            print(f"response:\n{response!r}\n", flush=True)
            if args.rate is None:
                return 0
            next_call = started + 1.0 / args.rate
            spin_until(node, lambda t=next_call: time.monotonic() >= t, None)
