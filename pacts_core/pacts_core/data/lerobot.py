"""LeRobot v3.0 datasets read and written with pyarrow, pandas and av (no `lerobot` import).

Layout and field names follow the LeRobot v3.0 format (codebase_version "v3.0");
docs/lerobot.md says what is covered.
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import av
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
# LeRobot matches a decoded frame to its wanted timestamp within this many seconds.
TIMESTAMP_TOLERANCE_S = 1e-4
QUANTILES = {"q01": 0.01, "q10": 0.10, "q50": 0.50, "q90": 0.90, "q99": 0.99}
STAT_KEYS = ("min", "max", "mean", "std", "count", *QUANTILES)
DEFAULT_FEATURES = {
    "timestamp": {"dtype": "float32", "shape": [1], "names": None},
    "frame_index": {"dtype": "int64", "shape": [1], "names": None},
    "episode_index": {"dtype": "int64", "shape": [1], "names": None},
    "index": {"dtype": "int64", "shape": [1], "names": None},
    "task_index": {"dtype": "int64", "shape": [1], "names": None},
}
NUMERIC_DTYPES = {"float32", "float64", "int32", "int64", "bool"}
# Codec names as ffmpeg reports them, written into info.json's video.codec.
CODEC_NAMES = {"libx264": "h264", "libsvtav1": "av1", "libaom-av1": "av1", "mpeg4": "mpeg4"}


class LeRobotFormatError(ValueError):
    """A dataset on disk, or a frame handed to the writer, breaks the LeRobot v3 format."""


@dataclass
class VideoEncoding:
    """How video features are encoded; LeRobot's own default is libsvtav1, crf 30, g 2."""

    codec: str = "libx264"
    crf: int = 23  # 0 with libx264 is lossless in YUV (only the yuv420p conversion loses)
    gop: int = 2  # short GOPs keep random access cheap, as LeRobot does
    pix_fmt: str = "yuv420p"
    preset: str | None = None

    def __post_init__(self) -> None:
        if self.codec not in CODEC_NAMES:
            raise ValueError(
                f"video codec {self.codec!r} not supported; use one of {list(CODEC_NAMES)}"
            )
        if self.codec not in av.codecs_available:
            raise ValueError(f"video codec {self.codec!r} is not built into this PyAV")
        if not 0 <= self.crf <= 63:
            raise ValueError(f"video crf must be in [0, 63], got {self.crf}")
        if self.gop < 1:
            raise ValueError(f"video gop must be >= 1, got {self.gop}")

    def stream_options(self) -> dict[str, str]:
        options = {"g": str(self.gop), "crf": str(self.crf)}
        if self.codec == "libx264" and self.crf == 0:
            options["qp"] = "0"  # crf 0 alone is not lossless in every x264 build
        if self.preset is not None:
            options["preset"] = self.preset
        return options


# --------------------------------------------------------------------------- features


def _validate_features(features: dict[str, dict]) -> dict[str, dict]:
    """Check user features and return them with the default features appended."""
    if not features:
        raise LeRobotFormatError("features must name at least one feature")
    checked: dict[str, dict] = {}
    for key, spec in features.items():
        if key in DEFAULT_FEATURES:
            raise LeRobotFormatError(f"feature {key!r} is a default feature; the writer adds it")
        if not isinstance(spec, dict) or "dtype" not in spec or "shape" not in spec:
            raise LeRobotFormatError(f"feature {key!r} needs 'dtype' and 'shape', got {spec!r}")
        dtype, shape = spec["dtype"], [int(s) for s in spec["shape"]]
        names = spec.get("names")
        if dtype == "video":
            if len(shape) != 3 or shape[2] != 3:
                raise LeRobotFormatError(
                    f"video feature {key!r} needs shape [H, W, 3], got {shape}"
                )
        elif dtype in NUMERIC_DTYPES:
            if len(shape) != 1 or shape[0] < 1:
                raise LeRobotFormatError(f"feature {key!r} needs a 1-D shape [n], got {shape}")
            # A scalar integer feature may list its category labels as names (skill_index).
            categorical = dtype.startswith("int") and shape == [1]
            if isinstance(names, list) and len(names) != shape[0] and not categorical:
                raise LeRobotFormatError(
                    f"feature {key!r} has {len(names)} names for shape {shape}"
                )
        else:
            raise LeRobotFormatError(
                f"feature {key!r} has dtype {dtype!r}; supported: video, {sorted(NUMERIC_DTYPES)}"
            )
        checked[key] = {"dtype": dtype, "shape": shape, "names": names}
    return {**checked, **DEFAULT_FEATURES}


def _video_info(shape: list[int], fps: int, encoding: VideoEncoding) -> dict:
    return {
        "video.height": shape[0],
        "video.width": shape[1],
        "video.codec": CODEC_NAMES[encoding.codec],
        "video.pix_fmt": encoding.pix_fmt,
        "video.is_depth_map": False,
        "video.fps": fps,
        "video.channels": shape[2],
        "has_audio": False,
    }


def _arrow_value_type(dtype: str) -> pa.DataType:
    return {
        "float32": pa.float32(),
        "float64": pa.float64(),
        "int32": pa.int32(),
        "int64": pa.int64(),
        "bool": pa.bool_(),
    }[dtype]


def _hf_feature(spec: dict) -> dict:
    """The `datasets` library's description of one column, stored in the parquet schema."""
    value = {"dtype": spec["dtype"], "_type": "Value"}
    if spec["shape"] == [1]:
        return value
    return {"feature": value, "length": spec["shape"][0], "_type": "Sequence"}


# --------------------------------------------------------------------------- stats


def compute_stats(values: np.ndarray) -> dict[str, np.ndarray]:
    """Stats over axis 0 of a [T, ...] array, in LeRobot's keys (count as a 1-element array)."""
    values = np.asarray(values, dtype=np.float64)
    stats = {
        "min": values.min(axis=0),
        "max": values.max(axis=0),
        "mean": values.mean(axis=0),
        "std": values.std(axis=0),
        "count": np.array([values.shape[0]], dtype=np.int64),
    }
    quantiles = np.quantile(values, list(QUANTILES.values()), axis=0)  # one partition for all
    stats.update(zip(QUANTILES, quantiles, strict=True))
    return stats


def _image_stats(frames: np.ndarray) -> dict[str, np.ndarray]:
    """Per-channel stats of uint8 [T, H, W, C] frames in [0, 1], shaped (C, 1, 1) like LeRobot.

    Computed exactly over all frames from 256-bin histograms (uint8 pixels take only 256
    values), which costs one pass instead of a sort per quantile; count = frames."""
    channels = frames.shape[-1]
    pixels = frames.reshape(-1, channels)
    total = len(pixels)
    levels = np.arange(256, dtype=np.float64)
    out: dict[str, list[float]] = {k: [] for k in STAT_KEYS if k != "count"}
    for c in range(channels):
        counts = np.bincount(pixels[:, c], minlength=256).astype(np.float64)
        present = np.flatnonzero(counts)
        mean = counts @ levels / total
        out["min"].append(levels[present[0]])
        out["max"].append(levels[present[-1]])
        out["mean"].append(mean)
        out["std"].append(np.sqrt(max(counts @ (levels - mean) ** 2 / total, 0.0)))
        cumulative = np.cumsum(counts)
        for name, q in QUANTILES.items():
            # np.quantile's default (linear) rule on the sorted pixels, read off the histogram.
            position = q * (total - 1)
            low, high = np.floor(position), np.ceil(position)
            below = levels[np.searchsorted(cumulative, low, side="right")]
            above = levels[np.searchsorted(cumulative, high, side="right")]
            out[name].append(below + (position - low) * (above - below))
    stats = {k: np.asarray(v).reshape(-1, 1, 1) / 255.0 for k, v in out.items()}
    stats["count"] = np.array([len(frames)], dtype=np.int64)
    return stats


def aggregate_stats(per_episode: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Pool episode stats: exact min/max/mean/std; quantiles as count-weighted means."""
    counts = np.array([s["count"][0] for s in per_episode], dtype=np.float64)
    weights = (counts / counts.sum()).reshape(-1, *([1] * np.ndim(per_episode[0]["mean"])))
    means = np.stack([s["mean"] for s in per_episode])
    mean = (weights * means).sum(axis=0)
    second = (weights * (np.stack([s["std"] for s in per_episode]) ** 2 + means**2)).sum(axis=0)
    out = {
        "min": np.min(np.stack([s["min"] for s in per_episode]), axis=0),
        "max": np.max(np.stack([s["max"] for s in per_episode]), axis=0),
        "mean": mean,
        "std": np.sqrt(np.maximum(second - mean**2, 0.0)),
        "count": np.array([int(counts.sum())], dtype=np.int64),
    }
    for name in QUANTILES:
        out[name] = (weights * np.stack([s[name] for s in per_episode])).sum(axis=0)
    return out


def _stats_to_json(stats: dict[str, dict[str, np.ndarray]]) -> dict:
    return {f: {k: np.asarray(v).tolist() for k, v in s.items()} for f, s in stats.items()}


# --------------------------------------------------------------------------- writer


class LeRobotWriter:
    """Writes a LeRobot v3.0 dataset frame by frame; nothing appears at `root` before finalize().

    Frames go to a temporary sibling folder; finalize() writes meta and renames it to `root`.
    """

    def __init__(
        self,
        root: str | Path,
        *,
        fps: int,
        robot_type: str,
        features: dict[str, dict],
        video: VideoEncoding | None = None,
    ) -> None:
        self.root = Path(root)
        if self.root.exists():
            raise FileExistsError(f"dataset root {self.root} already exists; pick a new folder")
        if int(fps) != fps or fps <= 0:
            raise ValueError(f"fps must be a positive integer, got {fps}")
        self.fps = int(fps)
        self.robot_type = robot_type
        self.video = video or VideoEncoding()
        self.features = _validate_features(features)
        self.video_keys = [k for k, s in self.features.items() if s["dtype"] == "video"]
        self.user_keys = [k for k in features]
        for key in self.video_keys:
            self.features[key]["info"] = _video_info(
                self.features[key]["shape"], self.fps, self.video
            )
        self.root.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = Path(
            tempfile.mkdtemp(prefix=f".{self.root.name}.partial-", dir=self.root.parent)
        )
        self._tasks: dict[str, int] = {}
        self._pending: dict[str, list[np.ndarray]] = {k: [] for k in self.user_keys}
        self._pending_tasks: list[str] = []
        self._columns: dict[str, list[np.ndarray]] = {
            k: [] for k in self.features if k not in self.video_keys
        }
        self._episodes: list[dict[str, Any]] = []
        self._episode_stats: list[dict[str, dict[str, np.ndarray]]] = []
        self._containers: dict[str, Any] = {}
        self._streams: dict[str, Any] = {}
        self._finalized = False

    # -- context manager: an exception inside the block leaves no partial dataset behind
    def __enter__(self) -> LeRobotWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()
        elif not self._finalized:
            self.finalize()

    @property
    def num_episodes(self) -> int:
        return len(self._episodes)

    def add_frame(self, frame: dict[str, Any], *, task: str) -> None:
        """Buffer one frame of the current episode; every user feature must be present."""
        self._add(frame, task=task, count=None)

    def add_frames(self, frames: dict[str, Any], *, task: str) -> None:
        """Buffer T frames at once: each feature as an array [T, *shape] (faster than add_frame)."""
        lengths = {k: len(v) for k, v in frames.items()}
        if len(set(lengths.values())) > 1:
            raise LeRobotFormatError(f"add_frames got features of different lengths {lengths}")
        self._add(frames, task=task, count=next(iter(lengths.values()), 0))

    def _add(self, frame: dict[str, Any], *, task: str, count: int | None) -> None:
        self._check_open()
        if not isinstance(task, str) or not task:
            raise LeRobotFormatError(f"task must be a non-empty string, got {task!r}")
        unknown = sorted(set(frame) - set(self.user_keys))
        if unknown:
            raise LeRobotFormatError(
                f"unknown feature(s) {unknown} in add_frame; declared: {self.user_keys}"
            )
        missing = [k for k in self.user_keys if k not in frame]
        if missing:
            raise LeRobotFormatError(f"add_frame is missing feature(s) {missing}")
        checked = {k: self._check_value(k, frame[k], count) for k in self.user_keys}
        for key, value in checked.items():
            self._pending[key].append(value if count is not None else value[None])
        self._pending_tasks.extend([task] * (1 if count is None else count))

    def _check_value(self, key: str, value: Any, count: int | None) -> np.ndarray:
        """Validate one frame's value (count None) or a batch [count, *shape]; return a copy."""
        spec = self.features[key]
        array = np.asarray(value)
        leading = () if count is None else (count,)
        expected = leading + tuple(spec["shape"])
        if spec["dtype"] == "video":
            if array.dtype != np.uint8:
                raise LeRobotFormatError(
                    f"feature {key!r}: video frames must be uint8, got {array.dtype}"
                )
        elif spec["shape"] == [1] and array.shape == leading:
            array = array.reshape(expected)
        if array.shape != expected:
            raise LeRobotFormatError(
                f"feature {key!r} has shape {array.shape}, expected {expected}"
            )
        dtype = spec["dtype"]
        if dtype.startswith("float"):
            # bool is accepted: predicate labels arrive as bool and map losslessly to 0/1.
            if not (np.issubdtype(array.dtype, np.number) or array.dtype == np.bool_):
                raise LeRobotFormatError(
                    f"feature {key!r} must be numeric ({dtype}), got {array.dtype}"
                )
            finite = np.isfinite(array)
            if not finite.all():
                bad = np.argwhere(~finite)
                where = (
                    f"element(s) {bad[:, 0].tolist()}"
                    if count is None
                    else f"frame(s) {np.unique(bad[:, 0])[:10].tolist()}"
                )
                raise LeRobotFormatError(f"feature {key!r} has NaN or inf at {where}")
            return array.astype(dtype)
        if dtype.startswith("int"):
            if not np.issubdtype(array.dtype, np.integer) or array.dtype == np.bool_:
                raise LeRobotFormatError(
                    f"feature {key!r} must be integer ({dtype}), got {array.dtype}"
                )
            return array.astype(dtype)
        if dtype == "bool" and array.dtype != np.bool_:
            raise LeRobotFormatError(f"feature {key!r} must be bool, got {array.dtype}")
        return array.copy()

    def save_episode(self) -> int:
        """End the current episode (encode its video, compute its stats); return its index."""
        self._check_open()
        if not self._pending_tasks:
            raise LeRobotFormatError(
                "save_episode() called with no frames added since the last episode"
            )
        index = len(self._episodes)
        length = len(self._pending_tasks)
        start = sum(e["length"] for e in self._episodes)
        for task in self._pending_tasks:
            self._tasks.setdefault(task, len(self._tasks))
        columns: dict[str, np.ndarray] = {
            k: np.concatenate(chunks) for k, chunks in self._pending.items()
        }
        frame_index = np.arange(length, dtype=np.int64)
        columns["timestamp"] = (frame_index / self.fps).astype(np.float32)
        columns["frame_index"] = frame_index
        columns["episode_index"] = np.full(length, index, dtype=np.int64)
        columns["index"] = start + frame_index
        columns["task_index"] = np.array(
            [self._tasks[t] for t in self._pending_tasks], dtype=np.int64
        )
        stats = {}
        for key, values in columns.items():
            if key in self.video_keys:
                stats[key] = _image_stats(values)
                self._encode(key, values, start)
            else:
                stats[key] = compute_stats(values.reshape(length, -1))
                self._columns[key].append(values)
        row: dict[str, Any] = {
            "episode_index": index,
            "tasks": list(dict.fromkeys(self._pending_tasks)),
            "length": length,
            "data/chunk_index": 0,
            "data/file_index": 0,
            "dataset_from_index": start,
            "dataset_to_index": start + length,
        }
        for key in self.video_keys:
            row[f"videos/{key}/chunk_index"] = 0
            row[f"videos/{key}/file_index"] = 0
            row[f"videos/{key}/from_timestamp"] = start / self.fps
            row[f"videos/{key}/to_timestamp"] = (start + length) / self.fps
        row["meta/episodes/chunk_index"] = 0
        row["meta/episodes/file_index"] = 0
        self._episodes.append(row)
        self._episode_stats.append(stats)
        self._pending = {k: [] for k in self.user_keys}
        self._pending_tasks = []
        return index

    def _encode(self, key: str, frames: np.ndarray, start: int) -> None:
        """Append an episode's frames to the key's single mp4; pts = global frame index."""
        if key not in self._containers:
            path = self._tmp / VIDEO_PATH.format(video_key=key, chunk_index=0, file_index=0)
            path.parent.mkdir(parents=True, exist_ok=True)
            container = av.open(str(path), mode="w")
            stream = container.add_stream(
                self.video.codec, rate=self.fps, options=self.video.stream_options()
            )
            stream.height, stream.width = frames.shape[1], frames.shape[2]
            stream.pix_fmt = self.video.pix_fmt
            self._containers[key], self._streams[key] = container, stream
        container, stream = self._containers[key], self._streams[key]
        for offset, image in enumerate(frames):
            frame = av.VideoFrame.from_ndarray(image, format="rgb24")
            frame.pts = start + offset
            frame.time_base = Fraction(1, self.fps)
            for packet in stream.encode(frame):
                container.mux(packet)

    def finalize(self) -> Path:
        """Write data, videos and meta, then move the dataset into place at `root`."""
        self._check_open()
        if self._pending_tasks:
            raise LeRobotFormatError(
                f"{len(self._pending_tasks)} frame(s) not saved: call save_episode() first"
            )
        if not self._episodes:
            raise LeRobotFormatError("finalize() called before any episode was saved")
        for key in self.video_keys:
            container, stream = self._containers.pop(key), self._streams.pop(key)
            for packet in stream.encode():
                container.mux(packet)
            container.close()
        self._write_data()
        self._write_meta()
        if self.root.exists():
            raise FileExistsError(
                f"dataset root {self.root} appeared while writing; data left in {self._tmp}"
            )
        self._tmp.rename(self.root)
        self._finalized = True
        return self.root

    def abort(self) -> None:
        """Drop everything written so far (the temporary folder); `root` is never created."""
        for container in self._containers.values():
            container.close()
        self._containers.clear()
        shutil.rmtree(self._tmp, ignore_errors=True)
        self._finalized = True

    def _check_open(self) -> None:
        if self._finalized:
            raise RuntimeError(f"writer for {self.root} is already finalized or aborted")

    def _write_data(self) -> None:
        arrays, fields = [], []
        for key, chunks in self._columns.items():
            spec = self.features[key]
            values = np.concatenate(chunks)
            value_type = _arrow_value_type(spec["dtype"])
            if spec["shape"] == [1]:
                array = pa.array(values.reshape(-1), type=value_type)
            else:
                flat = pa.array(values.reshape(-1), type=value_type)
                array = pa.FixedSizeListArray.from_arrays(flat, spec["shape"][0])
            arrays.append(array)
            fields.append(pa.field(key, array.type))
        hf = {"info": {"features": {k: _hf_feature(self.features[k]) for k in self._columns}}}
        schema = pa.schema(fields, metadata={"huggingface": json.dumps(hf)})
        path = self._tmp / DATA_PATH.format(chunk_index=0, file_index=0)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.Table.from_arrays(arrays, schema=schema), path)

    def _write_meta(self) -> None:
        meta = self._tmp / "meta"
        meta.mkdir(parents=True, exist_ok=True)
        total_frames = sum(e["length"] for e in self._episodes)
        info = {
            "codebase_version": CODEBASE_VERSION,
            "robot_type": self.robot_type,
            "total_episodes": len(self._episodes),
            "total_frames": total_frames,
            "total_tasks": len(self._tasks),
            "chunks_size": CHUNKS_SIZE,
            "data_files_size_in_mb": 100,
            "video_files_size_in_mb": 200,
            "fps": self.fps,
            "splits": {"train": f"0:{len(self._episodes)}"},
            "data_path": DATA_PATH,
            "video_path": VIDEO_PATH if self.video_keys else None,
            "features": self.features,
        }
        (meta / "info.json").write_text(json.dumps(info, indent=4))
        tasks = pd.DataFrame(
            {"task_index": np.arange(len(self._tasks), dtype=np.int64)},
            index=pd.Index(list(self._tasks), name="task"),
        )
        tasks.to_parquet(meta / "tasks.parquet")
        rows = []
        for row, stats in zip(self._episodes, self._episode_stats, strict=True):
            flat = dict(row)
            for feature, feature_stats in stats.items():
                for name, value in feature_stats.items():
                    flat[f"stats/{feature}/{name}"] = np.asarray(value).tolist()
            rows.append(flat)
        episodes_path = self._tmp / EPISODES_PATH.format(chunk_index=0, file_index=0)
        episodes_path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.Table.from_pylist(rows), episodes_path)
        stats = {}
        for feature in self.features:
            if feature in self.video_keys:
                stats[feature] = aggregate_stats([s[feature] for s in self._episode_stats])
            else:
                # All low-dim rows are in memory, so global quantiles are exact, not pooled.
                values = np.concatenate(self._columns[feature]).reshape(total_frames, -1)
                stats[feature] = compute_stats(values)
        (meta / "stats.json").write_text(json.dumps(_stats_to_json(stats), indent=4))


# --------------------------------------------------------------------------- reader


class LeRobotDataset:
    """Reads a LeRobot v3.0 dataset (ours or LeRobot's) from a local folder."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        info_path = self.root / "meta" / "info.json"
        if not info_path.is_file():
            raise LeRobotFormatError(
                f"{self.root} is not a LeRobot dataset: {info_path} is missing"
            )
        self.info: dict = json.loads(info_path.read_text())
        version = self.info.get("codebase_version")
        if version != CODEBASE_VERSION:
            raise LeRobotFormatError(
                f"{info_path}: codebase_version {version!r}, expected {CODEBASE_VERSION!r}"
            )
        for field in ("fps", "features", "data_path", "total_episodes"):
            if field not in self.info:
                raise LeRobotFormatError(f"{info_path} lacks the field {field!r}")
        self.features: dict[str, dict] = self.info["features"]
        self.fps = self.info["fps"]
        self.video_keys = [k for k, s in self.features.items() if s["dtype"] == "video"]
        self.episodes = self._read_episodes()
        self.tasks = self._read_tasks()
        self._table = self._read_data()
        self._positions = self._row_positions()
        stats_path = self.root / "meta" / "stats.json"
        self.stats: dict | None = (
            json.loads(stats_path.read_text()) if stats_path.is_file() else None
        )
        self._data_frame: pd.DataFrame | None = None

    @property
    def num_episodes(self) -> int:
        return len(self.episodes)

    @property
    def num_frames(self) -> int:
        return self._table.num_rows

    @property
    def data(self) -> pd.DataFrame:
        """All frames as one pandas DataFrame (vector cells are numpy arrays)."""
        if self._data_frame is None:
            self._data_frame = self._table.to_pandas()
        return self._data_frame

    @property
    def table(self) -> pa.Table:
        """All frames as one pyarrow Table, in global index order."""
        return self._table

    def _read_episodes(self) -> pd.DataFrame:
        files = sorted((self.root / "meta" / "episodes").glob("chunk-*/file-*.parquet"))
        if not files:
            raise LeRobotFormatError(f"{self.root}/meta/episodes holds no parquet file")
        episodes = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
        needed = ["episode_index", "tasks", "length", "dataset_from_index", "dataset_to_index"]
        lacking = [c for c in needed if c not in episodes.columns]
        if lacking:
            raise LeRobotFormatError(f"{self.root}/meta/episodes lacks column(s) {lacking}")
        return episodes.sort_values("episode_index").reset_index(drop=True)

    def _read_tasks(self) -> pd.DataFrame:
        path = self.root / "meta" / "tasks.parquet"
        if not path.is_file():
            raise LeRobotFormatError(f"{self.root} is not a LeRobot dataset: {path} is missing")
        tasks = pd.read_parquet(path)
        if "task" in tasks.columns:  # some writers keep the task string as a column
            tasks = tasks.set_index("task")
        return tasks

    def _read_data(self) -> pa.Table:
        if "data/chunk_index" in self.episodes.columns:
            pairs = self.episodes[["data/chunk_index", "data/file_index"]].drop_duplicates()
            paths = [
                self.root / self.info["data_path"].format(chunk_index=int(c), file_index=int(f))
                for c, f in pairs.itertuples(index=False)
            ]
        else:
            paths = sorted((self.root / "data").glob("chunk-*/file-*.parquet"))
        for path in paths:
            if not path.is_file():
                raise LeRobotFormatError(f"data file {path} is missing")
        table = pa.concat_tables([pq.read_table(p) for p in paths])
        lacking = [
            k
            for k, s in self.features.items()
            if s["dtype"] != "video" and k not in table.column_names
        ]
        if lacking:
            raise LeRobotFormatError(f"data files of {self.root} lack the column(s) {lacking}")
        return table

    def _row_positions(self) -> np.ndarray:
        """Row position of each global index (files may be stored in any order)."""
        index = self._table.column("index").to_numpy()
        positions = np.empty(int(index.max()) + 1, dtype=np.int64)
        positions[index] = np.arange(len(index))
        return positions

    def _episode_row(self, episode: int) -> pd.Series:
        if not 0 <= episode < self.num_episodes:
            raise IndexError(f"episode {episode} out of range: the dataset has {self.num_episodes}")
        return self.episodes.iloc[episode]

    def episode_rows(self, episode: int) -> np.ndarray:
        """Row positions in `table` of the frames of an episode."""
        row = self._episode_row(episode)
        return self._positions[int(row["dataset_from_index"]) : int(row["dataset_to_index"])]

    def column(self, key: str, rows: np.ndarray | None = None) -> np.ndarray:
        """A non-video feature as numpy: [T] for shape-[1] columns, [T, n] for vectors."""
        if key not in self._table.column_names:
            raise KeyError(f"unknown feature {key!r}; the data has {self._table.column_names}")
        column = self._table.column(key)
        if rows is not None:
            column = column.take(pa.array(rows))
        column = column.combine_chunks()
        if pa.types.is_fixed_size_list(column.type) or pa.types.is_list(column.type):
            width = self.features[key]["shape"][0]
            return column.flatten().to_numpy(zero_copy_only=False).reshape(len(column), width)
        return column.to_numpy(zero_copy_only=False)

    def episode(self, episode: int) -> dict[str, np.ndarray]:
        """All non-video features of an episode: [T, n] for vectors ([T, 1] for a user feature of
        shape [1]); the default features (timestamp, frame_index, ...) as [T]."""
        rows = self.episode_rows(episode)
        out = {}
        for key, spec in self.features.items():
            if spec["dtype"] not in NUMERIC_DTYPES:
                continue
            values = self.column(key, rows)
            if key not in DEFAULT_FEATURES and values.ndim == 1:
                values = values.reshape(-1, 1)
            out[key] = values
        return out

    def episode_stats(self, episode: int) -> dict[str, dict[str, np.ndarray]]:
        """The per-episode stats columns as {feature: {stat: array}} (nested lists restored)."""
        row = self._episode_row(episode)
        stats: dict[str, dict[str, np.ndarray]] = {}
        for column, value in row.items():
            if isinstance(column, str) and column.startswith("stats/"):
                feature, name = column[len("stats/") :].rsplit("/", 1)
                stats.setdefault(feature, {})[name] = _nested_array(value)
        return stats

    def tasks_of(self, episode: int) -> list[str]:
        return [str(t) for t in self._episode_row(episode)["tasks"]]

    def frames(self, episode: int, key: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Decoded video frames start..stop-1 of an episode (all by default), uint8 [T, H, W, 3]."""
        if key not in self.video_keys:
            raise KeyError(f"{key!r} is not a video feature; video features: {self.video_keys}")
        row = self._episode_row(episode)
        path = self.root / self.info["video_path"].format(
            video_key=key,
            chunk_index=int(row[f"videos/{key}/chunk_index"]),
            file_index=int(row[f"videos/{key}/file_index"]),
        )
        if not path.is_file():
            raise LeRobotFormatError(f"video file {path} is missing")
        offset = float(row[f"videos/{key}/from_timestamp"])
        rows = self.episode_rows(episode)[start:stop]
        if len(rows) == 0:
            raise IndexError(f"episode {episode} has no frames in [{start}, {stop})")
        wanted = offset + self.column("timestamp", rows).astype(np.float64)
        return decode_frames(path, wanted)


def _nested_array(value: Any) -> np.ndarray:
    """pandas reads nested list cells as object arrays of arrays; stack them back."""
    array = np.asarray(value)
    if array.dtype == object:
        return np.stack([_nested_array(v) for v in array])
    return array


def _nearest(sorted_times: np.ndarray, t: float) -> int:
    """Index of the element of an increasing array closest to t."""
    i = int(np.searchsorted(sorted_times, t))
    if i == len(sorted_times) or (i > 0 and t - sorted_times[i - 1] < sorted_times[i] - t):
        return i - 1
    return i


def decode_frames(path: Path, timestamps: np.ndarray) -> np.ndarray:
    """Frames of an mp4 at the given increasing times (s), each matched within
    TIMESTAMP_TOLERANCE_S."""
    found: dict[int, np.ndarray] = {}
    last = float(timestamps.max())
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        first = float(timestamps.min())
        container.seek(
            max(int(math.floor(first / stream.time_base)), 0), stream=stream, backward=True
        )
        for frame in container.decode(stream):
            t = float(frame.pts * stream.time_base)
            if t > last + TIMESTAMP_TOLERANCE_S:
                break
            nearest = _nearest(timestamps, t)
            if abs(timestamps[nearest] - t) <= TIMESTAMP_TOLERANCE_S:
                found[nearest] = frame.to_ndarray(format="rgb24")
    missing = [float(timestamps[i]) for i in range(len(timestamps)) if i not in found]
    if missing:
        raise LeRobotFormatError(
            f"{path}: no frame within {TIMESTAMP_TOLERANCE_S} s of {len(missing)} timestamp(s), "
            f"first {missing[:3]}"
        )
    return np.stack([found[i] for i in range(len(timestamps))])
