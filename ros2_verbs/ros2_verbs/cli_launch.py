"""`pacts-ros launch <package> <file.yaml> [name:=value ...]` or `pacts-ros launch <path> ...`."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path
from typing import Any

from .cli_common import CliError
from .launcher import LaunchError, LaunchFile, Supervisor, default_log_dir, find_launch_file


def register(verbs: Any) -> None:
    parser = verbs.add_parser("launch", help="run a ROS 2 YAML launch file (like ros2 launch)")
    parser.add_argument("package_or_file", help="a package name, or the path of a launch file")
    parser.add_argument("rest", nargs="*", help="[launch file] then launch arguments name:=value")
    parser.add_argument("-p", "--print", action="store_true",
                        help="print the commands the file asks for instead of running them")
    parser.add_argument("--sigterm-timeout", type=float, default=5.0,
                        help="seconds between SIGINT, SIGTERM and SIGKILL when stopping")
    parser.set_defaults(func=launch)


def resolve(args: argparse.Namespace) -> tuple[Path, dict[str, str]]:
    rest = list(args.rest)
    candidate = Path(args.package_or_file)
    if candidate.is_file():
        path = candidate
    elif rest and ":=" not in rest[0]:
        path = find_launch_file(args.package_or_file, rest.pop(0))
    else:
        raise CliError(f"{args.package_or_file!r} is not a launch file; give a path, or a "
                       "package and a launch file name")
    arguments = {}
    for item in rest:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            raise CliError(f"launch arguments look like name:=value, got {item!r}")
        arguments[name] = value
    return path, arguments


def launch(args: argparse.Namespace, _extra: list[str]) -> int:
    log_dir = default_log_dir()
    try:
        path, arguments = resolve(args)
        processes = LaunchFile(path, arguments, param_dir=log_dir / "params").parse()
    except LaunchError as exc:
        raise CliError(str(exc)) from None
    if args.print:
        for spec in processes:
            print(f"{spec.label}: {' '.join(shlex.quote(c) for c in spec.cmd)}")
        return 0
    if not processes:
        print("[INFO] [launch]: nothing to run")
        return 0
    supervisor = Supervisor(processes, sigterm_timeout_s=args.sigterm_timeout, log_dir=log_dir)
    return supervisor.run()
