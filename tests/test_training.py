"""Training: windows, normalisers, loss decrease, `pacts train` on a LeRobot dataset, DDP."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from pacts_core.data.lerobot import LeRobotWriter
from pacts_core.data.normalize import MinMaxNormalizer
from pacts_core.data.windows import EpisodeArrays, WindowDataset
from pacts_core.inference import load_policy
from policy_fixtures import bimodal_source, tiny_trainer

REPO = Path(__file__).resolve().parents[1]


def test_windows_pad_by_repetition_at_episode_ends():
    t = np.arange(5, dtype=np.float32)[:, None]
    episode = EpisodeArrays(state=t, action=t + 100, predicates=(t >= 3).astype(np.float32))
    identity = MinMaxNormalizer(np.array([-1.0]), np.array([1.0]))
    windows = WindowDataset(
        [episode, episode],
        n_obs_steps=2,
        horizon=3,
        state_normalizer=identity,
        action_normalizer=identity,
    )
    assert len(windows) == 10
    first = windows[0]
    assert first["state"][:, 0].tolist() == [0, 0]  # history padded with the first frame
    assert first["action"][:, 0].tolist() == [100, 101, 102]  # x = a_t .. a_{t+H-1}
    assert first["predicates"][:, 0].tolist() == [0, 0, 1]  # z = p_{t+1} .. p_{t+H}
    last = windows[4]
    assert last["state"][:, 0].tolist() == [3, 4]
    assert last["action"][:, 0].tolist() == [104, 104, 104]  # padded with the last frame
    assert windows[5]["state"][:, 0].tolist() == [0, 0]  # second episode does not see the first


def test_windows_mask_what_an_interruption_makes_unlearnable():
    t = np.arange(6, dtype=np.float32)[:, None]
    interrupted = EpisodeArrays(state=t, action=t, predicates=t >= 4, interruption=t[:, 0] >= 4)
    whole = EpisodeArrays(state=t, action=t, predicates=t >= 4)
    identity = MinMaxNormalizer(np.array([-1.0]), np.array([1.0]))
    windows = WindowDataset([interrupted, whole], 2, 3, identity, identity)
    assert not windows[1]["action_is_pad"].any()  # actions 1, 2, 3
    assert windows[2]["action_is_pad"].tolist() == [False, False, True]  # 2, 3, 4
    assert windows[5]["action_is_pad"].tolist() == [True, True, True]  # 5, then 5 repeated
    # Frame 2 cannot foresee frames 4 and 5 (rows 3, 4, 5), frames 4 and 5 see the interruption.
    assert windows[2]["predicates_is_pad"].tolist() == [False, True, True]
    assert not windows[4]["predicates_is_pad"].any()
    assert not windows[9]["action_is_pad"].any() and not windows[9]["predicates_is_pad"].any()
    unmarked = WindowDataset([whole], 2, 3, identity, identity)
    assert "action_is_pad" not in unmarked[0]  # nothing marked: batches stay as they were


def test_windows_give_frames_past_the_skills_end_no_action_loss_and_keep_their_beliefs():
    t = np.arange(6, dtype=np.float32)[:, None]
    kept = EpisodeArrays(state=t, action=t, predicates=t >= 3, after_end=t[:, 0] >= 4)
    identity = MinMaxNormalizer(np.array([-1.0]), np.array([1.0]))
    windows = WindowDataset([kept], 2, 3, identity, identity)
    assert not windows[1]["action_is_pad"].any()  # actions 1, 2, 3
    assert windows[2]["action_is_pad"].tolist() == [False, False, True]  # 2, 3, then 4
    assert windows[4]["action_is_pad"].all()  # a window past the end learns no action
    # The skill's effects hold past its end: every window, from before or after, learns them.
    assert not any("predicates_is_pad" in windows[i] for i in range(6))


def test_normalizer_maps_limits_to_unit_range_and_back():
    values = np.array([[0.0, 5.0, 2.0], [10.0, 5.0, 4.0]], dtype=np.float32)
    norm = MinMaxNormalizer.fit(values)
    mapped = norm.normalize(torch.from_numpy(values))
    assert mapped[:, 0].tolist() == [-1.0, 1.0] and mapped[:, 1].tolist() == [0.0, 0.0]
    assert torch.allclose(norm.unnormalize(mapped), torch.from_numpy(values))


def test_episode_refuses_nan_and_mismatched_lengths():
    with pytest.raises(ValueError, match="NaN"):
        EpisodeArrays(state=np.full((3, 2), np.nan), action=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="action has 2 frames, state has 3"):
        EpisodeArrays(state=np.zeros((3, 2)), action=np.zeros((2, 2)))


@pytest.mark.parametrize("approach", ["pacts", "action_only", "predicate_only", "multitask"])
def test_loss_decreases(tmp_path, approach):
    trainer = tiny_trainer(tmp_path, source=bimodal_source(40), approach=approach, steps=120)
    history = trainer.fit()
    early = np.mean([h["loss"] for h in history[:15]])
    late = np.mean([h["loss"] for h in history[-15:]])
    assert late < 0.6 * early, (early, late)  # a broken gradient path leaves the loss flat


def write_bimodal_dataset(root: Path, episodes: int = 30) -> Path:
    source = bimodal_source(episodes)
    features = {
        "observation.state": {"dtype": "float32", "shape": [2], "names": source.state_names},
        "action": {"dtype": "float32", "shape": [2], "names": source.action_names},
        "observation.predicates": {
            "dtype": "float32",
            "shape": [2],
            "names": source.predicate_names,
        },
    }
    with LeRobotWriter(root, fps=10, robot_type="synthetic", features=features) as writer:
        for episode in source.episodes:
            writer.add_frames(
                {
                    "observation.state": episode.state,
                    "action": episode.action,
                    "observation.predicates": episode.predicates,
                },
                task="reach",
            )
            writer.save_episode()
    return root


def test_pacts_train_cli_on_a_lerobot_dataset_then_resume(tmp_path):
    dataset = write_bimodal_dataset(tmp_path / "data")
    config = tmp_path / "run.yaml"
    config.write_text(
        f"dataset: {dataset}\noutput: {tmp_path / 'run'}\napproach: pacts\n"
        "policy:\n  horizon: 16\n  backbone: {kind: transformer, n_layer: 1, n_emb: 32}\n"
        "  objective: {kind: cfm, num_inference_steps: 4}\n"
        "train: {steps: 6, batch_size: 16, checkpoint_every: 3}\n"
    )
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "pacts_core.cli", "train", "--config", str(config)]
    subprocess.run(cmd, check=True, env=env, capture_output=True)
    resumed = subprocess.run(
        cmd + ["--set", "train.steps=9", "--resume"], check=True, env=env, capture_output=True,
        text=True,
    )
    assert "train.steps 6 -> 9" in resumed.stderr  # the schedule change is announced
    assert "normalisers are refit" not in resumed.stderr  # the same data: no warning
    saved = json.loads((tmp_path / "run" / "last" / "config.json").read_text())
    assert saved["step"] == 9 and saved["skill"] == "reach"
    assert saved["policy"]["backbone"]["kind"] == "transformer"
    policy = load_policy(tmp_path / "run" / "last")
    actions, beliefs = policy.sample(np.zeros((2, 2), np.float32), seed=0)
    assert actions.shape == (16, 2) and beliefs.shape == (16, 2)
    assert policy.predicate_names == ["(at left)", "(at right)"]


def test_a_dataset_list_trains_on_all_episodes_and_refuses_unlike_features(tmp_path):
    from pacts_core.training.config import RunConfig
    from pacts_core.training.run import trainer_from_run

    first = write_bimodal_dataset(tmp_path / "a", episodes=6)
    second = write_bimodal_dataset(tmp_path / "b", episodes=4)
    policy = {"horizon": 16, "backbone": {"kind": "transformer", "n_layer": 1, "n_emb": 32}}
    run = RunConfig(dataset=[str(first), str(second)], output=str(tmp_path / "run"),
                    policy=policy, train={"steps": 1, "batch_size": 4})
    trainer = trainer_from_run(run)
    frames = [len(e.state) for n in (6, 4) for e in bimodal_source(n).episodes]
    assert len(trainer.dataset) == sum(frames)  # one window per frame of both datasets
    assert trainer.metadata["skill"] == "reach"

    renamed = tmp_path / "c"
    source = bimodal_source(3)
    features = {
        "observation.state": {"dtype": "float32", "shape": [2], "names": ["u", "v"]},
        "action": {"dtype": "float32", "shape": [2], "names": source.action_names},
        "observation.predicates": {"dtype": "float32", "shape": [2],
                                   "names": source.predicate_names},
    }
    with LeRobotWriter(renamed, fps=10, robot_type="synthetic", features=features) as writer:
        episode = source.episodes[0]
        writer.add_frames({"observation.state": episode.state, "action": episode.action,
                           "observation.predicates": episode.predicates}, task="reach")
        writer.save_episode()
    run.dataset = [str(first), str(renamed)]
    with pytest.raises(ValueError, match="differs .* in state_names"):
        trainer_from_run(run)


def test_predicates_pick_the_atoms_a_skill_models_and_unknown_ones_are_named(tmp_path):
    from pacts_core.training.config import RunConfig
    from pacts_core.training.run import trainer_from_run

    dataset = write_bimodal_dataset(tmp_path / "a", episodes=4)
    policy = {"horizon": 16, "backbone": {"kind": "transformer", "n_layer": 1, "n_emb": 32}}
    run = RunConfig(dataset=str(dataset), output=str(tmp_path / "run"), policy=policy,
                    predicates=["(at right)"], train={"steps": 1, "batch_size": 4})
    trainer = trainer_from_run(run)
    assert list(trainer.policy.config.predicate_names) == ["(at right)"]
    # row 0 of a frame's window: the label after its action (the next frame's; the last repeats)
    labels = np.concatenate([np.append(e.predicates[1:, 1], e.predicates[-1, 1])
                             for e in bimodal_source(4).episodes])
    windows = trainer.dataset.__getitems__(list(range(len(trainer.dataset))))["predicates"]
    assert windows.shape == (len(labels), 16, 1)
    assert windows[:, 0, 0].numpy().tolist() == labels.tolist()
    run.predicates = ["(at right)", "(at centre)"]
    with pytest.raises(ValueError, match=r"predicates \['\(at centre\)'\] are not in"):
        trainer_from_run(run)
    with pytest.raises(ValueError, match="must list atoms"):
        RunConfig(dataset=str(dataset), output="x", predicates="(at right)")


def test_init_starts_a_fresh_run_from_a_checkpoints_weights(tmp_path):
    from pacts_core.checkpoint import CheckpointError, read_checkpoint
    from pacts_core.training.config import RunConfig
    from pacts_core.training.run import trainer_from_run

    dataset = str(write_bimodal_dataset(tmp_path / "data", episodes=6))
    policy = {"horizon": 16, "backbone": {"kind": "transformer", "n_layer": 1, "n_emb": 32}}
    train = {"steps": 2, "batch_size": 4}
    first = trainer_from_run(RunConfig(dataset=dataset, output=str(tmp_path / "a"),
                                       policy=policy, train=train))
    first.fit()
    saved = read_checkpoint(tmp_path / "a" / "last")["weights"]
    more = str(write_bimodal_dataset(tmp_path / "more", episodes=12))
    tuned = trainer_from_run(RunConfig(dataset=[dataset, more], output=str(tmp_path / "b"),
                                       policy=policy, train=train, init=str(tmp_path / "a/last")))
    for key in ("state", "action"):  # the scale the weights know, not a refit to the new data
        torch.testing.assert_close(tuned.normalizers[key].low, first.normalizers[key].low)
        torch.testing.assert_close(tuned.normalizers[key].high, first.normalizers[key].high)
    union = [e.state for n in (6, 12) for e in bimodal_source(n).episodes]
    refit = MinMaxNormalizer.fit(np.concatenate(union))
    assert not torch.equal(refit.low, first.normalizers["state"].low)  # the check can fail
    assert tuned.step == 0 and tuned.scheduler.last_epoch == 0  # a new schedule
    for name, value in tuned.policy.state_dict().items():
        torch.testing.assert_close(value, saved[name], msg=name)

    wider = {**policy, "backbone": {**policy["backbone"], "n_emb": 64}}
    with pytest.raises(CheckpointError, match="does not fit this run's policy config"):
        trainer_from_run(RunConfig(dataset=dataset, output=str(tmp_path / "c"), policy=wider,
                                   train=train, init=str(tmp_path / "a" / "last")))


def test_channel_losses_read_a_checkpoints_loss_per_action_and_belief(tmp_path):
    from pacts_core.training.config import RunConfig
    from pacts_core.training.diagnostics import channel_losses, checkpoint_trainer
    from pacts_core.training.run import trainer_from_run

    dataset = str(write_bimodal_dataset(tmp_path / "data", episodes=20))
    policy = {"horizon": 16, "backbone": {"kind": "unet", "down_dims": [32, 64]}}
    run = RunConfig(dataset=dataset, output=str(tmp_path / "a"), policy=policy,
                    train={"steps": 150, "batch_size": 32, "lr": 2e-3, "warmup_steps": 10})
    untrained = channel_losses(trainer_from_run(run), batches=4, batch_size=64)
    trainer_from_run(run).fit()
    trained = channel_losses(checkpoint_trainer(tmp_path / "a" / "last"), batches=4,
                             batch_size=64)
    assert list(trained) == ["target_x", "target_y", "(at left)", "(at right)"]
    for name, loss in trained.items():  # every channel learned something the fresh net had not
        assert loss < 0.8 * untrained[name], (name, loss, untrained[name])


def test_train_cli_names_bad_config_keys(tmp_path):
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pacts_core.cli",
            "train",
            "--set",
            "dataset=x",
            "output=y",
            "learning_rate=1",
        ],
        capture_output=True,
        text=True,
    )
    assert result.returncode != 0 and "learning_rate" in result.stderr


def test_ddp_on_two_gloo_processes_keeps_replicas_identical(tmp_path):
    script = tmp_path / "ddp_worker.py"
    script.write_text(
        "import os, sys, torch\n"
        f"sys.path.insert(0, {str(REPO / 'tests')!r})\n"
        "from policy_fixtures import tiny_trainer\n"
        "trainer = tiny_trainer(sys.argv[1], steps=6, batch_size=16)\n"
        "history = trainer.fit()\n"
        "flat = torch.cat([p.detach().flatten() for p in trainer.policy.parameters()])\n"
        "torch.save(flat, os.path.join(sys.argv[1], f'rank{trainer.rank}.pt'))\n"
        "print('world', trainer.world_size)\n"
    )
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "torch.distributed.run",
            "--standalone",
            "--nproc_per_node",
            "2",
            str(script),
            str(tmp_path),
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert "world 2" in result.stdout
    rank0 = torch.load(tmp_path / "rank0.pt", weights_only=True)
    rank1 = torch.load(tmp_path / "rank1.pt", weights_only=True)
    assert torch.equal(rank0, rank1)  # gradients were all-reduced every step
    assert (tmp_path / "last" / "model.safetensors").is_file()  # rank 0 wrote the checkpoint


def test_resume_names_a_changed_dataset():
    from pacts_core.training.config import TrainConfig
    from pacts_core.training.trainer import resume_differences

    saved = {"train": {"steps": 100}, "dataset": "demos/a"}
    assert resume_differences(saved, {"dataset": "demos/a"}, TrainConfig(steps=100)) == []
    (warning,) = resume_differences(saved, {"dataset": "demos/b"}, TrainConfig(steps=100))
    assert "demos/a -> demos/b" in warning and "normalisers are refit" in warning


def test_set_given_twice_keeps_both_lists():
    from pacts_core.cli import build_parser
    from pacts_core.training.cli import load_run_config

    args = build_parser("train").parse_args(
        ["train", "--set", "dataset=d", "output=o", "--set", "representation={action: null}"]
    )
    assert args.set == ["dataset=d", "output=o", "representation={action: null}"]
    run = load_run_config(None, args.set)
    assert (run.dataset, run.output, run.representation) == ("d", "o", {"action": None})


def test_train_device_is_checked_and_auto_picks_what_is_there():
    import torch
    from pacts_core.training.config import TrainConfig

    assert TrainConfig(device="auto").torch_device == (
        "cuda" if torch.cuda.is_available() else "cpu"
    )
    with pytest.raises(ValueError, match="cpu, cuda or auto"):
        TrainConfig(device="tpu")


def test_set_reads_exponents_without_a_dot_as_numbers_and_names_a_wrong_type():
    from pacts_core.training.cli import load_run_config

    run = load_run_config(None, ["dataset=d", "output=o", "train={lr: 3e-4, steps: 10}"])
    assert run.train.lr == 3e-4
    assert load_run_config(None, ["dataset=d", "output=o", "train.lr=1E-3"]).train.lr == 1e-3
    with pytest.raises(ValueError, match=r"TrainConfig.lr must be a number, got 'fast'"):
        load_run_config(None, ["dataset=d", "output=o", "train.lr=fast"])
    with pytest.raises(ValueError, match=r"TrainConfig.steps must be an integer, got 1.5"):
        load_run_config(None, ["dataset=d", "output=o", "train.steps=1.5"])
