"""The imitation checks in scripts/: gate_expert.py's closed-loop run of a regressor (it counts a
policy that stops as stalled) and eval_chunk_error.py's per-step distance to a demonstration."""

import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.inference import load_policy
from sim_bridge.experts.push_barrier import record_push_barrier

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

REPO = Path(__file__).resolve().parents[1]


def script(name: str):
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class Offset(torch.nn.Module):
    """Stands in for a fitted regressor: the same offset from the agent at every state."""

    def __init__(self, offset):
        super().__init__()
        self.offset = torch.tensor(offset, dtype=torch.float32)

    def forward(self, x):
        return self.offset.expand(len(x), 2)


class Shuttle(torch.nn.Module):
    """Stands in for a regressor that never settles: to and fro about agent x = 250 px."""

    def forward(self, x):
        agent_x = x[:, -11]  # the latest frame's first entry (11 entries per frame)
        return torch.stack([torch.where(agent_x < 250.0, 20.0, -20.0), 0.0 * agent_x], dim=1)


def test_a_regressor_that_holds_still_is_counted_as_stalled():
    gates = script("gate_expert")
    env = gym.make("PACTS/PushBarrier-v0", max_episode_steps=1000)
    still = gates.closed_loop(env, Offset([0.0, 0.0]), "t", seed=23_000, frames=1)
    assert still == {"aligned": False, "best": still["best"], "stalled": True}
    moving = gates.closed_loop(env, Shuttle(), "t", seed=23_000, frames=2)
    assert not moving["aligned"] and not moving["stalled"]


def test_a_closed_loop_run_replaces_its_own_rows_and_keeps_other_sizes():
    gates = script("gate_expert")
    first = gates.merge_rows(None, {"t_1_frames_w256_s20000": {"aligned": 6},
                                    "t_2_frames_w256_s20000": {"aligned": 1}}, "small")
    second = gates.merge_rows(first, {"t_1_frames_w256_s20000": {"aligned": 8},
                                      "t_1_frames_w512_s60000": {"aligned": 13}}, "large")
    assert second["rows"] == {
        "t_1_frames_w256_s20000": {"aligned": 8, "command": "large"},
        "t_2_frames_w256_s20000": {"aligned": 1, "command": "small"},
        "t_1_frames_w512_s60000": {"aligned": 13, "command": "large"},
    }


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    root = tmp_path_factory.mktemp("chunk") / "demos"
    return LeRobotDataset(record_push_barrier(root, episodes=2, seed=50_000, camera=False,
                                              start="through"))


def test_chunk_errors_compare_each_sampled_step_with_the_demonstrated_one(demos):
    chunk = script("eval_chunk_error")
    policy = load_policy(REPO / "models" / "push_barrier" / "align_t")
    errors = chunk.chunk_errors(policy, demos, every=25)
    frames = sum(len(range(policy.n_obs_steps - 1, len(demos.episode(i)["action"]) - chunk.STEPS,
                           25)) for i in range(demos.num_episodes))
    assert errors.shape == (frames, chunk.STEPS) and np.isfinite(errors).all()
    assert errors.min() >= 0 and errors.max() < 600  # px inside the 512 px scene


def test_the_belief_probe_reads_the_next_frames_atom_in_the_skills_features(tmp_path):
    """probe_belief_features.frames: one row per frame, 2 frames of the representation's
    features, the label the atom at the next frame (the last one repeated); an atom the
    dataset lacks is refused by name; the scores count every held-out positive once."""
    probe = script("probe_belief_features")
    root = record_push_barrier(tmp_path / "through", episodes=2, seed=50_000, camera=False,
                               start="through", after=3)
    frame = {"observation": [{"kind": "goal_frame", "block": "t", "goal": [400, 120, 0],
                              "fine": [4.0, 0.05]}]}
    ds = LeRobotDataset(root)
    x, y = probe.frames(root, "(aligned t)", frame)
    width = len(ds.features["observation.state"]["names"]) + 9
    assert x.shape == (ds.num_frames, 2 * width) and y.shape == (ds.num_frames,)
    first = ds.episode(0)
    labels = first["observation.predicates"][:, 3]
    np.testing.assert_array_equal(y[: len(labels)], np.r_[labels[1:], labels[-1:]])
    np.testing.assert_array_equal(x[1, :width], x[0, width:])  # frame 0 is frame 1's previous
    with pytest.raises(ValueError, match=r"no atom '\(aligned q\)'"):
        probe.frames(root, "(aligned q)", frame)
    scores = probe.probe((x, y), (x, y), steps=300, seed=0)
    assert scores["tp"] + scores["fn"] == int(y.sum()) and 0.0 <= scores["f1"] <= 1.0
