"""`pacts train --config run.yaml [--set train.steps=500 ...] [--resume]` and `pacts export`."""

import argparse
import re
import sys
from pathlib import Path

import yaml

from pacts_core.training.config import RunConfig


class ConfigLoader(yaml.SafeLoader):
    """PyYAML reads YAML 1.1, where `3e-4` (no dot) is a string; YAML 1.2 and users read a float."""


ConfigLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:\d+\.?\d*|\.\d+)[eE][-+]?\d+$"),
    list("-+.0123456789"),
)


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Dotted `key=value` overrides; values parse as YAML (numbers, lists, booleans)."""
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"override {item!r} is not key=value")
        key, raw = item.split("=", 1)
        node = data
        parts = key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ValueError(f"override {key!r}: {part!r} is not a mapping")
        node[parts[-1]] = yaml.load(raw, Loader=ConfigLoader)
    return data


def load_run_config(path: str | None, overrides: list[str]) -> RunConfig:
    data = {}
    if path is not None:
        data = yaml.load(Path(path).read_text(), Loader=ConfigLoader) or {}
        if not isinstance(data, dict):
            raise ValueError(f"{path}: a run config must be a mapping")
    data = apply_overrides(data, overrides)
    known = set(RunConfig.__dataclass_fields__)
    unknown = set(data) - known
    if unknown:
        raise ValueError(f"unknown run config keys {sorted(unknown)}; expected {sorted(known)}")
    return RunConfig(**data)


def run_train(args: argparse.Namespace) -> int:
    run = load_run_config(args.config, args.set)
    from pacts_core.training.run import trainer_from_run  # deferred: torch import is slow

    if args.resume and run.init:
        raise ValueError("--resume continues a run and init starts a new one from weights: "
                         "pick one")
    trainer = trainer_from_run(run)
    if args.resume:
        for warning in trainer.resume(Path(run.output) / "last"):
            print(f"pacts train --resume: {warning}", file=sys.stderr)
    trainer.fit()
    print(f"checkpoint: {Path(run.output) / 'last'}")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("train", help="train a policy on a LeRobot v3 dataset")
    parser.add_argument("--config", help="run config YAML (see configs/)")
    parser.add_argument(
        "--set",
        nargs="*",
        action="extend",  # --set given twice keeps both lists
        default=[],
        metavar="KEY=VALUE",
        help="dotted overrides, e.g. train.steps=500",
    )
    parser.add_argument("--resume", action="store_true", help="continue from <output>/last")
    parser.set_defaults(func=run_train)


def run_export(args: argparse.Namespace) -> int:
    from pacts_core.checkpoint import export_checkpoint

    path = export_checkpoint(args.checkpoint, args.output, half=not args.float32)
    size = sum(f.stat().st_size for f in path.iterdir()) / 1e6
    print(f"exported {args.checkpoint} -> {path} ({size:.1f} MB)")
    return 0


def register_export(subparsers) -> None:
    parser = subparsers.add_parser(
        "export", help="copy a checkpoint for deployment (no training state)"
    )
    parser.add_argument("checkpoint", help="checkpoint directory, e.g. runs/pack_red/last")
    parser.add_argument("output", help="where to write the deployment checkpoint")
    parser.add_argument(
        "--float32", action="store_true", help="keep float32 weights (default: float16)"
    )
    parser.set_defaults(func=run_export)
