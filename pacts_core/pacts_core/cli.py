"""The `pacts` command: subcommands are registered by each package under `pacts.commands`."""

import argparse
import os
import sys
from importlib.metadata import entry_points


def build_parser(verb: str | None = None) -> argparse.ArgumentParser:
    """The parser with every verb, or with only `verb` (so `pacts label` imports no torch)."""
    parser = argparse.ArgumentParser(prog="pacts", description="PACTS skill stack")
    subparsers = parser.add_subparsers(dest="command", required=True)
    # Entry points let sim_bridge and pacts_ros add verbs without pacts_core importing them.
    verbs = sorted(entry_points(group="pacts.commands"), key=lambda e: e.name)
    if verb in {ep.name for ep in verbs}:
        verbs = [ep for ep in verbs if ep.name == verb]
    for ep in verbs:
        try:
            register = ep.load()
        except ImportError as exc:  # one broken verb must not take the others down
            print(f"pacts: verb '{ep.name}' unavailable: {exc}", file=sys.stderr)
            continue
        register(subparsers)
    return parser


# The project's own errors (bad datasets, checkpoints, PDDL, configs: all ValueErrors that name
# the problem) and missing or unreadable files: one line for the user, not a traceback.
KNOWN_ERRORS = (ValueError, OSError, LookupError)
DEBUG_VARIABLE = "PACTS_DEBUG"  # set to 1 for the traceback of a known error


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser(argv[0] if argv else None).parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KNOWN_ERRORS as exc:
        if os.environ.get(DEBUG_VARIABLE) == "1":
            raise
        print(f"pacts {args.command}: error: {one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


def one_line(exc: BaseException) -> str:
    """The error's message on one line (a KeyError's repr quotes it; multi-line ones join)."""
    text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
    return " ".join(str(text).split()) or type(exc).__name__


if __name__ == "__main__":
    sys.exit(main())
