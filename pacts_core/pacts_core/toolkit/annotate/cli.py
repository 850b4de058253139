"""`pacts annotate`: the keyframe annotation page, served on 127.0.0.1 until Ctrl-C."""

from __future__ import annotations

import argparse
import logging
import socket
import sys
from pathlib import Path

from pacts_core.data.lerobot import LeRobotFormatError
from pacts_core.toolkit.annotation import AnnotationError
from pacts_core.toolkit.cli import add_dataset_arguments, add_segmentation_arguments
from pacts_core.toolkit.labels import ORACLE_FEATURE

log = logging.getLogger("pacts.annotate")


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "annotate",
        help="mark predicate keyframes on demonstrations in the browser",
        description="Serve a local page to mark keyframes of the PDDL's ground atoms on a "
        "LeRobot v3 dataset. Every change is saved to the keyframes YAML that "
        "`pacts label --annotations` reads; the dataset is only read.",
    )
    add_dataset_arguments(parser)
    add_segmentation_arguments(parser)
    parser.add_argument(
        "--keyframes",
        type=Path,
        help="keyframe YAML, read if it exists and written on every change "
        "(default: <dataset folder name>.keyframes.yaml in the current folder)",
    )
    parser.add_argument("--port", type=int, default=8765, help="port on 127.0.0.1 (0: any free)")
    parser.add_argument(
        "--oracle", default=ORACLE_FEATURE, help="oracle feature shown beside the labels"
    )
    parser.add_argument("--output-dir", type=Path, help="where Export writes per-skill datasets")
    parser.add_argument("--labelled-output", type=Path, help="Export also writes a labelled copy")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import uvicorn  # imported here: the other pacts verbs do not pay for the web stack

    from pacts_core.toolkit.annotate.server import create_app
    from pacts_core.toolkit.annotate.session import AnnotationSession
    from pacts_core.toolkit.cli import domain_from_args, skills_from_args

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    keyframes = args.keyframes or Path(f"{args.dataset.resolve().name}.keyframes.yaml")
    session, error = None, None
    try:
        domain = domain_from_args(args)
        session = AnnotationSession(
            args.dataset,
            domain,
            keyframes,
            skills=skills_from_args(args, domain) if args.skills else None,
            min_hold=args.min_hold,
            interruption_frames=args.interruption_frames,
            oracle_feature=args.oracle,
            output_dir=args.output_dir,
            labelled_output=args.labelled_output,
        )
    except (AnnotationError, LeRobotFormatError, ValueError, FileNotFoundError) as exc:
        error = str(exc)  # served too, so the page says what is wrong; nothing is written
        log.error("%s", error)
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        listener.bind(("127.0.0.1", args.port))
        listener.listen(128)  # now: a client may connect before uvicorn starts
    except OSError as exc:
        print(
            f"pacts annotate: error: cannot listen on 127.0.0.1:{args.port}: {exc}", file=sys.stderr
        )
        return 2
    port = listener.getsockname()[1]
    if session is not None:
        print(f"keyframes: {keyframes.resolve()} (saved on every change)")
    print(f"annotation page: http://127.0.0.1:{port}/  (Ctrl-C stops)", flush=True)
    config = uvicorn.Config(create_app(session, error), log_level="warning", lifespan="off")
    try:
        uvicorn.Server(config).run(sockets=[listener])
    except KeyboardInterrupt:  # uvicorn re-raises the Ctrl-C it shut down on
        pass
    print("pacts annotate: stopped", flush=True)
    return 0 if session is not None else 2
