"""Observation/action representations: the transforms' maths, their use in training windows,
in the checkpoint and in `load_policy(...).sample()`, and the errors for ones that do not fit."""

import numpy as np
import pytest
import torch
from pacts_core.checkpoint import CheckpointError, read_checkpoint, write_checkpoint
from pacts_core.data.normalize import MinMaxNormalizer
from pacts_core.data.transforms import (
    DeltaActions,
    GoalFrame,
    Heading,
    IncrementActions,
    Offset,
    Representation,
    RepresentationError,
)
from pacts_core.data.windows import EpisodeArrays, WindowDataset
from pacts_core.inference import load_policy
from pacts_core.training.run import trainer_from_source
from policy_fixtures import bimodal_source, tiny_run

PUSH_STATE = ["agent_x", "agent_y", "t_x", "t_y", "t_sin", "t_cos", "barrier_open"]
DELTA = {"action": {"kind": "delta", "reference": ["x", "y"]}}


def push_state(agent, block, angle):
    return np.array([*agent, *block, np.sin(angle), np.cos(angle), 1.0], np.float32)


def test_delta_actions_round_trip_against_the_current_state():
    rep = Representation(["x", "y", "v"], 2, action=DeltaActions(("x", "y")))
    state = np.array([[10.0, 20.0, 3.0], [11.0, 22.0, 3.0]], np.float32)  # [B, D], current
    actions = np.array([[[12.0, 20.0], [14.0, 25.0]], [[11.0, 22.0], [0.0, 0.0]]], np.float32)
    encoded = rep.encode_actions(actions, state)
    np.testing.assert_array_equal(encoded[0], [[2.0, 0.0], [4.0, 5.0]])
    np.testing.assert_array_equal(encoded[1], [[0.0, 0.0], [-11.0, -22.0]])
    np.testing.assert_array_equal(rep.decode_actions(encoded, state), actions)


def test_increments_are_steps_from_the_agent_and_sum_back():
    rep = Representation(["x", "y"], 2, action=IncrementActions(("x", "y")))
    state = np.array([[10.0, 20.0]], np.float32)
    actions = np.array([[[12.0, 20.0], [14.0, 25.0], [13.0, 25.0]]], np.float32)
    encoded = rep.encode_actions(actions, state)
    np.testing.assert_array_equal(encoded[0], [[2.0, 0.0], [2.0, 5.0], [-1.0, 0.0]])
    np.testing.assert_allclose(rep.decode_actions(encoded, state), actions)
    assert Representation.from_dict(rep.to_dict(), ["x", "y"], 2).to_dict() == {
        "action": {"kind": "increments", "reference": ["x", "y"]}
    }


def test_a_none_reference_keeps_its_action_channel_absolute():
    rep = Representation.from_dict(
        {"action": {"kind": "delta", "reference": ["x", None]}}, ["x", "v"], 2)
    state = np.array([[10.0, 3.0]], np.float32)
    actions = np.array([[[12.0, 1.0], [9.0, 0.0]]], np.float32)
    encoded = rep.encode_actions(actions, state)
    np.testing.assert_array_equal(encoded[0], [[2.0, 1.0], [-1.0, 0.0]])  # gripper untouched
    np.testing.assert_array_equal(rep.decode_actions(encoded, state), actions)
    assert rep.to_dict() == {"action": {"kind": "delta", "reference": ["x", None]}}
    with pytest.raises(RepresentationError, match="every reference None are absolute"):
        Representation(["x", "v"], 2, action=DeltaActions((None, None)))


def test_offset_is_an_object_seen_from_the_hand():
    names = ["eef_x", "eef_y", "eef_z", "can_x", "can_y", "can_z"]
    rep = Representation.from_dict({"observation": [
        {"kind": "offset", "origin": names[:3], "to": names[3:]}]}, names, 5)
    state = np.array([[0.1, -0.2, 1.0, 0.15, -0.2, 0.86]], np.float32)
    features = rep.state_features(state)
    assert rep.feature_names[6:] == ["can_x_from_eef_x", "can_y_from_eef_y", "can_z_from_eef_z"]
    np.testing.assert_allclose(features[0, 6:], [0.05, 0.0, -0.14], atol=1e-6)
    assert Representation.from_dict(rep.to_dict(), names, 5).to_dict() == rep.to_dict()
    with pytest.raises(RepresentationError, match="as many 'to' as 'origin'"):
        Offset(origin=("eef_x",), to=("can_x", "can_y"))
    with pytest.raises(RepresentationError, match=r"state channel\(s\) \['milk_x'\]"):
        Representation(names, 5, observation=[Offset(("eef_x",), ("milk_x",))])


def test_heading_reads_a_boxs_yaw_modulo_its_symmetry_whatever_the_quaternions_sign():
    names = ["eef_x", "box_qw", "box_qx", "box_qy", "box_qz"]
    rep = Representation.from_dict({"observation": [
        {"kind": "heading", "quaternion": names[1:], "symmetry": 2}]}, names, 5)
    assert rep.feature_names[5:] == ["box_heading2_cos", "box_heading2_sin"]

    def about_z(yaw, sign=1.0):
        return sign * np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])

    yaws = np.array([0.3, 0.3 + np.pi, -1.2])
    signs = (1.0, -1.0, 1.0)
    state = np.array([[0.0, *about_z(y, s)] for y, s in zip(yaws, signs, strict=True)], np.float32)
    features = rep.state_features(state)[:, 5:]
    np.testing.assert_allclose(features[:, 0], np.cos(2 * yaws), atol=1e-6)
    np.testing.assert_allclose(features[:, 1], np.sin(2 * yaws), atol=1e-6)
    # turned by pi (and written with the other sign), the box reads the same
    np.testing.assert_allclose(features[0], features[1], atol=1e-6)
    # a tilt about x does not change the heading
    tilt = np.array([np.cos(0.2), np.sin(0.2), 0.0, 0.0])
    w1, x1, y1, z1 = about_z(-1.2)
    w2, x2, y2, z2 = tilt
    tilted = [w1 * w2 - x1 * x2, w1 * x2 + x1 * w2, z1 * x2, z1 * w2]  # q_z * q_x (y1 = 0)
    np.testing.assert_allclose(rep.state_features(np.array([[0.0, *tilted]]))[0, 5:],
                               features[2], atol=1e-5)
    assert Representation.from_dict(rep.to_dict(), names, 5).to_dict() == rep.to_dict()
    with pytest.raises(RepresentationError, match="4 quaternion channels"):
        Heading(quaternion=("box_qw", "box_qx"))
    with pytest.raises(RepresentationError, match="symmetry must be an int >= 1"):
        Heading(quaternion=tuple(names[1:]), symmetry=0)


def test_goal_frame_is_zero_at_the_goal_and_rotates_with_the_block():
    goal = GoalFrame(block="t", goal=(300.0, 200.0, np.pi / 2))
    rep = Representation(PUSH_STATE, 2, observation=[goal])
    at_goal = rep.state_features(push_state((300.0, 180.0), (300.0, 200.0), np.pi / 2))
    assert rep.feature_names[-6:] == [
        "t_goal_dx",
        "t_goal_dy",
        "t_goal_dsin",
        "t_goal_dcos",
        "agent_in_t_u",
        "agent_in_t_v",
    ]
    np.testing.assert_allclose(at_goal[:7], push_state((300, 180), (300, 200), np.pi / 2))
    # At the goal: no error; the agent 20 px above (-y) a block turned 90 deg lies at u=-20.
    np.testing.assert_allclose(at_goal[7:], [0, 0, 0, 1, -20, 0], atol=1e-4)
    # 10 px to +x of the goal is 10 px along the goal's -v axis when the goal is turned 90 deg.
    off = rep.state_features(push_state((0.0, 0.0), (310.0, 200.0), np.pi / 2 + 0.1))
    np.testing.assert_allclose(off[7:11], [0, -10, np.sin(0.1), np.cos(0.1)], atol=1e-4)


def test_goal_frame_fine_channels_resolve_the_last_pixels():
    """fine=(4 px, 0.05 rad): a 2 px, 0.02 rad error is tanh(0.5), tanh(0.4), far from zero,
    where min-max scaling of the plain channels over a 600 px range leaves it at 0.007."""
    goal = GoalFrame(block="t", goal=(300.0, 200.0, 0.0), fine=[4.0, 0.05])
    rep = Representation(PUSH_STATE, 2, observation=[goal])
    assert rep.feature_names[-3:] == ["t_goal_dx_fine", "t_goal_dy_fine", "t_goal_dtheta_fine"]
    near = rep.state_features(push_state((0.0, 0.0), (302.0, 200.0), 0.02))
    np.testing.assert_allclose(near[-9:-7], [2, 0], atol=1e-4)
    np.testing.assert_allclose(near[-3:], np.tanh([0.5, 0.0, 0.4]), atol=1e-4)
    # The angle wraps: an error of 2 pi - 0.02 is -0.02.
    wrapped = rep.state_features(push_state((0.0, 0.0), (300.0, 200.0), 2 * np.pi - 0.02))
    np.testing.assert_allclose(wrapped[-1], np.tanh(-0.4), atol=1e-4)
    assert Representation.from_dict(rep.to_dict(), PUSH_STATE, 2).to_dict() == rep.to_dict()
    with pytest.raises(RepresentationError, match="fine must be two scales > 0"):
        GoalFrame(block="t", goal=(0.0, 0.0, 0.0), fine=(4.0, 0.0))


def test_representations_name_what_does_not_fit():
    with pytest.raises(RepresentationError, match=r"state channel\(s\) \['q_x'"):
        Representation(PUSH_STATE, 2, observation=[GoalFrame(block="q", goal=(0, 0, 0))])
    with pytest.raises(RepresentationError, match="one reference per action channel"):
        Representation(PUSH_STATE, 2, action=DeltaActions(("agent_x",)))
    with pytest.raises(RepresentationError, match="unknown action transform kind 'polar'"):
        Representation.from_dict({"action": {"kind": "polar"}}, PUSH_STATE, 2)
    with pytest.raises(RepresentationError, match="takes 'observation' and 'action'"):
        Representation.from_dict({"actions": {}}, PUSH_STATE, 2)
    with pytest.raises(RepresentationError, match="goal must be finite"):
        GoalFrame(block="t", goal=(0.0, np.nan, 0.0))
    rep = Representation.from_dict(
        {
            "observation": [{"kind": "goal_frame", "block": "t", "goal": [1.0, 2.0, 0.5]}],
            "action": {"kind": "delta", "reference": ["agent_x", "agent_y"]},
        },
        PUSH_STATE,
        2,
    )
    assert Representation.from_dict(rep.to_dict(), PUSH_STATE, 2).to_dict() == rep.to_dict()
    with pytest.raises(RepresentationError, match="state has 3 channels"):
        rep.state_features(np.zeros((2, 3)))


def test_windows_take_actions_relative_to_the_window_observation():
    t = np.arange(5, dtype=np.float32)[:, None]
    episode = EpisodeArrays(state=t * 10, action=t * 10 + 1)
    identity = MinMaxNormalizer(np.array([-1.0]), np.array([1.0]))
    rep = Representation(["x"], 1, action=DeltaActions(("x",)))
    encode = lambda chunks, frames: rep.encode_actions(chunks, episode.state[frames])  # noqa: E731
    windows = WindowDataset([episode], 2, 3, identity, identity, encode)
    # Frame 1 observes state 10: actions 11, 21, 31 become 1, 11, 21.
    assert windows[1]["action"][:, 0].tolist() == [1.0, 11.0, 21.0]
    assert windows[4]["action"][:, 0].tolist() == [1.0, 1.0, 1.0]  # padded: 41 - 40
    fitted = WindowDataset([episode], 2, 3, identity, None, encode)
    assert fitted.action_normalizer.low.tolist() == [1.0]
    assert fitted.action_normalizer.high.tolist() == [21.0]  # over windows, not frames


def test_a_delta_skill_samples_targets_in_env_units_from_its_checkpoint(tmp_path):
    run = tiny_run(tmp_path / "run", steps=30)
    run.representation = DELTA
    trainer = trainer_from_source(run, bimodal_source(20))
    trainer.fit()
    saved = read_checkpoint(tmp_path / "run" / "last")
    assert saved["config"]["representation"] == {
        "action": {"kind": "delta", "reference": ["x", "y"]}
    }
    policy = load_policy(tmp_path / "run" / "last")
    state = np.array([[0.1, -0.2], [0.15, -0.1]], np.float32)
    actions, _ = policy.sample(state, seed=3)
    # The same sample by hand: network output, unnormalised, plus the current position.
    normalized = policy.state_normalizer.normalize(torch.from_numpy(state[None]))
    raw, _ = policy.policy.sample({"state": normalized}, torch.Generator().manual_seed(3))
    by_hand = policy.action_normalizer.unnormalize(raw)[0].numpy() + state[-1]
    np.testing.assert_allclose(actions, by_hand, atol=1e-5)
    shifted, _ = policy.sample(state + 1.0, seed=3)
    assert not np.allclose(shifted, actions)


def test_resume_refuses_another_representation(tmp_path):
    run = tiny_run(tmp_path / "run", steps=10)
    trainer_from_source(run, bimodal_source(10)).fit()
    run.representation = DELTA
    again = trainer_from_source(run, bimodal_source(10))
    with pytest.raises(CheckpointError, match="trained with representation"):
        again.resume(tmp_path / "run" / "last")


def test_a_checkpoint_whose_representation_names_unknown_state_is_refused(tmp_path):
    run = tiny_run(tmp_path / "run", steps=5)
    run.representation = DELTA
    trainer_from_source(run, bimodal_source(10)).fit()
    data = read_checkpoint(tmp_path / "run" / "last")
    config = {k: v for k, v in data["config"].items() if k != "format"}
    config["representation"] = {"action": {"kind": "delta", "reference": ["x", "speed"]}}
    write_checkpoint(
        tmp_path / "bad", config=config, weights=data["weights"], normalizers=data["normalizers"]
    )
    with pytest.raises(CheckpointError, match=r"representation does not fit.*'speed'"):
        load_policy(tmp_path / "bad")


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_a_policy_on_the_gpu_samples_what_it_samples_on_the_cpu(tmp_path):
    run = tiny_run(tmp_path / "run", steps=5)
    run.representation = DELTA
    trainer_from_source(run, bimodal_source(10)).fit()
    state = np.array([[0.1, -0.2], [0.15, -0.1]], np.float32)
    cpu, _ = load_policy(tmp_path / "run" / "last").sample(state, seed=1)
    gpu_policy = load_policy(tmp_path / "run" / "last", device="cuda")
    gpu_policy.compile("trace")
    gpu, _ = gpu_policy.sample(state, seed=1)
    np.testing.assert_allclose(gpu, cpu, atol=1e-3)
