"""Checkpoints: round trip, resume, and the errors a broken checkpoint or observation gives."""

import json

import numpy as np
import pytest
import torch
from pacts_core.checkpoint import CheckpointError
from pacts_core.inference import ObservationError, load_policy
from policy_fixtures import tiny_trainer

OBS = np.zeros((2, 2), dtype=np.float32)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    trainer = tiny_trainer(tmp_path_factory.mktemp("run"), steps=12)
    trainer.fit()
    return trainer.output / "last"


def test_round_trip_gives_identical_samples_for_a_fixed_seed(checkpoint, tmp_path):
    a = load_policy(checkpoint)
    b = load_policy(checkpoint)
    actions_a, beliefs_a = a.sample(OBS, seed=5)
    actions_b, beliefs_b = b.sample(OBS, seed=5)
    assert np.array_equal(actions_a, actions_b) and np.array_equal(beliefs_a, beliefs_b)
    assert actions_a.shape == (16, 2) and beliefs_a.shape == (16, 2)
    assert a.skill == "reach" and a.predicate_names == ["(at left)", "(at right)"]
    assert a.state_names == ["x", "y"]


@pytest.fixture(scope="module")
def factored_checkpoint(tmp_path_factory):
    """A PACTS run whose beliefs follow the actions, read through an encoder of their own."""
    trainer = tiny_trainer(tmp_path_factory.mktemp("factored"), steps=4, policy_fields={
        "beliefs_follow_actions": True, "belief_encoder": True})
    trainer.fit()
    return trainer.output / "last"


@pytest.mark.parametrize("which", ["checkpoint", "factored_checkpoint"])
def test_batched_sampling_matches_shapes_and_traced_backbone_matches_eager(which, request):
    checkpoint = request.getfixturevalue(which)
    eager = load_policy(checkpoint)
    traced = load_policy(checkpoint, compile="trace")
    for obs in (OBS, np.zeros((3, 2, 2), np.float32)):
        ea, eb = eager.sample(obs, seed=1)
        ta, tb = traced.sample(obs, seed=1)
        np.testing.assert_allclose(ea, ta, atol=1e-5)  # TorchScript may reorder float ops
        np.testing.assert_allclose(eb, tb, atol=1e-5)
    assert ea.shape == (3, 16, 2) and eb.shape == (3, 16, 2)


def test_belief_samples_average_the_beliefs_of_copies_and_act_on_the_first(factored_checkpoint):
    policy = load_policy(factored_checkpoint)
    obs = np.stack([OBS, OBS + 0.5])  # two observations, 3 copies of each
    copies = np.repeat(obs, 3, axis=0)
    direct_actions, direct_beliefs = policy.sample(copies, seed=4)
    policy.set_belief_samples(3)
    actions, beliefs = policy.sample(obs, seed=4)
    assert actions.shape == (2, 16, 2) and beliefs.shape == (2, 16, 2)
    np.testing.assert_allclose(actions, direct_actions[[0, 3]], atol=1e-6)
    np.testing.assert_allclose(beliefs, direct_beliefs.reshape(2, 3, 16, 2).mean(1), atol=1e-6)
    assert not np.allclose(beliefs[0], direct_beliefs[0])  # the copies' beliefs differ
    single_actions, single_beliefs = policy.sample(OBS, seed=4)
    assert single_actions.shape == (16, 2) and single_beliefs.shape == (16, 2)
    with pytest.raises(ValueError, match="belief_samples must be >= 1"):
        policy.set_belief_samples(0)


def test_resume_continues_the_same_run(tmp_path):
    straight = tiny_trainer(tmp_path / "straight", steps=16)
    straight.fit()
    first = tiny_trainer(tmp_path / "split", steps=16)
    first.fit(stop_at=8)
    resumed = tiny_trainer(tmp_path / "split", steps=16)
    resumed.resume(tmp_path / "split" / "last")
    assert resumed.step == 8
    resumed.fit()
    for (name, a), b in zip(
        straight.policy.state_dict().items(), resumed.policy.state_dict().values(), strict=True
    ):
        assert torch.equal(a, b), name
    for a, b in zip(
        straight.ema.state_dict().values(), resumed.ema.state_dict().values(), strict=True
    ):
        assert torch.equal(a, b)


def test_periodic_checkpoints_are_kept(tmp_path):
    trainer = tiny_trainer(tmp_path, steps=10, checkpoint_every=5)
    trainer.fit()
    names = sorted(p.name for p in (tmp_path / "checkpoints").iterdir())
    assert names == ["step_0000005", "step_0000010"]
    assert json.loads((tmp_path / "last" / "config.json").read_text())["step"] == 10
    assert not list(tmp_path.glob(".*"))  # no temp dirs left behind


def test_missing_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(CheckpointError, match="no checkpoint at"):
        load_policy(tmp_path / "nowhere")


@pytest.mark.parametrize(
    "damage,match",
    [
        ("model.safetensors", "corrupt: .*model.safetensors"),
        ("config.json", "corrupt: .*config.json"),
        ("normalizer.safetensors", "corrupt: .*normalizer.safetensors"),
    ],
)
def test_corrupt_checkpoint_files_are_named(checkpoint, tmp_path, damage, match):
    import shutil

    broken = tmp_path / "broken"
    shutil.copytree(checkpoint, broken)
    (broken / damage).write_bytes(b"\x00garbage" * 10)
    with pytest.raises(CheckpointError, match=match):
        load_policy(broken)


def test_missing_weights_and_mismatched_config_are_named(checkpoint, tmp_path):
    import shutil

    broken = tmp_path / "missing"
    shutil.copytree(checkpoint, broken)
    (broken / "model.safetensors").unlink()
    with pytest.raises(CheckpointError, match="missing: .*model.safetensors"):
        load_policy(broken)
    wrong = tmp_path / "wrong"
    shutil.copytree(checkpoint, wrong)
    config = json.loads((wrong / "config.json").read_text())
    config["policy"]["backbone"]["down_dims"] = [64, 128]
    (wrong / "config.json").write_text(json.dumps(config))
    with pytest.raises(CheckpointError, match="do not fit its config"):
        load_policy(wrong)


@pytest.mark.parametrize(
    "obs,match",
    [
        (np.full((2, 2), np.nan, np.float32), "NaN"),
        (np.zeros((3, 2), np.float32), r"shape \(2, 2\)"),
        (np.zeros((2, 5), np.float32), r"shape \(2, 2\)"),
        (np.zeros(4, np.float32), r"got \(4,\)"),
    ],
)
def test_bad_observations_are_refused(checkpoint, obs, match):
    policy = load_policy(checkpoint)
    with pytest.raises(ObservationError, match=match):
        policy.sample(obs)
    policy.sample(OBS)  # still serves good input
