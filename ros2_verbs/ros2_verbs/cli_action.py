"""`pacts-ros action list|info|send_goal`, with ros2 action's arguments and output; a goal runs
through rclpy.action.ActionClient, and Ctrl-C cancels it before exiting."""

from __future__ import annotations

import argparse
import time
import uuid
from typing import Any

from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from rclpy.action.graph import (
    get_action_client_names_and_types_by_node,
    get_action_names_and_types,
    get_action_server_names_and_types_by_node,
)
from rclpy.qos import QoSProfile
from unique_identifier_msgs.msg import UUID

from .cli_common import (
    CliError,
    add_spin_time,
    cli_node,
    full_name,
    load_interface,
    message_to_yaml,
    parse_yaml_values,
    print_names_and_types,
    set_message_fields,
    settle,
    spin_until,
    stamp_now,
    wait_future,
)

STATUS_NAMES = {
    GoalStatus.STATUS_UNKNOWN: "UNKNOWN",
    GoalStatus.STATUS_ACCEPTED: "ACCEPTED",
    GoalStatus.STATUS_EXECUTING: "EXECUTING",
    GoalStatus.STATUS_CANCELING: "CANCELING",
    GoalStatus.STATUS_SUCCEEDED: "SUCCEEDED",
    GoalStatus.STATUS_CANCELED: "CANCELED",
    GoalStatus.STATUS_ABORTED: "ABORTED",
}


def register(verbs: Any) -> None:
    parser = verbs.add_parser("action", help="inspect actions and send goals")
    commands = parser.add_subparsers(dest="command", required=True)

    listing = commands.add_parser("list", help="output a list of action names")
    listing.add_argument("-t", "--show-types", action="store_true",
                         help="additionally show the action type")
    listing.add_argument("-c", "--count-actions", action="store_true",
                         help="only display the number of actions discovered")
    add_spin_time(listing)
    listing.set_defaults(func=list_actions)

    info = commands.add_parser("info", help="print information about an action")
    info.add_argument("action_name", help="name of the ROS action to get info (e.g. "
                      "'/fibonacci')")
    info.add_argument("-t", "--show-types", action="store_true",
                      help="additionally show the action type")
    info.add_argument("-c", "--count", action="store_true",
                      help="only display the number of action clients and action servers")
    add_spin_time(info)
    info.set_defaults(func=action_info)

    send = commands.add_parser("send_goal", help="send an action goal")
    send.add_argument("action_name", help="name of the ROS action (e.g. '/fibonacci')")
    send.add_argument("action_type", help="type of the ROS action (e.g. "
                      "'example_interfaces/action/Fibonacci')")
    send.add_argument("goal", nargs="?", default="{}",
                      help="goal request values in YAML format (e.g. '{order: 10}')")
    send.add_argument("-f", "--feedback", action="store_true", help="echo feedback messages "
                      "for the goal")
    send.add_argument("--wait", type=float, default=5.0,
                      help="seconds to wait for an action server (default %(default)s)")
    send.add_argument("--timeout", type=float, default=None,
                      help="seconds to wait for the result (default: as long as it takes)")
    send.set_defaults(func=send_goal)


def list_actions(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("action") as node:
        settle(node, args.spin_time)
        found = sorted(get_action_names_and_types(node))
    return print_names_and_types(found, args.show_types, args.count_actions)


def action_info(args: argparse.Namespace, _extra: list[str]) -> int:
    name = full_name(args.action_name, "action")
    with cli_node("action") as node:
        settle(node, args.spin_time)
        clients, servers = [], []
        for node_name, namespace in node.get_node_names_and_namespaces():
            full = namespace.rstrip("/") + "/" + node_name
            for found, types in get_action_client_names_and_types_by_node(
                    node, node_name, namespace):
                if found == name:
                    clients.append((full, types))
            for found, types in get_action_server_names_and_types_by_node(
                    node, node_name, namespace):
                if found == name:
                    servers.append((full, types))
    print(f"Action: {name}")
    for title, endpoints in (("Action clients", clients), ("Action servers", servers)):
        print(f"{title}: {len(endpoints)}")
        if not args.count:
            for full, types in sorted(endpoints):
                print(f"    {full} [{', '.join(types)}]" if args.show_types else f"    {full}")
    return 0


def send_goal(args: argparse.Namespace, _extra: list[str]) -> int:
    name = full_name(args.action_name, "action")
    action = load_interface(args.action_type, "action")
    goal = action.Goal()
    stampers = set_message_fields(goal, parse_yaml_values(args.goal, "the goal"))
    with cli_node("send_goal") as node:
        client = ActionClient(node, action, name)
        goal_id = UUID(uuid=list(uuid.uuid4().bytes))
        heard = [time.monotonic()]  # when feedback last came in

        def print_feedback(message: Any) -> None:
            if bytes(message.goal_id.uuid) == bytes(goal_id.uuid):
                heard[0] = time.monotonic()
                print(f"Feedback:\n    {message_to_yaml(message.feedback)}", flush=True)

        # rclpy drops a goal's feedback callback once its result is in, so feedback sent just
        # before the result (which may arrive after it) would be lost: read the topic directly.
        reader = (node.create_subscription(action.Impl.FeedbackMessage,
                                           f"{name}/_action/feedback", print_feedback,
                                           QoSProfile(depth=100))
                  if args.feedback else None)
        handle = None
        try:
            print("Waiting for an action server to become available...", flush=True)
            if not spin_until(node, client.server_is_ready, args.wait):
                raise CliError(f"no action server for {name} of type {args.action_type} "
                               f"(waited {args.wait:g} s)")
            stamp_now(stampers)
            print(f"Sending goal:\n     {message_to_yaml(goal)}", flush=True)
            handle = wait_future(node, client.send_goal_async(goal, goal_uuid=goal_id), 10.0,
                                 f"the goal sent to {name}")
            if not handle.accepted:
                print("Goal was rejected.", flush=True)
                handle = None
                return 0
            print(f"Goal accepted with ID: {bytes(handle.goal_id.uuid).hex()}\n", flush=True)
            result = _wait_result(node, client, handle, args.timeout)
            if result is None:
                handle = None  # no server left to cancel it with
                raise CliError(f"the action server of {name} vanished while the goal ran "
                               "(did its node die?); no result")
            handle = None  # done: nothing to cancel any more
            if reader is not None:
                _drain_feedback(node, heard)
            print(f"Result:\n    {message_to_yaml(result.result)}", flush=True)
            print(f"Goal finished with status: {STATUS_NAMES.get(result.status, result.status)}",
                  flush=True)
            return 0
        finally:
            if handle is not None and handle.status in (GoalStatus.STATUS_ACCEPTED,
                                                        GoalStatus.STATUS_EXECUTING,
                                                        GoalStatus.STATUS_UNKNOWN):
                _cancel(node, handle)
            if reader is not None:
                node.destroy_subscription(reader)
            client.destroy()


def _wait_result(node: Any, client: ActionClient, handle: Any, timeout: float | None) -> Any:
    """The goal's result, or None if the server left the graph first (its node died)."""
    future = handle.get_result_async()
    spin_until(node, lambda: future.done() or not client.server_is_ready(), timeout)
    if not future.done() and not client.server_is_ready():
        return None
    return wait_future(node, future, 0.0, "the result of the goal")


def _drain_feedback(node: Any, heard: list[float], quiet: float = 0.3,
                    longest: float = 2.0) -> None:
    """Spin until no feedback has come in for `quiet` seconds (at most `longest`): the result
    (a service reply) and the last feedback (a topic) may arrive in either order."""
    deadline = time.monotonic() + longest
    heard[0] = max(heard[0], time.monotonic())
    while time.monotonic() < min(deadline, heard[0] + quiet):
        node.executor.spin_once(timeout_sec=0.05)


def _cancel(node: Any, handle: Any) -> None:
    """What ros2 action send_goal does on Ctrl-C (or a timeout): cancel the goal it sent."""
    print("Canceling goal...", flush=True)
    response = wait_future(node, handle.cancel_goal_async(), 5.0, "the cancel request")
    canceling = list(response.goals_canceling)
    if len(canceling) != 1 or bytes(canceling[0].goal_id.uuid) != bytes(handle.goal_id.uuid):
        print(f"Failed to cancel goal (return code {response.return_code})", flush=True)
        return
    print("Goal canceled.", flush=True)
