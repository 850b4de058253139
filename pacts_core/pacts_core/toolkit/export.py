"""Copy frame spans of a LeRobot dataset into new datasets, with label features added."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pacts_core.data.lerobot import DEFAULT_FEATURES, LeRobotDataset, LeRobotWriter, VideoEncoding
from pacts_core.toolkit.predicates import GroundDomain


def copied_features(ds: LeRobotDataset, replaced: set[str]) -> dict[str, dict]:
    """The input's user features (dtype, shape, names) minus the ones the output replaces."""
    return {
        key: {"dtype": spec["dtype"], "shape": list(spec["shape"]), "names": spec.get("names")}
        for key, spec in ds.features.items()
        if key not in DEFAULT_FEATURES and key not in replaced
    }


def labels_spec(domain: GroundDomain) -> dict:
    return {"dtype": "float32", "shape": [len(domain.atoms)], "names": list(domain.atoms)}


class EpisodeSource:
    """One input episode, read once (videos decoded once) and sliced for every span."""

    def __init__(self, ds: LeRobotDataset, episode: int, keys: list[str]) -> None:
        self.episode = episode
        data = ds.episode(episode)
        self.columns = {k: data[k] for k in keys if k not in ds.video_keys}
        self.columns.update({k: ds.frames(episode, k) for k in keys if k in ds.video_keys})
        task_names = {int(i): str(t) for t, i in ds.tasks["task_index"].items()}
        self.tasks = [task_names[int(i)] for i in data["task_index"]]
        self.length = len(data["frame_index"])

    def copy_span(
        self,
        writer: LeRobotWriter,
        start: int,
        stop: int,
        extra: dict[str, np.ndarray],
        task: str | None = None,
    ) -> None:
        """Append frames [start, stop) plus `extra` columns (already sliced) as one episode.

        task None keeps the input's per-frame tasks."""
        columns = {k: v[start:stop] for k, v in self.columns.items()}
        columns.update(extra)
        if task is not None:
            writer.add_frames(columns, task=task)
        else:  # consecutive runs of one task are added together
            tasks = self.tasks[start:stop]
            edges = [0] + [i for i in range(1, len(tasks)) if tasks[i] != tasks[i - 1]]
            for a, b in zip(edges, [*edges[1:], len(tasks)], strict=True):
                writer.add_frames({k: v[a:b] for k, v in columns.items()}, task=tasks[a])
        writer.save_episode()


def open_writer(
    ds: LeRobotDataset, root: Path, features: dict[str, dict], video: VideoEncoding | None
) -> LeRobotWriter:
    return LeRobotWriter(
        root,
        fps=ds.fps,
        robot_type=ds.info.get("robot_type") or "unknown",
        features=features,
        video=video,
    )
