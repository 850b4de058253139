"""`pacts-ros service list|call`."""

from __future__ import annotations

import argparse
import time
from typing import Any

from .cli_common import (
    CliError,
    cli_node,
    fill_message,
    load_message_class,
    parse_yaml_argument,
)
from .dds.executors import SingleThreadedExecutor
from .dds.graph import settle
from .dds.names import validate_full_name


def register(verbs: Any) -> None:
    parser = verbs.add_parser("service", help="inspect and call services")
    commands = parser.add_subparsers(dest="command", required=True)

    listing = commands.add_parser("list", help="list services")
    listing.add_argument("-t", "--show-types", action="store_true")
    listing.add_argument("--spin-time", type=float, default=2.0)
    listing.set_defaults(func=list_services)

    call = commands.add_parser("call", help="call a service once")
    call.add_argument("service_name")
    call.add_argument("service_type", help="e.g. std_srvs/srv/Trigger")
    call.add_argument("values", nargs="?", default="", help="YAML mapping of request fields")
    call.add_argument("--wait", type=float, default=5.0,
                      help="seconds to wait for the service to appear")
    call.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for a reply")
    call.set_defaults(func=call_service)


def list_services(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("service") as node:
        settle(node.context.graph, args.spin_time)
        found = node.context.graph.service_names_and_types()
    for name in sorted(found):
        print(f"{name} [{', '.join(sorted(found[name]))}]" if args.show_types else name)
    return 0


def call_service(args: argparse.Namespace, _extra: list[str]) -> int:
    name = args.service_name if args.service_name.startswith("/") else "/" + args.service_name
    try:
        validate_full_name(name, "service")
    except ValueError as exc:
        raise CliError(str(exc)) from None
    srv = load_message_class(args.service_type, "srv")
    request = fill_message(srv.Request(), parse_yaml_argument(args.values, "the request"))
    with cli_node("service_call") as node:
        client = node.create_client(srv, name)
        print("waiting for service to become available...", flush=True)
        if not client.wait_for_service(timeout_sec=args.wait):
            offered = node.context.graph.service_names_and_types().get(name)
            if offered and srv.__srvtype__ not in offered:
                raise CliError(f"service {name} has type {', '.join(sorted(offered))}, "
                               f"not {srv.__srvtype__}")
            raise CliError(f"service {name} of type {srv.__srvtype__} is not available "
                           f"(waited {args.wait:g} s)")
        print(f"requester: making request: {request!r}\n", flush=True)
        future = client.call_async(request)
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        started = time.monotonic()
        executor.spin_until_future_complete(future, timeout_sec=args.timeout)
        if not future.done():
            raise CliError(f"no reply from {name} within {args.timeout:g} s")
        print(f"response:\n{future.result()!r}\n", flush=True)
        node.get_logger().debug(f"round trip {time.monotonic() - started:.4f} s")
    return 0
