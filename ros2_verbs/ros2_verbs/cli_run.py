"""`pacts-ros run <package> <executable> [args...]`: a console script of an installed package."""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import EntryPoint, distributions
from typing import Any

from .cli_common import CliError


def register(verbs: Any) -> None:
    parser = verbs.add_parser("run", help="run an executable of a package (like ros2 run)")
    parser.add_argument("package")
    parser.add_argument("executable")
    parser.add_argument("arguments", nargs=argparse.REMAINDER,
                        help="passed to the executable (e.g. --ros-args -p name:=value)")
    parser.set_defaults(func=run)


def _normalized(name: str) -> str:
    return name.replace("-", "_").lower()


def find_executable(package: str, executable: str) -> EntryPoint:
    """The console_scripts entry point `executable` of the distribution named `package`."""
    scripts: dict[str, EntryPoint] = {}
    found_package = False
    for dist in distributions():
        if _normalized(dist.metadata["Name"] or "") != _normalized(package):
            continue
        found_package = True
        for entry in dist.entry_points:
            if entry.group == "console_scripts":
                scripts[entry.name] = entry
    if not found_package:
        raise CliError(f"package {package!r} is not installed in this Python environment")
    if executable not in scripts:
        known = ", ".join(sorted(scripts)) or "(none)"
        raise CliError(f"package {package!r} has no executable {executable!r}; it has: {known}")
    return scripts[executable]


def run(args: argparse.Namespace, extra: list[str]) -> int:
    entry = find_executable(args.package, args.executable)
    main = entry.load()
    sys.argv = [args.executable, *extra, *args.arguments]
    result = main()
    return result if isinstance(result, int) else 0
