"""`pacts-ros node list`: nodes from every participant's ros_discovery_info."""

from __future__ import annotations

import argparse
from typing import Any

from .cli_common import cli_node
from .dds.graph import settle
from .dds.names import node_fqn


def register(verbs: Any) -> None:
    parser = verbs.add_parser("node", help="inspect nodes")
    commands = parser.add_subparsers(dest="command", required=True)
    listing = commands.add_parser("list", help="list running nodes")
    listing.add_argument("-a", "--all", action="store_true", help="include hidden nodes")
    listing.add_argument("--spin-time", type=float, default=2.0,
                         help="longest wait for discovery to settle, in seconds")
    listing.set_defaults(func=list_nodes)


def list_nodes(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("node") as node:
        settle(node.context.graph, args.spin_time)
        names = sorted({node_fqn(n.name, n.namespace) for n in node.context.graph.nodes()})
    for name in names:
        if args.all or not name.rsplit("/", 1)[-1].startswith("_"):
            print(name)
    return 0
