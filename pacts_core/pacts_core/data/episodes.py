"""Turns a LeRobot v3 dataset into the per-episode arrays the window sampler trains on."""

from dataclasses import dataclass

import numpy as np

from pacts_core.data.windows import EpisodeArrays

INTERRUPTION_KEY = "interruption"  # written by the toolkit for interrupted attempts
AFTER_END_KEY = "after_end"  # written by the toolkit for frames kept past a segment's end


@dataclass
class EpisodeSource:
    """Episodes plus the feature names the checkpoint will carry."""

    episodes: list[EpisodeArrays]
    state_names: list[str]
    action_names: list[str]
    predicate_names: list[str]
    tasks: list[str]
    fps: float


def _names(features: dict, key: str) -> list[str]:
    names = features[key].get("names") or []
    if isinstance(names, dict):  # LeRobot allows {"axes": [...]} as names
        names = next(iter(names.values()), [])
    return [str(n) for n in names]


def _marks(frames: dict, features: dict, key: str) -> np.ndarray | None:
    return np.asarray(frames[key], dtype=bool).reshape(-1) if key in features else None


def load_episodes(
    dataset,
    state_key: str = "observation.state",
    action_key: str = "action",
    predicate_key: str | None = "observation.predicates",
    image_key: str | None = None,
) -> EpisodeSource:
    """dataset: a pacts_core.data.lerobot.LeRobotDataset. Raises naming any missing feature."""
    features = dataset.features
    wanted = [k for k in (state_key, action_key, predicate_key, image_key) if k is not None]
    missing = [k for k in wanted if k not in features]
    if missing:
        raise ValueError(
            f"dataset {getattr(dataset, 'root', '')} lacks features {missing}; "
            f"it has {sorted(features)}"
        )
    episodes, tasks = [], []
    for i in range(dataset.num_episodes):
        frames = dataset.episode(i)
        episodes.append(
            EpisodeArrays(
                state=np.asarray(frames[state_key], dtype=np.float32),
                action=np.asarray(frames[action_key], dtype=np.float32),
                predicates=(
                    np.asarray(frames[predicate_key], dtype=np.float32)
                    if predicate_key is not None
                    else None
                ),
                images=dataset.frames(i, image_key) if image_key is not None else None,
                interruption=_marks(frames, features, INTERRUPTION_KEY),
                after_end=_marks(frames, features, AFTER_END_KEY),
            )
        )
        tasks.extend(t for t in dataset.tasks_of(i) if t not in tasks)
    return EpisodeSource(
        episodes=episodes,
        state_names=_names(features, state_key),
        action_names=_names(features, action_key),
        predicate_names=_names(features, predicate_key) if predicate_key is not None else [],
        tasks=tasks,
        fps=float(dataset.fps),
    )
