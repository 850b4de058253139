"""`pacts-ros bag record|info`."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader

from .bag import BagRecorder
from .cli_common import CliError, cli_node
from .dds.executors import SingleThreadedExecutor


def register(verbs: Any) -> None:
    parser = verbs.add_parser("bag", help="record and inspect rosbag2 bags")
    commands = parser.add_subparsers(dest="command", required=True)
    record = commands.add_parser("record", help="record topics to a rosbag2 MCAP bag")
    record.add_argument("topics", nargs="*", help="topics to record")
    record.add_argument("-a", "--all", action="store_true", help="record every topic")
    record.add_argument("-o", "--output", help="bag directory to create (default: a timestamp)")
    record.add_argument("-s", "--storage", default="mcap", choices=["mcap"])
    record.add_argument("-d", "--duration", type=float, default=0.0,
                        help="stop after this many seconds (default: at Ctrl-C)")
    record.set_defaults(func=record_bag)
    info = commands.add_parser("info", help="summarise a bag")
    info.add_argument("bag")
    info.set_defaults(func=bag_info)


def record_bag(args: argparse.Namespace, _extra: list[str]) -> int:
    if bool(args.topics) == args.all:
        raise CliError("name the topics to record, or pass -a/--all (not both)")
    output = Path(args.output or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S"))
    if output.exists():
        raise CliError(f"{output} exists already; rosbag2 never overwrites a bag")
    with cli_node("bag") as node:
        recorder = BagRecorder(node, output, None if args.all else args.topics)
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        deadline = time.monotonic() + args.duration if args.duration > 0 else None
        try:
            while deadline is None or time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.1)
        except KeyboardInterrupt:
            pass
        finally:
            recorder.close()
    counts = ", ".join(f"{t}: {n}" for t, n in sorted(recorder.message_counts.items()))
    print(f"wrote {output} ({counts or 'no messages'})")
    return 0


def bag_info(args: argparse.Namespace, _extra: list[str]) -> int:
    path = Path(args.bag)
    if not path.exists():
        raise CliError(f"no bag at {path}")
    with AnyReader([path]) as reader:
        print(f"Files:        {path}")
        print(f"Duration:     {(reader.end_time - reader.start_time) / 1e9:.3f} s")
        print(f"Messages:     {reader.message_count}")
        print("Topic information:")
        for connection in reader.connections:
            print(f"  Topic: {connection.topic} | Type: {connection.msgtype} | "
                  f"Count: {connection.msgcount} | Serialization Format: cdr")
    return 0
