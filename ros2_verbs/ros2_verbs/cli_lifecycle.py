"""`pacts-ros lifecycle nodes|list|get|set`, as `ros2 lifecycle` prints them."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .cli_common import (
    CliError,
    add_spin_time,
    cli_node,
    node_full_name,
    node_names,
    settle,
    wait_for,
    wait_future,
)
from .interfaces import msg_type

GetState = msg_type("lifecycle_msgs/srv/GetState")
ChangeState = msg_type("lifecycle_msgs/srv/ChangeState")
GetAvailableTransitions = msg_type("lifecycle_msgs/srv/GetAvailableTransitions")
GET_STATE_TYPE = "lifecycle_msgs/srv/GetState"
CALL_TIMEOUT_S = 10.0


def register(verbs: Any) -> None:
    parser = verbs.add_parser("lifecycle", help="various lifecycle related sub-commands")
    commands = parser.add_subparsers(dest="command", required=True)
    nodes = commands.add_parser("nodes", help="output a list of nodes with lifecycle")
    nodes.add_argument("-a", "--all", action="store_true",
                       help="display all nodes even hidden ones")
    nodes.add_argument("-c", "--count-nodes", action="store_true",
                       help="only display the number of nodes discovered")
    add_spin_time(nodes)
    nodes.set_defaults(func=list_nodes)
    listing = commands.add_parser("list", help="output a list of available transitions")
    listing.add_argument("node_name", help="name of the ROS node")
    listing.add_argument("--include-hidden-nodes", action="store_true",
                         help="consider hidden nodes as well")
    listing.add_argument("-a", "--all", action="store_true",
                         help="display all existing transitions")
    add_spin_time(listing)
    listing.set_defaults(func=list_transitions)
    get = commands.add_parser("get", help="get lifecycle state for one or more nodes")
    get.add_argument("node_name", nargs="?", help="name of the ROS node")
    get.add_argument("--include-hidden-nodes", action="store_true",
                     help="consider hidden nodes as well")
    add_spin_time(get)
    get.set_defaults(func=get_state)
    change = commands.add_parser("set", help="trigger lifecycle state transition")
    change.add_argument("node_name", help="name of the ROS node")
    change.add_argument("transition", help="the lifecycle transition (label or id)")
    change.add_argument("--include-hidden-nodes", action="store_true",
                        help="consider hidden nodes as well")
    add_spin_time(change)
    change.set_defaults(func=set_state)


def _services(node: Any, name: str) -> list[tuple[str, list[str]]]:
    base, namespace = name.rsplit("/", 1)[1], name.rsplit("/", 1)[0] or "/"
    return node.get_service_names_and_types_by_node(base, namespace)


def _all_services(node: Any, include_hidden: bool, complete: bool = True) -> dict | None:
    """Each node's services; with `complete`, None while some node's are not yet discovered."""
    found = {name: _services(node, name) for name in node_names(node, include_hidden)}
    return found if all(found.values()) or not complete else None


def _current(node: Any, include_hidden: bool) -> list[str]:
    services = _all_services(node, include_hidden, complete=False)
    return [name for name, offered in services.items()
            if any(s == f"{name}/get_state" and GET_STATE_TYPE in t for s, t in offered)]


def lifecycle_nodes(node: Any, include_hidden: bool, spin_time: float,
                    wanted: str | None = None) -> list[str]:
    """Nodes that offer ~/get_state of type lifecycle_msgs/srv/GetState (ros2lifecycle's
    test), once discovery has shown every node's services (each node has some: its parameter
    services) or spin_time has passed."""
    if wanted is not None:  # a named node: wait for it rather than for a quiet graph
        return wait_for(lambda: wanted in _current(node, include_hidden) and
                        _current(node, include_hidden), spin_time) or []
    settle(node, spin_time)
    services = wait_for(lambda: _all_services(node, include_hidden), spin_time) or \
        _all_services(node, include_hidden, complete=False)
    return [name for name, offered in services.items()
            if any(s == f"{name}/get_state" and GET_STATE_TYPE in t for s, t in offered)]


def _find(node: Any, args: argparse.Namespace) -> str:
    name = node_full_name(args.node_name)
    if name not in lifecycle_nodes(node, args.include_hidden_nodes, args.spin_time, name):
        raise CliError("Node not found")
    return name


def _call(node: Any, srv: Any, service: str, request: Any) -> Any:
    client = node.create_client(srv, service)
    if not client.wait_for_service(timeout_sec=CALL_TIMEOUT_S):
        raise CliError(f"Exception while calling service of node: {service} is not available")
    return wait_future(node, client.call_async(request), CALL_TIMEOUT_S, service)


def list_nodes(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("lifecycle") as node:
        names = lifecycle_nodes(node, args.all, args.spin_time)
    if args.count_nodes:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0


def list_transitions(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("lifecycle") as node:
        name = _find(node, args)
        service = f"{name}/get_transition_graph" if args.all else \
            f"{name}/get_available_transitions"
        response = _call(node, GetAvailableTransitions, service,
                         GetAvailableTransitions.Request())
    for t in response.available_transitions:
        print(f"- {t.transition.label} [{t.transition.id}]\n\tStart: {t.start_state.label}\n"
              f"\tGoal: {t.goal_state.label}")
    return 0


def get_state(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("lifecycle") as node:
        wanted = node_full_name(args.node_name) if args.node_name else None
        names = lifecycle_nodes(node, args.include_hidden_nodes, args.spin_time, wanted)
        if wanted:
            if wanted not in names:
                raise CliError("Node not found")
            names = [wanted]
        states = {}
        for name in names:
            try:
                states[name] = _call(node, GetState, f"{name}/get_state",
                                     GetState.Request()).current_state
            except CliError as exc:
                print(f"Exception while calling service of node '{name}': {exc}",
                      file=sys.stderr)
                if args.node_name:
                    return 1
    for name in sorted(states):
        prefix = "" if args.node_name else f"{name}: "
        print(f"{prefix}{states[name].label} [{states[name].id}]")
    return 0


def set_state(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("lifecycle") as node:
        name = _find(node, args)
        available = _call(node, GetAvailableTransitions, f"{name}/get_available_transitions",
                          GetAvailableTransitions.Request()).available_transitions
        transitions = [t.transition for t in available]
        chosen = next((t for t in transitions if t.label == args.transition), None) or \
            next((t for t in transitions if str(t.id) == args.transition), None)
        if chosen is None:
            raise CliError("Unknown transition requested, available ones are:" + "".join(
                f"\n- {t.label} [{t.id}]" for t in transitions))
        # A transition runs the node's callback (a skill loads its model): allow it time.
        client = node.create_client(ChangeState, f"{name}/change_state")
        if not client.wait_for_service(timeout_sec=CALL_TIMEOUT_S):
            raise CliError(f"{name}/change_state is not available")
        result = wait_future(node, client.call_async(ChangeState.Request(transition=chosen)),
                             120.0, f"{name}/change_state")
    if result.success:
        print("Transitioning successful")
        return 0
    print("Transitioning failed", file=sys.stderr)
    return 1
