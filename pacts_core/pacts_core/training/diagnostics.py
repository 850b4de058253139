"""Which generated channels a diffusion skill has learned: its training loss per channel.

The mean loss hides a skill that fits its hand targets and ignores its phase: an epsilon-
predicting DDPM can denoise a binary channel (a gripper command, a belief) from the noisy
sample alone and leave that channel's conditioning on the observation unlearned.
"""

import tempfile
from pathlib import Path

import numpy as np
import torch

from pacts_core.checkpoint import read_checkpoint
from pacts_core.models.policies import labels_to_signed, loss_weights
from pacts_core.training.config import RunConfig
from pacts_core.training.trainer import Trainer


def channel_losses(
    trainer: Trainer, batches: int = 8, batch_size: int = 256, seed: int = 0
) -> dict[str, float]:
    """The objective's loss per channel [actions | beliefs] over seeded batches of the trainer's
    dataset (padding masked as in training), by channel name."""
    policy = trainer.policy
    if not hasattr(policy, "objective"):
        raise ValueError(f"{type(policy).__name__} generates no channels (predicate_only?)")
    beliefs = policy.channels > policy.action_dim  # a multitask head gives beliefs, not generated
    names = list(trainer.metadata["action_names"])
    if beliefs:
        names += list(policy.config.predicate_names)
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    total = torch.zeros(len(names))
    weight_sum = torch.zeros(len(names))
    policy.eval()
    with torch.no_grad():
        for _ in range(batches):
            batch = trainer.dataset.__getitems__(
                rng.integers(0, len(trainer.dataset), batch_size).tolist()
            )
            parts = [batch["action"]]
            if beliefs:
                parts.append(labels_to_signed(batch["predicates"]))
            per_element = policy.objective.loss(
                policy.backbone, torch.cat(parts, dim=-1), policy.encode(batch)
            )
            weight = loss_weights(batch, per_element, policy.action_dim)
            total += (per_element * weight).sum(dim=(0, 1))
            weight_sum += weight.sum(dim=(0, 1))
    return {n: float(v) for n, v in zip(names, total / weight_sum.clamp(min=1), strict=True)}


def checkpoint_trainer(path: str | Path, dataset: str | list[str] | None = None) -> Trainer:
    """A trainer holding a checkpoint's weights and normalisers, on its own dataset by default."""
    from pacts_core.training.run import trainer_from_run  # deferred: imports the data stack

    config = read_checkpoint(path)["config"]
    policy = {k: v for k, v in config["policy"].items() if k != "approach"}
    run = RunConfig(
        dataset=dataset or config["dataset"],
        output=tempfile.mkdtemp(prefix="pacts_diagnostics_"),
        approach=config["policy"].get("approach", "pacts"),
        skill=config.get("skill", ""),
        predicate_key=config.get("predicate_key", "observation.predicates"),
        policy=policy,
        representation=config.get("representation") or {},
        init=str(path),
    )
    return trainer_from_run(run)
