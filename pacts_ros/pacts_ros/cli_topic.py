"""`pacts-ros topic list|echo|hz|pub`."""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import deque
from typing import Any

from .cli_common import (
    CliError,
    cli_node,
    fill_message,
    load_message_class,
    message_to_yaml,
    parse_yaml_argument,
    topic_type,
)
from .dds.duration import Duration
from .dds.executors import SingleThreadedExecutor
from .dds.graph import matching_reader_qos, settle, wait_for_publisher
from .dds.names import validate_full_name
from .dds.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def register(verbs: Any) -> None:
    parser = verbs.add_parser("topic", help="inspect and use topics")
    commands = parser.add_subparsers(dest="command", required=True)

    listing = commands.add_parser("list", help="list topics")
    listing.add_argument("-t", "--show-types", action="store_true")
    listing.add_argument("--spin-time", type=float, default=2.0)
    listing.set_defaults(func=list_topics)

    echo = commands.add_parser("echo", help="print messages of a topic")
    echo.add_argument("topic")
    echo.add_argument("message_type", nargs="?", help="e.g. std_msgs/msg/String")
    echo.add_argument("--once", action="store_true", help="print one message, then exit")
    echo.add_argument("--count", type=int, default=0, help="exit after this many messages")
    echo.add_argument("--duration", type=float, default=0.0, help="exit after this many seconds")
    echo.add_argument("--wait", type=float, default=3.0,
                      help="how long to wait for the topic to be discovered")
    _qos_arguments(echo)
    echo.set_defaults(func=echo_topic)

    hz = commands.add_parser("hz", help="print the publishing rate of a topic")
    hz.add_argument("topic")
    hz.add_argument("--window", type=int, default=10000)
    hz.add_argument("--duration", type=float, default=0.0, help="exit after this many seconds")
    hz.add_argument("--wait", type=float, default=3.0)
    hz.set_defaults(func=hz_topic)

    pub = commands.add_parser("pub", help="publish messages")
    pub.add_argument("topic")
    pub.add_argument("message_type")
    pub.add_argument("values", nargs="?", default="", help="YAML mapping of field values")
    pub.add_argument("-r", "--rate", type=float, default=1.0, help="messages per second")
    pub.add_argument("-1", "--once", action="store_true")
    pub.add_argument("-t", "--times", type=int, default=0, help="publish this many, then exit")
    pub.add_argument("-w", "--wait-matching-subscriptions", type=int, default=None,
                     help="subscribers to wait for first (default 1 with --once/--times)")
    pub.add_argument("--keep-alive", type=float, default=0.3,
                     help="seconds to stay up after the last message")
    _qos_arguments(pub)
    pub.set_defaults(func=pub_topic)


def _qos_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--qos-reliability", choices=["reliable", "best_effort"])
    parser.add_argument("--qos-durability", choices=["volatile", "transient_local"])
    parser.add_argument("--qos-depth", type=int, default=10)


def _qos(args: argparse.Namespace, base: QoSProfile) -> QoSProfile:
    reliability, durability = base.reliability, base.durability
    if args.qos_reliability:
        reliability = ReliabilityPolicy.get_from_short_key(args.qos_reliability)
    if args.qos_durability:
        durability = DurabilityPolicy.get_from_short_key(args.qos_durability)
    return QoSProfile(depth=args.qos_depth, reliability=reliability, durability=durability)


def _topic_name(name: str) -> str:
    name = name if name.startswith("/") else "/" + name
    try:
        return validate_full_name(name)
    except ValueError as exc:
        raise CliError(str(exc)) from None


def list_topics(args: argparse.Namespace, _extra: list[str]) -> int:
    with cli_node("topic") as node:
        settle(node.context.graph, args.spin_time)
        found = node.context.graph.topic_names_and_types()
    for name in sorted(found):
        types = ", ".join(sorted(found[name]))
        print(f"{name} [{types}]" if args.show_types else name)
    return 0


def _spin_until(executor: SingleThreadedExecutor, done: Any, duration: float) -> None:
    deadline = time.monotonic() + duration if duration > 0 else None
    while not done():
        if deadline is not None and time.monotonic() >= deadline:
            return
        executor.spin_once(timeout_sec=0.1)


def echo_topic(args: argparse.Namespace, _extra: list[str]) -> int:
    topic = _topic_name(args.topic)
    limit = 1 if args.once else args.count
    with cli_node("echo") as node:
        typename = args.message_type or topic_type(node, topic, args.wait)
        cls = load_message_class(typename, "msg")
        printed = [0]

        def show(message: Any) -> None:
            if limit and printed[0] >= limit:
                return
            sys.stdout.write(message_to_yaml(message) + "---\n")
            sys.stdout.flush()
            printed[0] += 1

        wait_for_publisher(node.context.graph, topic, args.wait)  # their QoS decides ours
        qos = _qos(args, matching_reader_qos(node.context.graph, topic, args.qos_depth))
        node.create_subscription(cls, topic, show, qos)
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        _spin_until(executor, lambda: bool(limit) and printed[0] >= limit, args.duration)
    return 0


def hz_topic(args: argparse.Namespace, _extra: list[str]) -> int:
    topic = _topic_name(args.topic)
    with cli_node("hz") as node:
        cls = load_message_class(topic_type(node, topic, args.wait), "msg")
        arrivals: deque[float] = deque(maxlen=args.window + 1)
        node.create_subscription(cls, topic, lambda _raw: arrivals.append(time.monotonic()),
                                 matching_reader_qos(node.context.graph, topic, 100), raw=True)
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        start = time.monotonic()
        next_report = start + 1.0
        while args.duration <= 0 or time.monotonic() - start < args.duration:
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() >= next_report:
                next_report += 1.0
                _report_rate(list(arrivals))
    return 0


def _report_rate(arrivals: list[float]) -> None:
    if len(arrivals) < 2:
        print("no new messages", flush=True)
        return
    gaps = [b - a for a, b in zip(arrivals, arrivals[1:], strict=False)]
    mean = statistics.fmean(gaps)
    spread = statistics.pstdev(gaps)
    print(f"average rate: {1.0 / mean:.3f}\n\tmin: {min(gaps):.3f}s max: {max(gaps):.3f}s "
          f"std dev: {spread:.5f}s window: {len(arrivals)}", flush=True)


def pub_topic(args: argparse.Namespace, _extra: list[str]) -> int:
    topic = _topic_name(args.topic)
    cls = load_message_class(args.message_type, "msg")
    values = parse_yaml_argument(args.values, "the message values")
    fill_message(cls(), values)  # report bad fields before joining the network
    times = 1 if args.once else args.times
    if args.rate <= 0:
        raise CliError("--rate must be positive")
    wait_for = args.wait_matching_subscriptions
    if wait_for is None:
        wait_for = 1 if times else 0
    with cli_node("pub") as node:
        publisher = node.create_publisher(cls, topic, _qos(args, QoSProfile(depth=args.qos_depth)))
        while publisher.get_subscription_count() < wait_for:
            time.sleep(0.02)
        print("publisher: beginning loop", flush=True)
        count = 0
        while not times or count < times:
            message = fill_message(cls(), values)
            publisher.publish(message)
            count += 1
            print(f"publishing #{count}: {message!r}\n", flush=True)
            if times and count >= times:
                break
            time.sleep(1.0 / args.rate)
        publisher.wait_for_all_acked(Duration(seconds=max(args.keep_alive, 0.0) + 1.0))
        time.sleep(max(args.keep_alive, 0.0))
    return 0
