"""`pacts-ros`: the ros2 CLI verbs for the rclpy-free path (run, launch, node, topic, service,
param, bag). Every verb talks DDS directly, so it also sees rclpy nodes on rmw_cyclonedds."""

from __future__ import annotations

import argparse
import sys

from . import cli_bag, cli_launch, cli_node, cli_param, cli_run, cli_service, cli_topic
from .cli_common import CliError

VERBS = (cli_run, cli_launch, cli_node, cli_topic, cli_service, cli_param, cli_bag)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pacts-ros", description="ROS 2 command line verbs over pacts_ros.dds"
    )
    verbs = parser.add_subparsers(dest="verb", required=True, metavar="VERB")
    for module in VERBS:
        module.register(verbs)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if len(argv) >= 3 and argv[0] == "run" and not argv[1].startswith("-"):
        # Everything after `run <package> <executable>` belongs to the executable.
        args, extra = parser.parse_args(argv[:3]), argv[3:]
    else:
        args, extra = parser.parse_args(argv), []
    try:
        return int(args.func(args, extra) or 0)
    except CliError as exc:
        print(f"pacts-ros {args.verb}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    sys.exit(main())
