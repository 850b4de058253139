"""`pacts record-demos`: write scripted-expert demonstrations of an env as a LeRobot v3 dataset."""

import argparse
import importlib
import sys
from pathlib import Path

import yaml
from pacts_core.training.cli import apply_overrides

# env name -> "module:function" taking (out, episodes, seed, camera, *, expert, env_kwargs,
# **recorder options); imported only when chosen.
RECORDERS = {
    "cube_packing": "sim_bridge.experts.cube_packing:record_cube_packing",
    "push_barrier": "sim_bridge.experts.push_barrier:record_push_barrier",
    "robosuite_pick_place": "sim_bridge.experts.robosuite_tasks:record_robosuite_pick_place",
    "robosuite_stack": "sim_bridge.experts.robosuite_tasks:record_robosuite_stack",
}


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "record-demos",
        help="record scripted-expert demonstrations as a LeRobot v3 dataset",
        description="Roll out an env's scripted expert and write the successful episodes "
        "(state, action, oracle predicates, optional camera video) as a LeRobot v3 dataset.",
    )
    parser.add_argument("--env", required=True, choices=sorted(RECORDERS))
    parser.add_argument("--out", required=True, type=Path, help="dataset folder (must not exist)")
    parser.add_argument("--episodes", type=int, default=50, help="successful episodes to write")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument("--camera", action="store_true",
                        help="also record the camera (96 x 96; robosuite: 84 x 84 agentview)")
    parser.add_argument("--env-arg", action="append", default=[], metavar="KEY=VALUE",
                        help="keyword argument of the env (a YAML value), e.g. start_noise_xy=0.03")
    parser.add_argument("--expert-arg", action="append", default=[], metavar="KEY=VALUE",
                        help="field of the expert's config (a YAML value), e.g. "
                        "execution_noise_xy=0.01 (cube_packing)")
    parser.add_argument("--recorder-arg", action="append", default=[], metavar="KEY=VALUE",
                        help="keyword argument of the recorder (a YAML value), e.g. "
                        "close_barrier_late=0.5 or close_barrier_early=0.5 (push_barrier)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.episodes < 1:
        print(f"pacts record-demos: --episodes must be >= 1, got {args.episodes}", file=sys.stderr)
        return 2
    if args.out.exists():
        print(f"pacts record-demos: {args.out} already exists; pick a new folder", file=sys.stderr)
        return 2
    try:
        env_kwargs = _keyword_args(args.env_arg, "--env-arg")
        expert_kwargs = _keyword_args(args.expert_arg, "--expert-arg")
        recorder_kwargs = _keyword_args(args.recorder_arg, "--recorder-arg")
    except ValueError as exc:
        print(f"pacts record-demos: {exc}", file=sys.stderr)
        return 2
    module_name, function_name = RECORDERS[args.env].split(":")
    try:
        recorder = getattr(importlib.import_module(module_name), function_name)
    except (ImportError, AttributeError) as exc:
        print(f"pacts record-demos: no recorder for {args.env}: {exc}", file=sys.stderr)
        return 1
    try:
        root = recorder(
            args.out, args.episodes, args.seed, args.camera, expert=expert_kwargs,
            env_kwargs=env_kwargs, **recorder_kwargs,
        )
    except (TypeError, ValueError) as exc:  # a keyword nothing takes, or a bad value
        print(f"pacts record-demos: {args.env}: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:  # the expert failed too often; nothing is written
        print(f"pacts record-demos: {args.env}: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {args.episodes} {args.env} episodes to {root}")
    return 0


def _keyword_args(items: list[str], flag: str) -> dict:
    """["key=value", ...] -> {key: YAML value}, dotted keys nesting (`pacts train --set`'s
    parser); a malformed item raises ValueError naming the flag."""
    try:
        return apply_overrides({}, items)
    except ValueError as exc:
        raise ValueError(f"{flag} must be KEY=VALUE: {exc}") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"{flag}: not a YAML value ({exc})") from None
