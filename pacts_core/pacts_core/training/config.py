"""Training configuration: the optimiser loop (TrainConfig) and a whole run (RunConfig)."""

from dataclasses import dataclass, field
from typing import Any

from pacts_core.models.configs import APPROACHES


def require_type(config, name: str, kinds, what: str) -> None:
    value = getattr(config, name)
    if isinstance(value, bool) or not isinstance(value, kinds):
        raise ValueError(f"{type(config).__name__}.{name} must be {what}, got {value!r}")


@dataclass
class TrainConfig:
    """How to optimise."""

    steps: int = 2000
    """Optimiser steps."""
    batch_size: int = 256
    """Global batch size (split across DDP ranks)."""
    lr: float = 3e-4
    """Peak learning rate of AdamW."""
    weight_decay: float = 1e-6
    """AdamW weight decay."""
    betas: tuple[float, float] = (0.95, 0.999)
    """AdamW betas."""
    warmup_steps: int = 100
    """Linear warm-up before the cosine decay."""
    ema_decay: float = 0.999
    """Upper bound of the EMA decay (it ramps up from 0 as (1 + n) / (10 + n))."""
    grad_clip: float = 1.0
    """Max gradient norm."""
    checkpoint_every: int = 500
    """Write a checkpoint every N steps (and at the end)."""
    seed: int = 0
    """Seeds data order, noise and initialisation."""
    device: str = "cpu"
    """cpu, cuda, or auto (cuda where one is present); checkpoints are written on the CPU."""

    def __post_init__(self):
        self.betas = tuple(self.betas)
        for name in ("steps", "batch_size", "checkpoint_every", "warmup_steps"):
            require_type(self, name, int, "an integer")
        for name in ("lr", "weight_decay", "grad_clip", "ema_decay"):
            require_type(self, name, (int, float), "a number")
        for name in ("steps", "batch_size", "checkpoint_every"):
            if getattr(self, name) <= 0:
                raise ValueError(f"TrainConfig.{name} must be > 0, got {getattr(self, name)}")
        if self.lr <= 0 or self.grad_clip <= 0:
            raise ValueError("TrainConfig.lr and grad_clip must be > 0")
        if not 0.0 <= self.ema_decay < 1.0:
            raise ValueError(f"TrainConfig.ema_decay must be in [0, 1), got {self.ema_decay}")
        if self.warmup_steps < 0:
            raise ValueError("TrainConfig.warmup_steps must be >= 0")
        if self.device not in ("cpu", "cuda", "auto"):
            raise ValueError(f"TrainConfig.device must be cpu, cuda or auto, got {self.device!r}")

    @property
    def torch_device(self) -> str:
        if self.device == "auto":
            import torch  # deferred: the config is read by commands that need no torch

            return "cuda" if torch.cuda.is_available() else "cpu"
        return self.device


@dataclass
class RunConfig:
    """One training run: which data, which approach, where to write (the `pacts train` file)."""

    dataset: str | list[str] = ""
    """Path of a LeRobot v3 dataset, or a list of them with the same features (concatenated)."""
    output: str = ""
    """Run directory (checkpoints/ and last/ go under it)."""
    approach: str = "pacts"
    """pacts | action_only | predicate_only | multitask."""
    skill: str = ""
    """Skill name stored in the checkpoint (default: the dataset's single task)."""
    state_key: str = "observation.state"
    """Low-dim state feature."""
    action_key: str = "action"
    """Action feature."""
    predicate_key: str = "observation.predicates"
    """Dense predicate label feature."""
    predicates: list[str] | None = None
    """Atoms the skill models, e.g. its preconditions and effects (default: all the dataset's);
    the planner keeps its last known value of the others."""
    image_key: str | None = None
    """Camera video feature, or None for state-only policies."""
    policy: dict[str, Any] = field(default_factory=dict)
    """PolicyConfig fields; backbone and objective carry a 'kind' (unet|transformer, ddpm|cfm)."""
    train: TrainConfig = field(default_factory=TrainConfig)
    """Optimiser settings."""
    init: str | None = None
    """Checkpoint whose weights and normalisers start a fine-tune (step 0, a new optimiser)."""
    representation: dict[str, Any] = field(default_factory=dict)
    """Observation/action transforms (pacts_core.data.transforms), saved in the checkpoint."""

    def __post_init__(self):
        if isinstance(self.train, dict):
            unknown = sorted(set(self.train) - set(TrainConfig.__dataclass_fields__))
            if unknown:
                raise ValueError(f"unknown train keys {unknown}; expected "
                                 f"{sorted(TrainConfig.__dataclass_fields__)}")
            self.train = TrainConfig(**self.train)
        if self.approach not in APPROACHES:
            raise ValueError(
                f"unknown approach {self.approach!r}; expected one of {sorted(APPROACHES)}"
            )
        if not self.dataset:
            raise ValueError("RunConfig.dataset is required")
        if isinstance(self.dataset, list) and not all(
            isinstance(d, str) and d for d in self.dataset
        ):
            raise ValueError(f"RunConfig.dataset list must hold paths, got {self.dataset}")
        if not self.output:
            raise ValueError("RunConfig.output is required")
        if self.predicates is not None and (
            not isinstance(self.predicates, list) or not self.predicates
            or not all(isinstance(a, str) and a for a in self.predicates)
        ):
            raise ValueError(f"RunConfig.predicates must list atoms, got {self.predicates!r}")
        if not isinstance(self.representation, dict) or set(self.representation) - {
            "observation",
            "action",
        }:
            raise ValueError(
                "RunConfig.representation takes 'observation' and 'action', "
                f"got {self.representation!r}"
            )
