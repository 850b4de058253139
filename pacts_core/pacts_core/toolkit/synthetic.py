"""A synthetic monolithic cube-packing dataset like the recorder's, for tests and benchmarks.

Each episode packs the four cubes in a random order. Per cube: approach (gripper empty), carry
((holding c)), place (gripper open on the cube, not yet (packed c)), then (packed c) holds;
the oracle columns follow the simulator's predicate order. The ground-truth completion frame
of every pack is returned, so segmentation can be checked against it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pacts_core.data.lerobot import LeRobotWriter, VideoEncoding

COLORS = ("red", "green", "blue", "yellow")
STATE_NAMES = ["gripper_x", "gripper_y", "gripper_z", "finger_opening"]
ACTION_NAMES = ["target_x", "target_y", "target_z", "gripper_command"]
CUBE_PACKING_DOMAIN = """(define (domain cube_packing)
  (:requirements :strips :typing :negative-preconditions)
  (:types cube)
  (:predicates (holding ?c - cube) (packed ?c - cube) (gripper_empty))
  (:action pack
    :parameters (?c - cube)
    :precondition (and (gripper_empty) (not (packed ?c)))
    :effect (and (packed ?c) (gripper_empty) (not (holding ?c)))))
"""


def predicate_names(colors: tuple[str, ...] = COLORS) -> list[str]:
    """The oracle's columns, in the simulator's order."""
    return (
        [f"(holding {c})" for c in colors] + [f"(packed {c})" for c in colors] + ["(gripper_empty)"]
    )


def cube_packing_problem(colors: tuple[str, ...] = COLORS) -> str:
    packed = " ".join(f"(packed {c})" for c in colors)
    return f"""(define (problem pack_all)
  (:domain cube_packing)
  (:objects {" ".join(colors)} - cube)
  (:init (gripper_empty))
  (:goal (and {packed})))
"""


@dataclass(frozen=True)
class SyntheticEpisode:
    order: tuple[str, ...]  # cubes in packing order
    completions: dict[str, int]  # skill ("pack_red") -> frame where (packed red) first holds
    length: int


def write_pddl(folder: str | Path, colors: tuple[str, ...] = COLORS) -> Path:
    """Write the cube-packing domain.pddl and problem.pddl into folder; return the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "domain.pddl").write_text(CUBE_PACKING_DOMAIN)
    (folder / "problem.pddl").write_text(cube_packing_problem(colors))
    return folder


def _phase_lengths(rng: np.random.Generator, scale: int) -> tuple[int, int, int]:
    approach, carry, place = rng.integers(2, 6, size=3) * scale
    return int(approach), int(carry), int(place)


def write_cube_packing_demo(
    root: str | Path,
    *,
    episodes: int,
    seed: int = 0,
    scale: int = 1,
    image_size: int | None = None,
    tail: int = 3,
    video: VideoEncoding | None = None,
    colors: tuple[str, ...] = COLORS,
) -> list[SyntheticEpisode]:
    """Write a monolithic demo dataset with observation.state, action, oracle predicates and,
    when image_size is given, observation.images.camera. `scale` multiplies phase lengths."""
    rng = np.random.default_rng(seed)
    features = {
        "observation.state": {"dtype": "float32", "shape": [4], "names": STATE_NAMES},
        "action": {"dtype": "float32", "shape": [4], "names": ACTION_NAMES},
        "observation.oracle_predicates": {
            "dtype": "float32",
            "shape": [2 * len(colors) + 1],
            "names": predicate_names(colors),
        },
    }
    if image_size is not None:
        features["observation.images.camera"] = {
            "dtype": "video",
            "shape": [image_size, image_size, 3],
            "names": ["height", "width", "channels"],
        }
    truth = []
    with LeRobotWriter(
        root, fps=20, robot_type="cube_packing", features=features, video=video
    ) as writer:
        for _ in range(episodes):
            order = tuple(str(c) for c in rng.permutation(colors))
            rows, completions = [], {}
            packed: set[str] = set()
            for color in order:
                approach, carry, place = _phase_lengths(rng, scale)
                phases = [(None, approach), (color, carry), (None, place)]
                for holding, count in phases:
                    for _ in range(count):
                        rows.append((holding, frozenset(packed)))
                packed.add(color)
                completions[f"pack_{color}"] = len(rows)
                rows.append((None, frozenset(packed)))
            rows.extend([(None, frozenset(packed))] * tail)
            oracle = np.array(
                [
                    [c == h for c in colors] + [c in p for c in colors] + [h is None]
                    for h, p in rows
                ],
                dtype=np.float32,
            )
            state = np.cumsum(rng.normal(scale=0.01, size=(len(rows), 4)), axis=0)
            columns = {
                "observation.state": state.astype(np.float32),
                "action": np.roll(state, -1, axis=0).astype(np.float32),
                "observation.oracle_predicates": oracle,
            }
            if image_size is not None:
                columns["observation.images.camera"] = _images(rng, len(rows), image_size)
            writer.add_frames(columns, task="pack all cubes")
            writer.save_episode()
            truth.append(SyntheticEpisode(order=order, completions=completions, length=len(rows)))
    return truth


def _images(rng: np.random.Generator, count: int, size: int) -> np.ndarray:
    """Smooth moving gradients: distinct frames that survive lossy coding closely."""
    yy, xx = np.mgrid[0:size, 0:size]
    phase = rng.uniform(0, 2 * np.pi, size=3)
    t = np.arange(count)[:, None, None, None]
    waves = [np.sin(xx / 5.0 + yy / 7.0 + p + 0.3 * t[..., 0]) for p in phase]
    return (127 + 100 * np.stack(waves, axis=-1)).astype(np.uint8)
