"""LeRobot v3 reader/writer: round trips, on-disk layout, stats and the errors of bad input."""

import json

import av
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from pacts_core.data.lerobot import (
    LeRobotDataset,
    LeRobotFormatError,
    LeRobotWriter,
    VideoEncoding,
    compute_stats,
)

STATE_NAMES = ["x", "y", "z"]
ACTION_NAMES = ["ax", "ay"]
PREDICATES = ["(holding red)", "(packed red)"]
IMAGE = [32, 48, 3]


def features(with_video: bool = True) -> dict:
    spec = {
        "observation.state": {"dtype": "float32", "shape": [3], "names": STATE_NAMES},
        "action": {"dtype": "float32", "shape": [2], "names": ACTION_NAMES},
        "observation.predicates": {"dtype": "float32", "shape": [2], "names": PREDICATES},
        "gripper": {"dtype": "float32", "shape": [1], "names": ["g"]},
    }
    if with_video:
        spec["observation.images.camera"] = {
            "dtype": "video",
            "shape": IMAGE,
            "names": ["height", "width", "channels"],
        }
    return spec


def smooth_image(rng: np.random.Generator) -> np.ndarray:
    """A low-frequency image: lossy video codecs keep such content close to the source."""
    yy, xx = np.mgrid[0 : IMAGE[0], 0 : IMAGE[1]]
    phase = rng.uniform(0, 2 * np.pi, size=3)
    channels = [127 + 100 * np.sin(xx / 9.0 + yy / 13.0 + p) for p in phase]
    return np.stack(channels, axis=-1).astype(np.uint8)


def make_episodes(seed: int, lengths: list[int]) -> list[dict[str, np.ndarray]]:
    rng = np.random.default_rng(seed)
    episodes = []
    for length in lengths:
        episodes.append(
            {
                "observation.state": rng.normal(size=(length, 3)).astype(np.float32),
                "action": rng.normal(size=(length, 2)).astype(np.float32),
                "observation.predicates": (rng.random((length, 2)) > 0.5).astype(np.float32),
                "gripper": rng.random((length, 1)).astype(np.float32),
                "observation.images.camera": np.stack([smooth_image(rng) for _ in range(length)]),
            }
        )
    return episodes


def write(root, episodes, tasks, video=None, with_video=True) -> None:
    with LeRobotWriter(
        root, fps=20, robot_type="test", features=features(with_video), video=video
    ) as writer:
        for episode, task in zip(episodes, tasks, strict=True):
            for t in range(len(episode["action"])):
                frame = {k: v[t] for k, v in episode.items()}
                if not with_video:
                    frame.pop("observation.images.camera")
                writer.add_frame(frame, task=task)
            writer.save_episode()


def through_yuv420p(image: np.ndarray) -> np.ndarray:
    """What a lossless yuv420p encode gives back: the RGB -> YUV 4:2:0 -> RGB round trip."""
    frame = av.VideoFrame.from_ndarray(image, format="rgb24").reformat(format="yuv420p")
    return frame.to_ndarray(format="rgb24")


@pytest.fixture(scope="module")
def lossless(tmp_path_factory):
    root = tmp_path_factory.mktemp("ds") / "lossless"
    episodes = make_episodes(0, [7, 12, 5])
    write(root, episodes, ["pack red", "pack green", "pack red"], video=VideoEncoding(crf=0))
    return root, episodes


def test_round_trip_low_dim_and_indices(lossless):
    root, episodes = lossless
    ds = LeRobotDataset(root)
    assert ds.num_episodes == 3 and ds.num_frames == 24 and ds.fps == 20
    start = 0
    for i, source in enumerate(episodes):
        got = ds.episode(i)
        for key in ("observation.state", "action", "observation.predicates", "gripper"):
            np.testing.assert_array_equal(got[key], source[key])
        n = len(source["action"])
        np.testing.assert_array_equal(got["frame_index"], np.arange(n))
        np.testing.assert_array_equal(got["episode_index"], np.full(n, i))
        np.testing.assert_array_equal(got["index"], start + np.arange(n))
        np.testing.assert_allclose(got["timestamp"], np.arange(n) / 20, atol=1e-6)  # float32 s
        start += n
    assert [ds.tasks_of(i) for i in range(3)] == [["pack red"], ["pack green"], ["pack red"]]
    assert list(ds.tasks.index) == ["pack red", "pack green"]
    np.testing.assert_array_equal(ds.episode(1)["task_index"], np.ones(12))
    assert len(ds.data) == 24 and list(ds.episodes["length"]) == [7, 12, 5]


def test_lossless_video_frames_equal_the_yuv420p_round_trip(lossless):
    root, episodes = lossless
    ds = LeRobotDataset(root)
    for i, source in enumerate(episodes):
        frames = ds.frames(i, "observation.images.camera")
        expected = np.stack([through_yuv420p(f) for f in source["observation.images.camera"]])
        # crf 0 (qp 0) is lossless in YUV space, so only the colour conversion may differ.
        np.testing.assert_array_equal(frames, expected)


def test_layout_info_and_schema(lossless):
    root, _ = lossless
    info = json.loads((root / "meta" / "info.json").read_text())
    assert info["codebase_version"] == "v3.0"
    for field, value in {
        "total_episodes": 3,
        "total_frames": 24,
        "total_tasks": 2,
        "chunks_size": 1000,
        "splits": {"train": "0:3"},
        "robot_type": "test",
        "fps": 20,
    }.items():
        assert info[field] == value, field
    video = info["features"]["observation.images.camera"]["info"]
    assert video["video.codec"] == "h264" and video["video.pix_fmt"] == "yuv420p"
    assert video["video.height"] == 32 and video["video.width"] == 48
    for key in ("timestamp", "frame_index", "episode_index", "index", "task_index"):
        assert key in info["features"]
    table = pq.read_table(root / "data" / "chunk-000" / "file-000.parquet")
    state_type = table.schema.field("observation.state").type
    assert pa.types.is_fixed_size_list(state_type) and state_type.list_size == 3
    assert state_type.value_type == pa.float32()
    assert str(table.schema.field("gripper").type) == "float"  # shape [1] is a scalar column
    assert "observation.images.camera" not in table.column_names
    hf = json.loads(table.schema.metadata[b"huggingface"])
    assert hf["info"]["features"]["action"]["length"] == 2
    assert (root / "videos/observation.images.camera/chunk-000/file-000.mp4").is_file()
    episodes = pd.read_parquet(root / "meta/episodes/chunk-000/file-000.parquet")
    assert list(episodes["dataset_from_index"]) == [0, 7, 19]
    assert list(episodes["dataset_to_index"]) == [7, 19, 24]
    np.testing.assert_allclose(
        episodes["videos/observation.images.camera/from_timestamp"], [0.0, 0.35, 0.95]
    )
    tasks = pd.read_parquet(root / "meta" / "tasks.parquet")
    assert tasks.loc["pack green", "task_index"] == 1
    assert not list(root.parent.glob(".lossless.partial-*"))  # the temp folder was renamed


def test_stats_equal_numpy(lossless):
    root, episodes = lossless
    ds = LeRobotDataset(root)
    row = ds.episodes.iloc[1]
    state = episodes[1]["observation.state"].astype(np.float64)
    for name, fn in {
        "min": lambda a: a.min(0),
        "max": lambda a: a.max(0),
        "mean": lambda a: a.mean(0),
        "std": lambda a: a.std(0),
        "q10": lambda a: np.quantile(a, 0.1, axis=0),
        "q99": lambda a: np.quantile(a, 0.99, axis=0),
    }.items():
        np.testing.assert_allclose(row[f"stats/observation.state/{name}"], fn(state), rtol=1e-12)
    assert list(row["stats/observation.state/count"]) == [12]
    everything = np.concatenate([e["action"] for e in episodes]).astype(np.float64)
    expected = compute_stats(everything)
    for name, value in ds.stats["action"].items():
        np.testing.assert_allclose(value, expected[name], rtol=1e-12, err_msg=name)
    camera = np.concatenate([e["observation.images.camera"] for e in episodes]) / 255.0
    np.testing.assert_allclose(
        np.ravel(ds.stats["observation.images.camera"]["mean"]), camera.mean((0, 1, 2)), rtol=1e-9
    )
    np.testing.assert_allclose(
        np.ravel(ds.stats["observation.images.camera"]["std"]), camera.std((0, 1, 2)), rtol=1e-9
    )


@pytest.mark.parametrize("codec", ["libx264", "libsvtav1"])
def test_lossy_video_stays_close(tmp_path, codec):
    episodes = make_episodes(1, [6, 4])
    write(tmp_path / "ds", episodes, ["a", "b"], video=VideoEncoding(codec=codec, crf=23))
    ds = LeRobotDataset(tmp_path / "ds")
    assert ds.features["observation.images.camera"]["info"]["video.codec"] == CODEC[codec]
    for i, source in enumerate(episodes):
        frames = ds.frames(i, "observation.images.camera").astype(np.int16)
        error = np.abs(frames - source["observation.images.camera"]).mean()
        # 4:2:0 alone costs ~3 here and crf 23 ~2 more; a neighbouring frame would be ~85 off.
        assert error < 8.0, (codec, i, error)


CODEC = {"libx264": "h264", "libsvtav1": "av1"}


def test_missing_meta_is_named(tmp_path):
    with pytest.raises(LeRobotFormatError, match="info.json is missing"):
        LeRobotDataset(tmp_path)


def test_missing_tasks_is_named(tmp_path):
    write(tmp_path / "ds", make_episodes(2, [3]), ["a"], with_video=False)
    (tmp_path / "ds" / "meta" / "tasks.parquet").unlink()
    with pytest.raises(LeRobotFormatError, match="tasks.parquet is missing"):
        LeRobotDataset(tmp_path / "ds")


def frame_of(episode: dict, t: int = 0) -> dict:
    return {k: v[t] for k, v in episode.items()}


@pytest.fixture
def writer(tmp_path):
    w = LeRobotWriter(tmp_path / "ds", fps=10, robot_type="test", features=features())
    yield w
    w.abort()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda f: f.update({"velocity": np.zeros(3)}), r"unknown feature\(s\) \['velocity'\]"),
        (lambda f: f.pop("action"), r"missing feature\(s\) \['action'\]"),
        (
            lambda f: f.update({"observation.state": np.zeros(4, np.float32)}),
            r"'observation.state' has shape \(4,\), expected \(3,\)",
        ),
        (
            lambda f: f.update({"action": np.array(["a", "b"])}),
            r"'action' must be numeric \(float32\), got <U1",
        ),
        (
            lambda f: f.update({"action": np.array([0.0, np.nan])}),
            r"'action' has NaN or inf at element\(s\) \[1\]",
        ),
        (
            lambda f: f.update({"observation.images.camera": np.zeros(IMAGE, np.float32)}),
            r"'observation.images.camera': video frames must be uint8",
        ),
        (
            lambda f: f.update({"observation.images.camera": np.zeros([32, 32, 3], np.uint8)}),
            r"'observation.images.camera' has shape \(32, 32, 3\), expected \(32, 48, 3\)",
        ),
    ],
)
def test_bad_frames_are_named(writer, change, message):
    frame = frame_of(make_episodes(3, [1])[0])
    change(frame)
    with pytest.raises(LeRobotFormatError, match=message):
        writer.add_frame(frame, task="a")


def test_bool_predicates_and_scalars_are_accepted(writer):
    frame = frame_of(make_episodes(3, [1])[0])
    frame["observation.predicates"] = np.array([True, False])
    frame["gripper"] = 0.5
    writer.add_frame(frame, task="a")
    assert writer.save_episode() == 0


def test_sequence_errors(tmp_path):
    root = tmp_path / "ds"
    w = LeRobotWriter(root, fps=10, robot_type="test", features=features(with_video=False))
    with pytest.raises(LeRobotFormatError, match="no frames added"):
        w.save_episode()
    with pytest.raises(LeRobotFormatError, match="before any episode"):
        w.finalize()
    frame = frame_of(make_episodes(4, [1])[0])
    frame.pop("observation.images.camera")
    w.add_frame(frame, task="a")
    with pytest.raises(LeRobotFormatError, match=r"1 frame\(s\) not saved"):
        w.finalize()
    assert not root.exists()  # nothing appears at root before a successful finalize
    w.abort()
    assert not list(tmp_path.iterdir())
    with pytest.raises(FileExistsError, match="already exists"):
        LeRobotWriter(tmp_path, fps=10, robot_type="test", features=features())


def test_exception_inside_with_leaves_nothing(tmp_path):
    with pytest.raises(RuntimeError, match="recorder crashed"):
        with LeRobotWriter(tmp_path / "ds", fps=10, robot_type="t", features=features()):
            raise RuntimeError("recorder crashed")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"a": {"dtype": "string", "shape": [1]}}, "dtype 'string'"),
        ({"a": {"dtype": "float32", "shape": [2, 2]}}, r"1-D shape \[n\], got \[2, 2\]"),
        ({"a": {"dtype": "float32", "shape": [2], "names": ["x"]}}, "1 names for shape"),
        ({"a": {"dtype": "video", "shape": [8, 8]}}, r"shape \[H, W, 3\]"),
        ({"index": {"dtype": "int64", "shape": [1]}}, "default feature"),
    ],
)
def test_bad_feature_specs_are_named(tmp_path, spec, message):
    with pytest.raises(LeRobotFormatError, match=message):
        LeRobotWriter(tmp_path / "ds", fps=10, robot_type="t", features=spec)
    assert not list(tmp_path.iterdir())


def test_unknown_column_and_video_key_errors(lossless):
    ds = LeRobotDataset(lossless[0])
    with pytest.raises(KeyError, match="unknown feature 'velocity'"):
        ds.column("velocity")
    with pytest.raises(KeyError, match="'action' is not a video feature"):
        ds.frames(0, "action")
    with pytest.raises(IndexError, match="episode 3 out of range"):
        ds.episode(3)


def test_add_frames_batch_equals_frame_by_frame(tmp_path):
    episode = make_episodes(5, [9])[0]
    with LeRobotWriter(tmp_path / "ds", fps=20, robot_type="t", features=features()) as w:
        w.add_frames({k: v[:4] for k, v in episode.items()}, task="a")
        w.add_frames({k: v[4:] for k, v in episode.items()}, task="b")
        w.save_episode()
    ds = LeRobotDataset(tmp_path / "ds")
    np.testing.assert_array_equal(ds.episode(0)["action"], episode["action"])
    np.testing.assert_array_equal(ds.episode(0)["task_index"], [0] * 4 + [1] * 5)
    assert ds.tasks_of(0) == ["a", "b"]


def test_add_frames_names_bad_frames(writer):
    episode = make_episodes(6, [5])[0]
    episode["action"][3, 1] = np.inf
    with pytest.raises(LeRobotFormatError, match=r"'action' has NaN or inf at frame\(s\) \[3\]"):
        writer.add_frames(episode, task="a")
    episode["gripper"] = episode["gripper"][:4]
    with pytest.raises(LeRobotFormatError, match="different lengths"):
        writer.add_frames(episode, task="a")


def test_image_stats_equal_numpy(lossless):
    root, episodes = lossless
    stats = LeRobotDataset(root).episode_stats(2)["observation.images.camera"]
    pixels = episodes[2]["observation.images.camera"].reshape(-1, 3) / 255.0
    for name, expected in {
        "min": pixels.min(0),
        "max": pixels.max(0),
        "mean": pixels.mean(0),
        "std": pixels.std(0),
        **{q: np.quantile(pixels, float(q[1:]) / 100, axis=0) for q in ("q01", "q10", "q50")},
        "q90": np.quantile(pixels, 0.9, axis=0),
        "q99": np.quantile(pixels, 0.99, axis=0),
    }.items():
        assert stats[name].shape == (3, 1, 1)
        np.testing.assert_allclose(stats[name].ravel(), expected, rtol=1e-12, err_msg=name)
    assert list(stats["count"]) == [5]  # frames of the episode
