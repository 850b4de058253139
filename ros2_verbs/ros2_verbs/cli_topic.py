"""`pacts-ros topic list|info|type|echo|hz|pub`, with ros2 topic's arguments and output."""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import deque
from typing import Any

from rclpy.duration import Duration

from .cli_common import (
    CliError,
    add_qos_arguments,
    add_spin_time,
    cli_node,
    full_name,
    is_hidden,
    load_interface,
    message_to_yaml,
    parse_yaml_values,
    print_names_and_types,
    qos_from_arguments,
    qos_given,
    reader_qos,
    set_message_fields,
    settle,
    spin_until,
    stamp_now,
    wait_for,
)

DEFAULT_TRUNCATE_LENGTH = 128


def register(verbs: Any) -> None:
    parser = verbs.add_parser("topic", help="inspect and use topics")
    commands = parser.add_subparsers(dest="command", required=True)

    listing = commands.add_parser("list", help="output a list of available topics")
    listing.add_argument("-t", "--show-types", action="store_true",
                         help="additionally show the topic type")
    listing.add_argument("-c", "--count-topics", action="store_true",
                         help="only display the number of topics discovered")
    listing.add_argument("--include-hidden-topics", action="store_true")
    add_spin_time(listing)
    listing.set_defaults(func=list_topics)

    info = commands.add_parser("info", help="print information about a topic")
    info.add_argument("topic_name")
    info.add_argument("-v", "--verbose", action="store_true",
                      help="print the node name, type, GID and QoS of every endpoint")
    add_spin_time(info)
    info.set_defaults(func=topic_info)

    kind = commands.add_parser("type", help="print a topic's type")
    kind.add_argument("topic_name")
    add_spin_time(kind)
    kind.set_defaults(func=topic_type)

    echo = commands.add_parser("echo", help="output messages from a topic")
    echo.add_argument("topic_name", help="name of the ROS topic to listen to (e.g. '/chatter')")
    echo.add_argument("message_type", nargs="?",
                      help="type of the ROS message (e.g. 'std_msgs/msg/String')")
    echo.add_argument("--once", action="store_true", help="print the first message and exit")
    echo.add_argument("--count", type=int, default=0, help="exit after this many messages")
    echo.add_argument("--timeout", "--duration", dest="timeout", type=float, default=0.0,
                      help="stop waiting for messages after this many seconds")
    echo.add_argument("--field", help="echo a selected field of a message; '.' selects "
                      "sub-fields (e.g. 'header.stamp')")
    echo.add_argument("--filter", dest="filter_expr", help="Python expression choosing the "
                      "messages printed; it can use Python builtins and m (the message)")
    echo.add_argument("-f", "--full-length", action="store_true",
                      help="output all elements of arrays, bytes and strings")
    echo.add_argument("-l", "--truncate-length", type=int, default=DEFAULT_TRUNCATE_LENGTH,
                      help="the length to truncate arrays, bytes and strings to "
                           "(default: %(default)s)")
    echo.add_argument("--no-arr", action="store_true", help="don't print array fields")
    echo.add_argument("--no-str", action="store_true", help="don't print string fields")
    echo.add_argument("--flow-style", action="store_true", help="print lists in flow style")
    add_qos_arguments(echo, "sensor_data")
    add_spin_time(echo)
    echo.set_defaults(func=echo_topic)

    hz = commands.add_parser("hz", help="print the average publishing rate to screen")
    hz.add_argument("topic_name")
    hz.add_argument("-w", "--window", type=int, default=10000,
                    help="window size, in # of messages, for calculating rate")
    hz.add_argument("--duration", type=float, default=0.0,
                    help="exit after measuring this many seconds (default: at Ctrl-C)")
    add_spin_time(hz)
    hz.set_defaults(func=hz_topic)

    pub = commands.add_parser("pub", help="publish a message to a topic")
    pub.add_argument("topic_name", help="name of the ROS topic to publish to (e.g. '/chatter')")
    pub.add_argument("message_type", help="type of the ROS message (e.g. 'std_msgs/msg/String')")
    pub.add_argument("values", nargs="?", default="{}",
                     help="values to fill the message with in YAML format (e.g. \"data: Hello "
                          "World\"), otherwise the message is published with default values")
    pub.add_argument("-r", "--rate", metavar="N", type=float, default=1.0,
                     help="publishing rate in Hz (default: 1)")
    pub.add_argument("-p", "--print", metavar="N", type=int, default=1,
                     help="only print every N-th published message (default: 1)")
    once = pub.add_mutually_exclusive_group()
    once.add_argument("-1", "--once", action="store_true", help="publish one message and exit")
    once.add_argument("-t", "--times", type=int, default=0,
                      help="publish this number of times and then exit")
    pub.add_argument("-w", "--wait-matching-subscriptions", type=int, default=None,
                     help="wait until finding the specified number of matching subscriptions; "
                          "defaults to 1 when using -1/--once/--times, otherwise to 0")
    pub.add_argument("--keep-alive", metavar="N", type=float, default=0.1,
                     help="keep publishing node alive for N seconds after the last message "
                          "(default: 0.1)")
    pub.add_argument("-n", "--node-name", help="name of the created publishing node")
    add_qos_arguments(pub, "default")
    pub.set_defaults(func=pub_topic)


def _names_and_types(node: Any, include_hidden: bool) -> list[tuple[str, list[str]]]:
    return sorted((n, t) for n, t in node.get_topic_names_and_types()
                  if include_hidden or not is_hidden(n))


def list_topics(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("topic") as node:
        settle(node, args.spin_time)
        found = _names_and_types(node, args.include_hidden_topics)
    return print_names_and_types(found, args.show_types, args.count_topics)


def _types_of(node: Any, topic: str) -> list[str]:
    return next((t for n, t in node.get_topic_names_and_types() if n == topic), [])


def topic_info(args: argparse.Namespace, _extra: list[str]) -> int:
    topic = full_name(args.topic_name)
    with cli_node("topic") as node:
        types = wait_for(lambda: _types_of(node, topic), args.spin_time)
        if not types:
            raise CliError(f"Unknown topic '{topic}'")
        settle(node, args.spin_time)  # the other endpoints on it, from other participants
        types = _types_of(node, topic)
        end = "\n\n" if args.verbose else "\n"
        print(f"Type: {types[0] if len(types) == 1 else types}", end=end)
        publishers = node.get_publishers_info_by_topic(topic)
        print(f"Publisher count: {len(publishers)}", end=end)
        if args.verbose:
            for endpoint in publishers:
                print(endpoint, end=end)
        subscriptions = node.get_subscriptions_info_by_topic(topic)
        print(f"Subscription count: {len(subscriptions)}", end=end)
        if args.verbose:
            for endpoint in subscriptions:
                print(endpoint, end=end)
    return 0


def topic_type(args: argparse.Namespace, _extra: list[str]) -> int:
    topic = full_name(args.topic_name)
    with cli_node("topic") as node:
        types = wait_for(lambda: _types_of(node, topic), args.spin_time)
    if not types:
        raise CliError(f"Unknown topic '{topic}'")
    for name in types:
        print(name)
    return 0


def _discovered_class(node: Any, topic: str, wait_s: float) -> Any:
    """The message class of a topic as discovered (ros2 echo/hz without a type do this)."""
    types = wait_for(lambda: _types_of(node, topic), wait_s)
    if not types:
        raise CliError(f"could not determine the type of topic {topic}: it is not in the ROS "
                       f"graph (waited {wait_s:g} s); pass the type explicitly")
    if len(types) > 1:
        raise CliError(f"cannot echo topic '{topic}', as it contains more than one type: "
                       f"[{', '.join(types)}]")
    return load_interface(types[0], "msg")


def _field(message: Any, path: str) -> Any:
    value = message
    for part in path.split("."):
        if not hasattr(value, "get_fields_and_field_types") or \
                part not in value.get_fields_and_field_types():
            raise CliError(f"invalid field value '{path}'")
        value = getattr(value, part)
    return value


def echo_topic(args: argparse.Namespace, _extra: list[str]) -> int:
    topic = full_name(args.topic_name)
    limit = 1 if args.once else args.count
    args.truncation = None if args.full_length else args.truncate_length
    with cli_node("echo") as node:
        cls = (load_interface(args.message_type, "msg") if args.message_type
               else _discovered_class(node, topic, args.spin_time))
        # The publishers' QoS decides the reader's: wait for them to be discovered (up to
        # --spin-time) unless the user set the QoS; a latched sample needs transient_local.
        if not qos_given(args):
            wait_for(lambda: node.get_publishers_info_by_topic(topic), args.spin_time)
        printed = [0]
        keep = None
        if args.filter_expr:
            try:
                code = compile(args.filter_expr, "--filter", "eval")
            except SyntaxError as exc:
                raise CliError(f"invalid --filter expression: {exc}") from None

            def keep(m: Any) -> bool:
                try:
                    return bool(eval(code, {}, {"m": m}))  # noqa: S307 (as ros2 does)
                except Exception as exc:
                    raise CliError(f"--filter {args.filter_expr!r} failed: {exc}") from None

        def show(message: Any) -> None:
            if limit and printed[0] >= limit:
                return
            shown = _field(message, args.field) if args.field else message
            if keep is not None and not keep(shown):
                return
            if hasattr(shown, "get_fields_and_field_types"):
                text = message_to_yaml(shown, truncate_length=args.truncation,
                                       no_arr=args.no_arr, no_str=args.no_str,
                                       flow_style=args.flow_style)
            else:
                text = f"{shown}\n"  # a field that is no message prints as is, as with ros2
            sys.stdout.write(text + "---\n")
            sys.stdout.flush()
            printed[0] += 1

        node.create_subscription(cls, topic, show, reader_qos(node, topic, args, warn=True))
        spin_until(node, lambda: bool(limit) and printed[0] >= limit,
                   args.timeout if args.timeout > 0 else None)
    return 0


def hz_topic(args: argparse.Namespace, _extra: list[str]) -> int:
    topic = full_name(args.topic_name)
    start = time.monotonic()
    with cli_node("hz") as node:
        types = _types_of(node, topic) or wait_for(lambda: _types_of(node, topic), 0.5)
        if not types:
            print(f"WARNING: topic [{topic}] does not appear to be published yet", flush=True)
        while not types:
            if args.duration > 0 and time.monotonic() - start >= args.duration:
                return 0
            types = wait_for(lambda: _types_of(node, topic), 0.5)
        cls = load_interface(types[0], "msg")
        wait_for(lambda: node.get_publishers_info_by_topic(topic), args.spin_time)
        arrivals: deque[int] = deque(maxlen=max(args.window, 1) + 1)
        node.create_subscription(cls, topic, lambda _raw: arrivals.append(time.monotonic_ns()),
                                 reader_qos(node, topic, depth=100), raw=True)
        last_printed = [None]

        def report() -> None:
            stamps = list(arrivals)
            if not stamps:
                return
            if stamps[-1] == last_printed[0]:
                print("no new messages", flush=True)
                return
            last_printed[0] = stamps[-1]
            if len(stamps) < 2:
                return
            gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
            mean = sum(gaps) / len(gaps)
            std = math.sqrt(sum((g - mean) ** 2 for g in gaps) / len(gaps))
            print(f"average rate: {1e9 / mean:.3f}\n\tmin: {min(gaps) * 1e-9:.3f}s max: "
                  f"{max(gaps) * 1e-9:.3f}s std dev: {std * 1e-9:.5f}s window: {len(stamps)}",
                  flush=True)

        start = time.monotonic()  # --duration counts the measuring, not the discovery
        next_report = start + 1.0
        while args.duration <= 0 or time.monotonic() - start < args.duration:
            node.executor.spin_once(timeout_sec=0.05)
            if time.monotonic() >= next_report:
                next_report += 1.0
                report()
    return 0


def pub_topic(args: argparse.Namespace, _extra: list[str]) -> int:
    topic = full_name(args.topic_name)
    if args.rate <= 0:
        raise CliError("--rate must be positive")
    if args.times < 0:
        raise CliError("--times must not be negative")
    cls = load_interface(args.message_type, "msg")
    values = parse_yaml_values(args.values, "the passed value")
    message = cls()
    stampers = set_message_fields(message, values)  # bad fields fail before joining the graph
    times = 1 if args.once else args.times
    wait_for_count = args.wait_matching_subscriptions
    if wait_for_count is None:
        wait_for_count = int(times != 0)
    with cli_node("pub", name=args.node_name) as node:
        publisher = node.create_publisher(cls, topic, qos_from_arguments(args, "default"))
        since_log = 0
        while publisher.get_subscription_count() < wait_for_count:
            if not since_log:  # report each second, check every 100 ms
                print(f"Waiting for at least {wait_for_count} matching subscription(s)...",
                      flush=True)
            since_log = (since_log + 1) % 10
            time.sleep(0.1)
        print("publisher: beginning loop", flush=True)
        count = 0
        next_time = time.monotonic()
        while not times or count < times:
            stamp_now(stampers)
            count += 1
            if args.print and count % args.print == 0:
                print(f"publishing #{count}: {message!r}\n", flush=True)
            publisher.publish(message)
            if times and count >= times:
                break
            next_time += 1.0 / args.rate
            spin_until(node, lambda t=next_time: time.monotonic() >= t, None)
        # Reliable subscribers acknowledge; then give the wire a moment, as ros2 does.
        publisher.wait_for_all_acked(Duration(seconds=1.0))
        time.sleep(max(args.keep_alive, 0.0))
    return 0
