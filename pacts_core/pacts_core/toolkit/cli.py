"""`pacts label` and `pacts segment`: keyframe labelling and skill segmentation of datasets."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pacts_core.data.lerobot import LeRobotDataset, VideoEncoding
from pacts_core.toolkit.annotation import (
    Annotation,
    AnnotationError,
    load_annotation,
    save_annotation,
)
from pacts_core.toolkit.labels import (
    LABELS_FEATURE,
    ORACLE_FEATURE,
    annotation_from_oracle,
    label_agreement,
    oracle_labels,
)
from pacts_core.toolkit.predicates import GroundDomain, SkillEffects
from pacts_core.toolkit.segment import (
    INTERRUPTION_FRAMES,
    Labelling,
    label_episodes,
    write_labelled_dataset,
    write_skill_datasets,
)
from pacts_core.toolkit.skills import load_skills, skills_from_mapping


def add_dataset_arguments(parser: argparse.ArgumentParser) -> None:
    """The dataset and its PDDL, as every toolkit verb takes them."""
    parser.add_argument("dataset", type=Path, help="input LeRobot v3 dataset (never modified)")
    parser.add_argument("--pddl", type=Path, help="folder with domain.pddl and problem.pddl")
    parser.add_argument("--domain", type=Path, help="PDDL domain (overrides --pddl)")
    parser.add_argument("--problem", type=Path, help="PDDL problem (overrides --pddl)")


def add_segmentation_arguments(parser: argparse.ArgumentParser) -> None:
    """The skills and how their segments are cut."""
    parser.add_argument(
        "--skills",
        type=Path,
        help="skills YAML (skill -> ground action or add/del effects); "
        "default: every ground action of the domain, named like pack_red",
    )
    parser.add_argument("--min-hold", type=int, default=1, help="steps effects must hold")
    parser.add_argument(
        "--interruption-frames",
        type=int,
        default=INTERRUPTION_FRAMES,
        help="frames of an interruption an interrupted attempt keeps (docs/toolkit.md)",
    )


def _common(parser: argparse.ArgumentParser) -> None:
    add_dataset_arguments(parser)
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--annotations", type=Path, help="keyframe annotation YAML")
    source.add_argument(
        "--from-oracle",
        nargs="?",
        const=ORACLE_FEATURE,
        metavar="FEATURE",
        help=f"derive keyframes from an oracle feature (default {ORACLE_FEATURE})",
    )
    add_segmentation_arguments(parser)
    parser.add_argument("--labels-feature", default=LABELS_FEATURE)
    parser.add_argument("--video-codec", default="libx264", help="codec of re-encoded videos")
    parser.add_argument("--video-crf", type=int, default=23)


def register_label(subparsers) -> None:
    parser = subparsers.add_parser(
        "label",
        help="sparse keyframes -> dense predicate labels",
        description="Forward-fill keyframes (from YAML or an oracle feature) to dense labels; "
        "write them as a new dataset, write the keyframes, and/or check them against an oracle.",
    )
    _common(parser)
    parser.add_argument("--output", type=Path, help="new dataset: input + dense labels")
    parser.add_argument("--keyframes-out", type=Path, help="write the keyframes as YAML")
    parser.add_argument(
        "--check-oracle",
        nargs="?",
        const=ORACLE_FEATURE,
        metavar="FEATURE",
        help="compare the dense labels with an oracle feature",
    )
    parser.add_argument(
        "--tolerance", type=int, default=2, help="frames of transition jitter forgiven"
    )
    parser.set_defaults(func=_run(_label))


def register_segment(subparsers) -> None:
    parser = subparsers.add_parser(
        "segment",
        help="split monolithic demonstrations into per-skill datasets",
        description="Segment at the steps where each skill's effects first hold and write "
        "one LeRobot dataset per skill (task = skill name) under --output-dir.",
    )
    _common(parser)
    parser.add_argument("--output-dir", type=Path, required=True)
    parser.add_argument(
        "--labelled-output", type=Path, help="also write the labelled copy with skill_index"
    )
    parser.add_argument(
        "--keep-after", type=int, default=0, metavar="FRAMES",
        help="each completed segment also keeps up to FRAMES frames after its end, marked "
        "after_end (their actions get no loss in training, their beliefs do)",
    )
    parser.set_defaults(func=_run(_segment))


def _run(command):
    """Report the toolkit's own errors as one line and exit status 2, not a traceback."""

    def run(args: argparse.Namespace) -> int:
        try:
            return command(args)
        except (AnnotationError, ValueError, FileNotFoundError, FileExistsError) as exc:
            print(f"pacts {args.command}: error: {exc}", file=sys.stderr)
            return 2

    return run


def domain_from_args(args: argparse.Namespace) -> GroundDomain:
    domain = args.domain or (args.pddl / "domain.pddl" if args.pddl else None)
    problem = args.problem or (args.pddl / "problem.pddl" if args.pddl else None)
    if domain is None or problem is None:
        raise ValueError("give --pddl DIR, or both --domain and --problem")
    return GroundDomain(domain, problem)


def _annotation(args, ds: LeRobotDataset, domain: GroundDomain) -> Annotation:
    if args.annotations is not None:
        return load_annotation(args.annotations, domain)
    return annotation_from_oracle(ds, domain, args.from_oracle)


def skills_from_args(args, domain: GroundDomain) -> dict[str, SkillEffects]:
    if args.skills is not None:
        return load_skills(args.skills, domain)
    return skills_from_mapping(domain.ground_actions(), domain)


def _video(args) -> VideoEncoding:
    return VideoEncoding(codec=args.video_codec, crf=args.video_crf)


def _summary(ds: LeRobotDataset, labelling: Labelling) -> None:
    skipped = ds.num_episodes - len(labelling.labels)
    if skipped:
        print(f"{skipped} of {ds.num_episodes} episode(s) have no keyframes and are left out")


def _label(args) -> int:
    if not (args.output or args.keyframes_out or args.check_oracle):
        raise ValueError("nothing to do: give --output, --keyframes-out and/or --check-oracle")
    domain, ds = domain_from_args(args), LeRobotDataset(args.dataset)
    annotation = _annotation(args, ds, domain)
    skills = skills_from_args(args, domain) if args.skills else None
    labelling = label_episodes(
        ds, domain, annotation, skills, args.min_hold, args.interruption_frames
    )
    _summary(ds, labelling)
    if args.keyframes_out:
        save_annotation(annotation, args.keyframes_out, f"keyframes of {args.dataset}")
        count = sum(len(k) for k in annotation.episodes.values())
        print(f"wrote {count} keyframes to {args.keyframes_out}")
    status = 0
    if args.check_oracle:
        for episode, labels in labelling.labels.items():
            oracle = oracle_labels(ds, episode, domain, args.check_oracle)
            agreement = label_agreement(labels, oracle, domain, args.tolerance)
            verdict = "ok" if agreement.ok else f"{len(agreement.outside_tolerance)} errors"
            print(
                f"episode {episode}: {agreement.mismatched_steps}/{agreement.frames} steps "
                f"differ from the oracle, {verdict} beyond +-{args.tolerance} frames"
                + (f", first {agreement.outside_tolerance[:3]}" if not agreement.ok else "")
            )
            status = status or (0 if agreement.ok else 1)
    if args.output:
        names = list(skills) if skills else None
        write_labelled_dataset(
            ds,
            domain,
            labelling,
            args.output,
            skills=names,
            labels_feature=args.labels_feature,
            video=_video(args),
        )
        print(f"wrote labelled dataset {args.output}")
    return status


def _segment(args) -> int:
    domain, ds = domain_from_args(args), LeRobotDataset(args.dataset)
    skills = skills_from_args(args, domain)
    labelling = label_episodes(
        ds, domain, _annotation(args, ds, domain), skills, args.min_hold, args.interruption_frames
    )
    _summary(ds, labelling)
    video = _video(args)
    roots = write_skill_datasets(
        ds,
        domain,
        labelling,
        args.output_dir,
        skills=list(skills),
        labels_feature=args.labels_feature,
        video=video,
        keep_after=args.keep_after,
    )
    for skill in skills:
        segments = [s for segs in labelling.segments.values() for s in segs if s.skill == skill]
        frames = sum(s.end - s.start + 1 for s in segments)
        where = roots.get(skill, "no dataset")
        print(f"{skill}: {len(segments)} segment(s), {frames} frames -> {where}")
    if args.labelled_output:
        write_labelled_dataset(
            ds,
            domain,
            labelling,
            args.labelled_output,
            skills=list(skills),
            labels_feature=args.labels_feature,
            video=video,
        )
        print(f"wrote labelled dataset {args.labelled_output}")
    return 0
