"""`pacts-ros node list|info`, as `ros2 node` prints them."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from rclpy.action.graph import (
    get_action_client_names_and_types_by_node,
    get_action_server_names_and_types_by_node,
)

from .cli_common import (
    CliError,
    add_spin_time,
    cli_node,
    is_hidden,
    node_full_name,
    node_names,
    settle,
    wait_for,
)


def register(verbs: Any) -> None:
    parser = verbs.add_parser("node", help="inspect nodes")
    commands = parser.add_subparsers(dest="command", required=True)
    listing = commands.add_parser("list", help="output a list of available nodes")
    listing.add_argument("-a", "--all", action="store_true", help="display all nodes even "
                         "hidden ones")
    listing.add_argument("-c", "--count-nodes", action="store_true",
                         help="only display the number of nodes discovered")
    add_spin_time(listing)
    listing.set_defaults(func=list_nodes)
    info = commands.add_parser("info", help="output information about a node")
    info.add_argument("node_name", help="fully qualified node name to request information")
    info.add_argument("--include-hidden", action="store_true",
                      help="display hidden topics, services, and actions as well")
    add_spin_time(info)
    info.set_defaults(func=node_info)


def list_nodes(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("node") as node:
        settle(node, args.spin_time)
        names = node_names(node, include_hidden=args.all)
    if args.count_nodes:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0


def _split(full: str) -> tuple[str, str]:
    namespace, name = full.rsplit("/", 1)
    return name, namespace or "/"


def node_info(args: argparse.Namespace, _extra: list[str]) -> int:
    full = node_full_name(args.node_name)
    name, namespace = _split(full)
    with cli_node("node") as node:
        if not wait_for(lambda: full in node_names(node, include_hidden=True), args.spin_time):
            raise CliError(f"Unable to find node '{args.node_name}'")
        settle(node, args.spin_time)  # its endpoints come with it; a moment for stragglers
        count = sum(1 for n, ns in node.get_node_names_and_namespaces()
                    if (n, ns) == (name, namespace))
        if count > 1:
            print(f"There are {count} nodes in the graph with the exact name \"{full}\". You "
                  "are seeing information about only one of them.", file=sys.stderr)
        sections = (
            ("Subscribers", node.get_subscriber_names_and_types_by_node(name, namespace)),
            ("Publishers", node.get_publisher_names_and_types_by_node(name, namespace)),
            ("Service Servers", node.get_service_names_and_types_by_node(name, namespace)),
            ("Service Clients", node.get_client_names_and_types_by_node(name, namespace)),
            ("Action Servers", get_action_server_names_and_types_by_node(node, name, namespace)),
            ("Action Clients", get_action_client_names_and_types_by_node(node, name, namespace)),
        )
    print(full)
    for title, names_and_types in sections:
        print(f"  {title}:")
        shown = [(n, t) for n, t in names_and_types if args.include_hidden or not is_hidden(n)]
        # ros2 prints the entries joined by newlines: an empty section leaves an empty line.
        print(*[f"    {n}: {', '.join(t)}" for n, t in shown], sep="\n")
    return 0
