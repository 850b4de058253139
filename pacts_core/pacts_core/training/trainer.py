"""The training loop: AdamW, cosine warm-up schedule, EMA, clipping, checkpoints, resume, DDP."""

import json
import os
import random
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
from diffusers.optimization import get_cosine_schedule_with_warmup
from torch.nn.parallel import DistributedDataParallel
from torch.optim.swa_utils import AveragedModel
from tqdm import tqdm

from pacts_core.checkpoint import (
    CheckpointError,
    optimizer_from_flat,
    optimizer_to_flat,
    read_checkpoint,
    write_checkpoint,
)
from pacts_core.data.normalize import MinMaxNormalizer
from pacts_core.data.windows import WindowDataset
from pacts_core.models.configs import PolicyConfig
from pacts_core.models.policies import Policy, make_policy
from pacts_core.training.config import TrainConfig


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def batch_indices(
    num_samples: int, batch_size: int, seed: int, step: int, rank: int, world_size: int
) -> torch.Tensor:
    """A pure function of (seed, step): resume and DDP see exactly the batches of one long run."""
    generator = torch.Generator().manual_seed(seed * 1_000_003 + step)
    indices = torch.randint(num_samples, (batch_size,), generator=generator)
    return indices[rank::world_size]


def ema_average(decay_max: float):
    """A multi-tensor EMA update whose decay ramps up as (1 + n) / (10 + n), capped."""

    def average(
        ema: list[torch.Tensor], current: list[torch.Tensor], num_averaged: torch.Tensor
    ) -> None:
        n = float(num_averaged)
        decay = min(decay_max, (1.0 + n) / (10.0 + n))  # early EMA must not stay stuck at init
        torch._foreach_lerp_(ema, current, 1.0 - decay)

    return average


class Trainer:
    """Trains one policy on one WindowDataset and writes checkpoints under `output`."""

    def __init__(
        self,
        policy_config: PolicyConfig,
        train_config: TrainConfig,
        dataset: WindowDataset,
        normalizers: dict[str, MinMaxNormalizer],
        metadata: dict[str, Any],
        output: str | Path,
    ):
        self.train_config = train_config
        self.dataset = dataset
        self.normalizers = normalizers
        self.metadata = metadata
        self.output = Path(output)
        self.distributed = int(os.environ.get("WORLD_SIZE", "1")) > 1
        if self.distributed and not dist.is_initialized():
            dist.init_process_group("gloo" if not torch.cuda.is_available() else "nccl")
        self.rank = dist.get_rank() if self.distributed else 0
        self.world_size = dist.get_world_size() if self.distributed else 1
        if train_config.batch_size % self.world_size:
            raise ValueError(
                f"batch_size {train_config.batch_size} is not divisible by {self.world_size} ranks"
            )
        seed_everything(train_config.seed)  # same initial weights on every rank
        self.device = torch.device(train_config.torch_device)
        self.policy: Policy = make_policy(policy_config).to(self.device)
        self.model = DistributedDataParallel(self.policy) if self.distributed else self.policy
        self.ema = AveragedModel(
            self.policy, multi_avg_fn=ema_average(train_config.ema_decay), use_buffers=True
        )
        self.optimizer = torch.optim.AdamW(
            self.policy.parameters(),
            lr=train_config.lr,
            betas=train_config.betas,
            weight_decay=train_config.weight_decay,
            foreach=True,
        )
        self.scheduler = get_cosine_schedule_with_warmup(
            self.optimizer, train_config.warmup_steps, train_config.steps
        )
        self.step = 0
        torch.manual_seed(train_config.seed + 7919 * self.rank)  # distinct noise per rank

    def checkpoint_config(self) -> dict[str, Any]:
        return {
            **self.metadata,
            "policy": self.policy.config.to_dict(),
            "train": asdict(self.train_config),
            "step": self.step,
        }

    def normalizer_tensors(self) -> dict[str, torch.Tensor]:
        tensors: dict[str, torch.Tensor] = {}
        for prefix, normalizer in self.normalizers.items():
            tensors.update(normalizer.state_dict(prefix))
        return tensors

    def save(self) -> Path:
        opt_tensors, opt_json = optimizer_to_flat(self.optimizer.state_dict())
        training = {
            "tensors": {
                **{f"model.{k}": v for k, v in self.policy.state_dict().items()},
                **{f"ema.{k}": v for k, v in self.ema.state_dict().items()},
                **opt_tensors,
                "rng.torch": torch.get_rng_state(),
            },
            "json": {
                "optimizer": opt_json,
                "scheduler": self.scheduler.state_dict(),
                "step": self.step,
            },
        }
        kwargs = dict(
            config=self.checkpoint_config(),
            weights=self.ema.module.state_dict(),
            normalizers=self.normalizer_tensors(),
            training=training,
        )
        last = write_checkpoint(self.output / "last", **kwargs)
        if (
            self.step % self.train_config.checkpoint_every == 0
            or self.step == self.train_config.steps
        ):
            write_checkpoint(self.output / "checkpoints" / f"step_{self.step:07d}", **kwargs)
        return last

    def resume(self, path: str | Path) -> list[str]:
        """Loads model, EMA, optimiser, schedule and RNG from `path`; returns a warning for each
        way this run differs from the one that wrote it (the caller decides how to show them)."""
        data = read_checkpoint(path, with_training=True)
        saved = data["config"].get("representation", {})
        if saved != self.metadata.get("representation", {}):
            raise CheckpointError(
                f"{path} was trained with representation {saved}, this run asks for "
                f"{self.metadata.get('representation', {})}: start a new run instead"
            )
        warnings = resume_differences(data["config"], self.metadata, self.train_config)
        tensors, meta = data["training"]["tensors"], data["training"]["json"]
        self.policy.load_state_dict(
            {k[6:]: v for k, v in tensors.items() if k.startswith("model.")}
        )
        self.ema.load_state_dict({k[4:]: v for k, v in tensors.items() if k.startswith("ema.")})
        self.optimizer.load_state_dict(optimizer_from_flat(tensors, meta["optimizer"]))
        self.scheduler.load_state_dict(meta["scheduler"])
        self.step = int(meta["step"])
        torch.set_rng_state(tensors["rng.torch"])
        return warnings

    def load_weights(self, weights: dict[str, torch.Tensor], origin: str | Path) -> None:
        """Starts model and EMA from a checkpoint's (EMA) `weights`, read from `origin`; the
        run's step stays 0."""
        weights = {k: v.float() for k, v in weights.items()}  # exports are float16
        try:
            self.policy.load_state_dict(weights)
        except RuntimeError as exc:
            raise CheckpointError(
                f"init checkpoint {origin} does not fit this run's policy config: {exc}"
            ) from None
        self.ema.module.load_state_dict(weights)

    def train_step(self) -> dict[str, float]:
        cfg = self.train_config
        idx = batch_indices(
            len(self.dataset), cfg.batch_size, cfg.seed, self.step, self.rank, self.world_size
        )
        batch = self.dataset.__getitems__(idx.tolist())
        loss, info = self.model({k: v.to(self.device) for k, v in batch.items()})
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        info["grad_norm"] = float(
            torch.nn.utils.clip_grad_norm_(self.policy.parameters(), cfg.grad_clip)
        )
        self.optimizer.step()
        self.scheduler.step()
        self.ema.update_parameters(self.policy)
        self.step += 1
        return info

    def fit(self, stop_at: int | None = None) -> list[dict[str, float]]:
        """Trains up to `stop_at` (default: the configured steps); returns the per-step losses."""
        end = min(stop_at or self.train_config.steps, self.train_config.steps)
        history = []
        self.policy.train()
        bar = tqdm(
            total=end,
            initial=self.step,
            desc="train",
            disable=self.rank != 0,
            dynamic_ncols=True,
            mininterval=1.0,
        )
        while self.step < end:
            info = self.train_step()
            history.append(info)
            bar.update(1)
            bar.set_postfix(loss=f"{info['loss']:.4f}", lr=f"{self.scheduler.get_last_lr()[0]:.1e}")
            if self.rank == 0 and (
                self.step % self.train_config.checkpoint_every == 0 or self.step == end
            ):
                self.save()
        bar.close()
        if self.rank == 0:
            (self.output / "history.jsonl").parent.mkdir(parents=True, exist_ok=True)
            with open(self.output / "history.jsonl", "a") as f:
                for row in history:
                    f.write(json.dumps(row) + "\n")
        return history


def resume_differences(saved: dict, metadata: dict, train_config: TrainConfig) -> list[str]:
    """What a resumed run changes against the checkpoint's: the schedule's length or the data."""
    warnings = []
    saved_steps = saved.get("train", {}).get("steps")
    if saved_steps is not None and saved_steps != train_config.steps:
        warnings.append(
            f"train.steps {saved_steps} -> {train_config.steps}: the cosine schedule is rebuilt "
            f"for the new length, so the learning rate jumps to its value there"
        )
    if saved.get("dataset") not in (None, metadata.get("dataset")):
        warnings.append(
            f"dataset {saved['dataset']} -> {metadata.get('dataset')}: the normalisers are "
            f"refit to the new data, so the weights see rescaled inputs"
        )
    return warnings
