"""`pacts-ros bag record|play|info`: rosbag2 bags (MCAP, version 9) written and read with the
rosbags library, recorded and played over rclpy as serialized CDR bytes."""

from __future__ import annotations

import argparse
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .cli_common import CliError, cli_node, load_interface, spin_until


def register(verbs: Any) -> None:
    parser = verbs.add_parser("bag", help="record, play and inspect rosbag2 bags")
    commands = parser.add_subparsers(dest="command", required=True)

    record = commands.add_parser("record", help="record topics to a rosbag2 MCAP bag")
    record.add_argument("topics", nargs="*", help="topics to record")
    record.add_argument("--topics", dest="more_topics", nargs="+", default=[],
                        metavar="TOPIC", help="topics to record (as the positional topics)")
    record.add_argument("-a", "--all", action="store_true", help="record all topics")
    record.add_argument("--include-hidden-topics", action="store_true",
                        help="with --all, record hidden topics too")
    record.add_argument("-o", "--output", help="bag directory to create (default: "
                        "rosbag2_<date>-<time>)")
    record.add_argument("-s", "--storage", default="mcap", choices=["mcap"],
                        help="storage identifier (default: mcap)")
    record.add_argument("-d", "--duration", type=float, default=0.0,
                        help="stop after this many seconds (default: at Ctrl-C)")
    record.add_argument("-p", "--polling-interval", type=float, default=100.0,
                        help="milliseconds between looks for new topics (default: 100)")
    record.set_defaults(func=record_bag)

    play = commands.add_parser("play", help="publish the messages of a bag")
    play.add_argument("bag_path", help="bag directory")
    play.add_argument("-r", "--rate", type=float, default=1.0,
                      help="rate at which to play back messages (default: 1.0)")
    play.add_argument("-l", "--loop", action="store_true", help="play the bag in a loop")
    play.add_argument("--topics", nargs="+", default=[], help="topics to replay (default: all)")
    play.add_argument("-d", "--delay", type=float, default=0.0,
                      help="sleep this many seconds before play (each loop)")
    play.add_argument("-w", "--wait-matching-subscriptions", type=int, default=0,
                      help="before playing, wait until every topic's publisher has this many "
                           "matching subscriptions")
    play.set_defaults(func=play_bag)

    info = commands.add_parser("info", help="print information about a bag to the screen")
    info.add_argument("bag_path", help="bag directory")
    info.set_defaults(func=bag_info)


def record_bag(args: argparse.Namespace, _extra: list[str]) -> int:
    topics = list(args.topics) + list(args.more_topics)
    if bool(topics) == args.all:
        raise CliError("name the topics to record, or pass -a/--all (not both)")
    output = Path(args.output or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S"))
    if output.exists():
        raise CliError(f"{output} exists already; rosbag2 never overwrites a bag")
    from .bag import BagRecorder

    with cli_node("bag_record") as node, _stop_on_sigint() as stopped:
        recorder = None
        try:
            recorder = BagRecorder(node, output, None if args.all else topics,
                                   discovery_period_s=max(args.polling_interval, 10.0) / 1000.0,
                                   include_hidden=args.include_hidden_topics)
            node.get_logger().info("Recording...")
            spin_until(node, stopped.is_set, args.duration if args.duration > 0 else None)
        except KeyboardInterrupt:
            pass  # a Ctrl-C before the handler took over; the bag is closed either way
        finally:
            if recorder is not None:  # (one interrupted while starting closed its bag itself)
                recorder.close()
    if recorder is None:
        return 0
    counts = ", ".join(f"{t}: {n}" for t, n in sorted(recorder.message_counts.items()))
    print(f"wrote {output} ({counts or 'no messages'})", flush=True)
    return 0


@contextmanager
def _stop_on_sigint() -> Iterator[threading.Event]:
    """Ctrl-C sets an event instead of raising, so it never lands inside a write to the bag."""
    stopped = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield stopped
        return
    previous = signal.signal(signal.SIGINT, lambda *_: stopped.set())
    try:
        yield stopped
    finally:
        signal.signal(signal.SIGINT, previous)


def _open(path_text: str) -> Any:
    from rosbags.highlevel import AnyReader

    path = Path(path_text)
    if not (path / "metadata.yaml").is_file():
        raise CliError(f"no rosbag2 bag at {path} (no metadata.yaml)")
    return AnyReader([path])


def _player_qos(offered: list[Any]) -> Any:
    """A publisher every recorded subscriber could match: latched only if all publishers of the
    topic were, reliable unless one of them was best effort (as rosbag2 plays)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rosbags.interfaces import QosDurability, QosReliability

    latched = bool(offered) and all(q.durability == QosDurability.TRANSIENT_LOCAL
                                    for q in offered)
    best_effort = any(q.reliability == QosReliability.BEST_EFFORT for q in offered)
    return QoSProfile(depth=1000,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort
                      else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


def play_bag(args: argparse.Namespace, _extra: list[str]) -> int:
    from rclpy.duration import Duration

    if args.rate <= 0:
        raise CliError("--rate must be positive")
    wanted = {t if t.startswith("/") else "/" + t for t in args.topics}
    with _open(args.bag_path) as reader, cli_node("bag_play") as node:
        log = node.get_logger()
        connections = [c for c in reader.connections if not wanted or c.topic in wanted]
        publishers: dict[str, Any] = {}
        for connection in connections:
            if connection.topic in publishers:
                continue
            try:
                cls = load_interface(connection.msgtype, "msg")
            except CliError as exc:
                log.warning(f"not playing {connection.topic}: {exc}")
                continue
            offered = [q for c in connections if c.topic == connection.topic
                       for q in c.ext.offered_qos_profiles]
            publishers[connection.topic] = node.create_publisher(cls, connection.topic,
                                                                 _player_qos(offered))
        playable = [c for c in connections if c.topic in publishers]
        if not playable:
            raise CliError(f"nothing to play in {args.bag_path}")
        if args.wait_matching_subscriptions > 0:
            spin_until(node, lambda: all(p.get_subscription_count() >=
                                         args.wait_matching_subscriptions
                                         for p in publishers.values()), None)
        log.info(f"Set rate to {args.rate:g}")
        played = 0
        while True:
            if args.delay > 0:
                time.sleep(args.delay)
            start_wall, start_bag = time.monotonic(), None
            for connection, stamp, data in reader.messages(connections=playable):
                start_bag = stamp if start_bag is None else start_bag
                due = start_wall + (stamp - start_bag) / 1e9 / args.rate
                while (left := due - time.monotonic()) > 0:
                    time.sleep(min(left, 0.1))  # short sleeps keep Ctrl-C prompt
                publishers[connection.topic].publish(bytes(data))
                played += 1
            if not args.loop:
                break
        for publisher in publishers.values():  # reliable subscribers get everything
            publisher.wait_for_all_acked(Duration(seconds=2.0))
        log.info(f"Played {played} messages")
    return 0


def _format_time(stamp_ns: int) -> str:
    seconds, nanoseconds = divmod(stamp_ns, 1_000_000_000)
    local = time.localtime(seconds)
    day = f"{local.tm_mday:2d}"
    return (time.strftime(f"%b {day} %Y %H:%M:%S", local) +
            f".{nanoseconds:09d} ({seconds}.{nanoseconds:09d})")


def _format_size(size: float) -> str:
    units = ["B", "KiB", "MiB", "GiB", "TiB"]
    index = 0
    while size >= 1024 and index < len(units) - 1:
        size /= 1024
        index += 1
    return f"{size:.0f} {units[index]}" if index == 0 else f"{size:.1f} {units[index]}"


def bag_info(args: argparse.Namespace, _extra: list[str]) -> int:
    """What `ros2 bag info` prints (rosbag2's format_bag_meta_data layout)."""
    import yaml

    path = Path(args.bag_path)
    with _open(args.bag_path) as reader:
        metadata = yaml.safe_load((path / "metadata.yaml").read_text())
        meta = metadata["rosbag2_bagfile_information"]
        files = meta.get("relative_file_paths") or []
        start = meta["starting_time"]["nanoseconds_since_epoch"]
        duration = meta["duration"]["nanoseconds"]
        size = sum((path / f).stat().st_size for f in files if (path / f).is_file())
        topics = sorted(meta.get("topics_with_message_count", []),
                        key=lambda t: t["topic_metadata"]["name"])
        indent = " " * 19
        seconds, nanoseconds = divmod(duration, 1_000_000_000)
        lines = ["", "Files:             " + f"\n{indent}".join(files),
                 f"Bag size:          {_format_size(size)}",
                 f"Storage id:        {meta.get('storage_identifier', '')}",
                 f"ROS Distro:        {meta.get('ros_distro') or 'unknown'}",
                 f"Duration:          {seconds}.{nanoseconds:09d}s",
                 f"Start:             {_format_time(start)}",
                 f"End:               {_format_time(start + duration)}",
                 f"Messages:          {meta.get('message_count', reader.message_count)}"]
        entries = [f"Topic: {t['topic_metadata']['name']} | Type: {t['topic_metadata']['type']} "
                   f"| Count: {t['message_count']} | Serialization Format: "
                   f"{t['topic_metadata']['serialization_format']}" for t in topics]
        lines.append("Topic information: " + f"\n{indent}".join(entries))
        lines += ["Service:           0", "Service information: "]
    print("\n".join(lines))
    return 0
