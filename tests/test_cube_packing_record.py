"""`pacts record-demos --env cube_packing`: the dataset reads back and matches the env replayed."""

import json

import gymnasium as gym
import numpy as np
import pytest
from pacts_core.cli import main as pacts
from pacts_core.data.lerobot import LeRobotDataset
from sim_bridge.envs.cube_packing_scene import START_XY

# Importing sim_bridge registers the gymnasium ids.
from sim_bridge.experts.cube_packing import TASK, record_cube_packing
from sim_bridge.experts.demo_writer import CAMERA_KEY

SEED = 11


@pytest.fixture(scope="module")
def camera_dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("record") / "demos"
    argv = ["record-demos", "--env", "cube_packing", "--out", str(root), "--episodes", "2"]
    assert pacts([*argv, "--seed", str(SEED), "--camera"]) == 0
    return LeRobotDataset(root)


def test_dataset_metadata_names_the_env_entries(camera_dataset):
    ds = camera_dataset
    env = gym.make("PACTS/CubePacking-v0").unwrapped
    assert ds.num_episodes == 2 and ds.fps == 20
    assert ds.info["robot_type"] == "cube_packing"
    assert ds.features["observation.state"]["names"] == env.state_names
    assert ds.features["action"]["names"] == env.action_names
    assert ds.features["observation.oracle_predicates"]["names"] == env.predicate_names
    assert ds.features[CAMERA_KEY]["shape"] == [96, 96, 3]
    assert ds.tasks_of(0) == [TASK]
    assert ds.num_frames == sum(len(ds.episode(i)["action"]) for i in range(2))


def test_replaying_the_actions_reproduces_states_oracle_and_camera(camera_dataset):
    env = gym.make("PACTS/CubePacking-v0", obs_type="pixels_state")
    for i in range(camera_dataset.num_episodes):
        episode = camera_dataset.episode(i)
        obs, info = env.reset(seed=SEED + i)  # the expert succeeds on these seeds, none skipped
        states, predicates, pixels = [], [], []
        for action in episode["action"]:
            states.append(obs["state"])
            predicates.append(info["predicates"])
            pixels.append(obs["pixels"])
            obs, _, _, _, info = env.step(action)
        np.testing.assert_array_equal(episode["observation.state"], np.array(states))
        oracle = episode["observation.oracle_predicates"]
        np.testing.assert_array_equal(oracle, np.array(predicates, dtype=np.float32))
        assert info["success"] and oracle[-1, 4:8].all()  # every cube packed by the end
        frames = camera_dataset.frames(i, CAMERA_KEY)
        assert frames.shape == (len(states), 96, 96, 3)
        # h264 at crf 23 on 96 x 96 frames: a few grey levels of error on average.
        error = np.abs(frames.astype(np.int16) - np.array(pixels, dtype=np.int16)).mean()
        assert error < 6.0, error
    env.close()


def test_state_only_recording_has_no_video(tmp_path):
    root = record_cube_packing(tmp_path / "demos", 1, 0, False)
    ds = LeRobotDataset(root)
    assert CAMERA_KEY not in ds.features and ds.num_episodes == 1
    info = json.loads((root / "meta" / "info.json").read_text())
    assert info["total_frames"] == len(ds.episode(0)["action"])


def test_bad_arguments_are_refused(tmp_path, capsys):
    taken = tmp_path / "taken"
    taken.mkdir()
    assert pacts(["record-demos", "--env", "cube_packing", "--out", str(taken)]) == 2
    assert "already exists" in capsys.readouterr().err
    argv = ["record-demos", "--env", "cube_packing", "--out", str(tmp_path / "new")]
    assert pacts([*argv, "--episodes", "0"]) == 2
    assert "--episodes" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # argparse names the valid choices
        pacts(["record-demos", "--env", "pusht", "--out", str(tmp_path / "x")])
    with pytest.raises(ValueError, match="episodes"):
        record_cube_packing(tmp_path / "y", 0, 0, False)
    assert pacts([*argv, "--env-arg", "start_noise_xy"]) == 2
    assert "KEY=VALUE" in capsys.readouterr().err
    assert pacts([*argv, "--env-arg", "start_noise_xy=0.5"]) == 2
    assert "start_noise_xy must lie in" in capsys.readouterr().err
    assert pacts([*argv, "--env-arg", "table_size=1"]) == 2
    assert "table_size" in capsys.readouterr().err
    assert pacts([*argv, "--expert-arg", "execution_noise_xy"]) == 2
    assert "--expert-arg must be KEY=VALUE" in capsys.readouterr().err
    assert pacts([*argv, "--expert-arg", "execution_noise_xy=-1"]) == 2
    assert "execution_noise_xy must be >= 0" in capsys.readouterr().err
    assert pacts([*argv, "--expert-arg", "gripper_colour=1"]) == 2
    assert "gripper_colour" in capsys.readouterr().err
    assert pacts([*argv, "--recorder-arg", "close_barrier_late=0.5"]) == 2  # PushBarrier's only
    assert "close_barrier_late" in capsys.readouterr().err
    assert pacts([*argv, "--expert-arg", "execution_noise_xy=["]) == 2
    assert "not a YAML value" in capsys.readouterr().err
    assert not (tmp_path / "new").exists()


def test_env_arguments_reach_the_recorded_env(tmp_path):
    argv = ["record-demos", "--env", "cube_packing", "--episodes", "1", "--seed", "3"]
    assert pacts([*argv, "--out", str(tmp_path / "wide"), "--env-arg", "start_noise_xy=0.03"]) == 0
    assert pacts([*argv, "--out", str(tmp_path / "default")]) == 0
    wide, default = (LeRobotDataset(tmp_path / n).episode(0)["observation.state"][0]
                     for n in ("wide", "default"))
    # Same seed, so the same uniform draws: +-3 cm doubles each cube's +-1.5 cm start offset.
    env = gym.make("PACTS/CubePacking-v0").unwrapped
    red = env.state_names.index("red_x")
    start = np.array(START_XY["red"])
    np.testing.assert_allclose(wide[red:red + 2] - start, 2 * (default[red:red + 2] - start),
                               atol=1e-6)


def test_expert_arguments_reach_the_expert(tmp_path):
    argv = ["record-demos", "--env", "cube_packing", "--episodes", "1", "--seed", "3"]
    out = tmp_path / "noisy"
    assert pacts([*argv, "--out", str(out), "--expert-arg", "execution_noise_xy=0.01"]) == 0
    episode = LeRobotDataset(out).episode(0)
    # The recorded actions are the expert's commands, not what the env executed: replaying them
    # open loop no longer reproduces the recorded states.
    env = gym.make("PACTS/CubePacking-v0")
    obs, _ = env.reset(seed=3)
    np.testing.assert_array_equal(episode["observation.state"][0], obs)  # seed 3, not a retry
    gap = 0.0
    for state, action in zip(episode["observation.state"], episode["action"], strict=True):
        gap = max(gap, float(np.abs(state - obs).max()))
        obs, *_ = env.step(action)
    env.close()
    assert gap > 1e-3, gap
