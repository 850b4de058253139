"""Small policies and runs shared by the model, checkpoint and training tests."""

from pacts_core.data.episodes import EpisodeSource
from pacts_core.data.synthetic import PREDICATES, bimodal_episodes
from pacts_core.training.config import RunConfig, TrainConfig
from pacts_core.training.run import trainer_from_source

TINY_BACKBONES = {
    "unet": {"kind": "unet", "down_dims": [32, 64]},
    "transformer": {"kind": "transformer", "n_layer": 2, "n_emb": 64},
    "mlp": {"kind": "mlp", "width": 256, "n_blocks": 2, "diffusion_step_embed_dim": 64},
}


def bimodal_source(n_episodes: int = 200, seed: int = 0) -> EpisodeSource:
    return EpisodeSource(
        bimodal_episodes(n_episodes, seed),
        ["x", "y"],
        ["target_x", "target_y"],
        list(PREDICATES),
        ["reach"],
        10.0,
    )


def tiny_run(
    output,
    approach="pacts",
    backbone="unet",
    objective="ddpm",
    steps=20,
    batch_size=32,
    lr=2e-3,
    checkpoint_every=10_000,
    seed=0,
    policy_fields=None,
) -> RunConfig:
    policy = dict(policy_fields or {}) | {
        "horizon": 16,
        "observation": {"n_obs_steps": 2, "state_hidden_dims": [64], "state_feature_dim": 32},
        "backbone": dict(TINY_BACKBONES[backbone]),
        "objective": {"kind": objective, "num_inference_steps": 8},
    }
    if approach in ("multitask", "predicate_only"):
        policy["head_hidden_dims"] = [64, 64]
    return RunConfig(
        dataset="synthetic:bimodal",
        output=str(output),
        approach=approach,
        skill="reach",
        policy=policy,
        train=TrainConfig(
            steps=steps,
            batch_size=batch_size,
            lr=lr,
            warmup_steps=20,
            checkpoint_every=checkpoint_every,
            seed=seed,
        ),
    )


def tiny_trainer(output, source=None, **kwargs):
    return trainer_from_source(tiny_run(output, **kwargs), source or bimodal_source(40))
