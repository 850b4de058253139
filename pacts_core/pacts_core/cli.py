"""The `pacts` command: subcommands are registered by each package under `pacts.commands`."""

import argparse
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


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser(argv[0] if argv else None).parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
