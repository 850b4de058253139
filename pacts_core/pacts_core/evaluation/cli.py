"""`pacts eval run` (seeded rollouts of a checkpoint -> result JSON) and `pacts eval report`
(result JSONs -> Markdown table and PNG plots)."""

import argparse
import sys
from dataclasses import asdict
from pathlib import Path

import yaml


def _rows(args: argparse.Namespace) -> dict[Path, tuple[Path, Path | None]]:
    """Output JSON -> (actor checkpoint, beliefs checkpoint) from --checkpoint or --row."""
    if args.row and (args.checkpoint or args.out):
        raise ValueError("give either --checkpoint/--out or --row/--out-dir, not both")
    if args.row:
        if args.out_dir is None:
            raise ValueError("--row needs --out-dir")
        rows = {}
        for row in args.row:
            if len(row) not in (2, 3):
                raise ValueError(f"--row takes NAME CHECKPOINT [BELIEFS_CHECKPOINT], got {row}")
            out = args.out_dir / f"{row[0]}.json"
            if out in rows:
                raise ValueError(f"--row {row[0]} is given twice")
            rows[out] = (Path(row[1]), Path(row[2]) if len(row) == 3 else None)
        return rows
    if args.checkpoint is None or args.out is None:
        raise ValueError("give --checkpoint and --out (or --row ... --out-dir)")
    return {args.out: (args.checkpoint, args.beliefs_checkpoint)}


def _run(args: argparse.Namespace) -> int:
    from pacts_core.evaluation.config import EnvSpec, EvalConfig
    from pacts_core.evaluation.parallel import evaluate_rows
    from pacts_core.evaluation.policy import PolicySpec
    from pacts_core.evaluation.results import summarize, write_result

    reset_options = yaml.safe_load(args.reset_options) if args.reset_options else None
    if reset_options is not None and not isinstance(reset_options, dict):
        raise ValueError(f"--reset-options must be a mapping, got {args.reset_options!r}")
    specs = {
        out: PolicySpec(
            checkpoint=str(actor),
            beliefs_checkpoint=None if beliefs is None else str(beliefs),
            sampler_steps=args.sampler_steps,
            compile=None if args.compile == "none" else args.compile,
        )
        for out, (actor, beliefs) in _rows(args).items()
    }
    infos = {out: spec.describe() for out, spec in specs.items()}  # bad checkpoints fail here
    env_spec = EnvSpec(
        env_id=args.env,
        env_module=args.env_module,
        max_steps=args.max_steps,
        reset_options=reset_options,
    )
    env_spec.register()  # fail here, not in every worker, if the id is unknown
    config = EvalConfig(
        num_seeds=args.seeds,
        first_seed=args.first_seed,
        execute_steps=args.execute_steps,
        threshold=args.threshold,
        coherence_every=args.coherence_every,
        branch=args.branch,
        workers=args.workers,
    )
    rates = {out: _base_rates(args, info) for out, info in infos.items()}
    records = evaluate_rows({str(out): spec for out, spec in specs.items()}, env_spec, config)
    for out, info in infos.items():
        rows = records[str(out)]
        result = {
            "policy": info,
            "env": asdict(env_spec),
            "config": asdict(config),
            "predicate_names": info["predicate_names"] if rates[out] is not None else [],
            "base_rates": None if rates[out] is None else rates[out].tolist(),
            **summarize(rows, threshold=config.threshold, rates=rates[out]),
            "episode_seconds": sum(r.seconds for r in rows),
        }
        write_result(result, out)
        s = result["summary"]
        line = f"{info['label']}: max reward {s['max_reward']['mean']:.3f}"
        if "f1" in s:
            line += f", macro F1 {s['f1']['mean']:.3f}"
            line += f", min CrossCons {min(s['cross_cons']['mean']):.3f}"
        print(f"{line} -> {out}")
    return 0


def _base_rates(args: argparse.Namespace, info: dict):
    """Label frequencies of the belief source's training data; None for action-only rows."""
    from pacts_core.evaluation.results import dataset_base_rates

    if info["approach"] == "action_only" and info["beliefs"] is None:
        return None
    source = info["beliefs"] or info
    dataset = args.base_rates_from or source["dataset"]
    if not dataset or not Path(dataset).is_dir():
        raise ValueError(
            f"no training dataset at {dataset!r} for the base-rate baseline; "
            "pass --base-rates-from DATASET"
        )
    return dataset_base_rates(dataset, info["predicate_names"], source["predicate_key"])


def _report(args: argparse.Namespace) -> int:
    from pacts_core.evaluation.report import write_report
    from pacts_core.evaluation.results import read_result

    files = []
    for item in args.results:
        files += sorted(item.glob("*.json")) if item.is_dir() else [item]
    if not files:
        raise ValueError(f"no result files in {[str(p) for p in args.results]}")
    notes = [p.read_text() for p in args.notes]
    out = write_report(
        [read_result(f) for f in files],
        args.out,
        plots_dir=args.plots_dir,
        title=args.title,
        command=args.command,
        notes=notes,
    )
    print(f"report: {out}")
    return 0


def _guarded(func):
    def run(args: argparse.Namespace) -> int:
        try:
            return func(args)
        except (ValueError, RuntimeError, OSError) as exc:
            print(f"pacts eval: {exc}", file=sys.stderr)
            return 2

    return run


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "eval", help="evaluate policies in simulation; write reports", description=__doc__
    )
    verbs = parser.add_subparsers(dest="eval_command", required=True)

    run = verbs.add_parser(
        "run",
        help="seeded receding-horizon rollouts of checkpoints",
        description="One row: --checkpoint [--beliefs-checkpoint] --out. Several rows in one "
        "worker pool: --row NAME CHECKPOINT [BELIEFS_CHECKPOINT] ... --out-dir.",
    )
    run.add_argument("--checkpoint", type=Path, help="actor checkpoint directory")
    run.add_argument(
        "--beliefs-checkpoint",
        type=Path,
        help="take the beliefs from this checkpoint instead (e.g. predicate_only)",
    )
    run.add_argument("--env", default="PACTS/PushBarrier-v0", help="gymnasium id")
    run.add_argument("--env-module", help="module to import first, e.g. sim_bridge.envs")
    run.add_argument("--max-steps", type=int, help="episode limit (default: as registered)")
    run.add_argument("--reset-options", help="YAML mapping passed to env.reset(options=...)")
    run.add_argument("--seeds", type=int, default=7, help="episodes, one per seed")
    run.add_argument(
        "--first-seed",
        type=int,
        default=10_000,
        help="first seed; keep the range apart from the demonstrations' seeds",
    )
    run.add_argument("--execute-steps", type=int, default=8)
    run.add_argument("--threshold", type=float, default=0.5)
    run.add_argument(
        "--coherence-every",
        type=int,
        default=1,
        help="branch the env for coherence at every K-th decision point",
    )
    run.add_argument(
        "--branch",
        choices=("copy", "replay"),
        default="copy",
        help="copy: deep-copy the env; replay: re-simulate from the seed (exact)",
    )
    run.add_argument(
        "--workers", type=int, default=2, help="rollout processes (0: in this process)"
    )
    run.add_argument("--sampler-steps", type=int, help="override DDIM / Euler steps")
    run.add_argument("--compile", choices=("trace", "inductor", "none"), default="trace")
    run.add_argument(
        "--base-rates-from",
        help="dataset for the base-rate baseline "
        "(default: the belief checkpoint's training dataset)",
    )
    run.add_argument("--out", type=Path, help="result JSON to write")
    run.add_argument(
        "--row",
        nargs="+",
        action="append",
        metavar="ARG",
        help="NAME CHECKPOINT [BELIEFS_CHECKPOINT]: a row written to OUT_DIR/NAME.json",
    )
    run.add_argument("--out-dir", type=Path, help="where --row results go")
    run.set_defaults(func=_guarded(_run))

    report = verbs.add_parser("report", help="Markdown table and PNG plots from result JSONs")
    report.add_argument(
        "--results",
        nargs="+",
        required=True,
        type=Path,
        help="result JSON files or folders of them",
    )
    report.add_argument("--out", required=True, type=Path, help="Markdown file to write")
    report.add_argument("--plots-dir", type=Path, help="where PNGs go (default: beside --out)")
    report.add_argument("--title", default="Evaluation")
    report.add_argument("--command", help="the command that reproduces the report, stated in it")
    report.add_argument(
        "--notes", nargs="*", default=[], type=Path, help="Markdown files appended to the report"
    )
    report.set_defaults(func=_guarded(_report))
