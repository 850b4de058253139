"""`pacts-ros`: the ros2 CLI verbs (run, launch, node, lifecycle, topic, service, action, param,
interface, bag) over rclpy, for machines where ros2cli and rosbag2 are absent (ROS 2 from PyPI
wheels). Arguments and output follow ros2's, so habits and scripts carry over."""

from __future__ import annotations

import argparse
import os
import sys

from . import (
    cli_action,
    cli_bag,
    cli_interface,
    cli_launch,
    cli_lifecycle,
    cli_node,
    cli_param,
    cli_run,
    cli_service,
    cli_topic,
)
from .cli_common import CliError
from .discovery import use_safe_defaults

# Bad input (types, YAML, launch files, names) and missing files: one line, not a traceback.
KNOWN_ERRORS = (CliError, ValueError, OSError, LookupError)
DEBUG_VARIABLE = "PACTS_DEBUG"  # set to 1 for the traceback

VERBS = (cli_run, cli_launch, cli_node, cli_lifecycle, cli_topic, cli_service, cli_action,
         cli_param, cli_interface, cli_bag)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pacts-ros",
        description="The ros2 command line verbs over rclpy, where ros2cli is absent")
    verbs = parser.add_subparsers(dest="verb", required=True, metavar="VERB")
    for module in VERBS:
        module.register(verbs)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    use_safe_defaults()
    parser = build_parser()
    if len(argv) >= 3 and argv[0] == "run" and not argv[1].startswith("-"):
        # Everything after `run <package> <executable>` belongs to the executable.
        args, extra = parser.parse_args(argv[:3]), argv[3:]
    else:
        args, extra = parser.parse_args(argv), []
    try:
        return int(args.func(args, extra) or 0)
    except KNOWN_ERRORS as exc:
        if os.environ.get(DEBUG_VARIABLE) == "1":
            raise
        text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
        print(f"pacts-ros {args.verb}: error: {' '.join(str(text).split())}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    sys.exit(main())
