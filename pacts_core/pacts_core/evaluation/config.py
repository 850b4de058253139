"""What to evaluate on (EnvSpec) and how (EvalConfig): plain, picklable, validated dataclasses."""

import importlib
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

BRANCH_MODES = ("copy", "replay")


@dataclass(frozen=True)
class EnvSpec:
    """A gymnasium environment reached by id, built inside each rollout worker.

    pacts_core never imports a simulator: `env_module` (e.g. "sim_bridge.envs") is imported with
    importlib before `gym.make` so that the module can register `env_id`.
    """

    env_id: str = "PACTS/PushBarrier-v0"
    """Registered gymnasium id."""
    env_module: str | None = None
    """Module imported first to register the id (None: the id is already registered)."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Extra constructor kwargs; observations are always low-dim state (obs_type='state')."""
    reset_options: dict[str, Any] | None = None
    """Passed to env.reset(options=...) at the start of every episode."""
    max_steps: int | None = None
    """Episode length limit; None keeps the registration's max_episode_steps."""

    def __post_init__(self):
        if not self.env_id:
            raise ValueError("EnvSpec.env_id must name a registered gymnasium env")
        if "obs_type" in self.env_kwargs and self.env_kwargs["obs_type"] != "state":
            raise ValueError(
                "EnvSpec: evaluation runs on state observations; drop env_kwargs"
                f"['obs_type'] = {self.env_kwargs['obs_type']!r}"
            )
        if self.max_steps is not None and self.max_steps < 1:
            raise ValueError(f"EnvSpec.max_steps must be >= 1, got {self.max_steps}")

    def register(self) -> None:
        if self.env_module is not None:
            try:
                importlib.import_module(self.env_module)
            except ImportError as exc:
                raise ValueError(f"cannot import env module {self.env_module!r}: {exc}") from None
        if self.env_id not in gym.registry:
            hint = "" if self.env_module else " (pass env_module, e.g. 'sim_bridge.envs')"
            raise ValueError(f"gymnasium id {self.env_id!r} is not registered{hint}")

    def make(self, limited: bool = True) -> gym.Env:
        """The env with its time limit, or (limited=False) the bare unwrapped env for branches."""
        self.register()
        kwargs = {**self.env_kwargs, "obs_type": "state"}
        if not limited:
            return gym.make(self.env_id, **kwargs).unwrapped
        if self.max_steps is not None:
            kwargs["max_episode_steps"] = self.max_steps
        return gym.make(self.env_id, **kwargs)


@dataclass(frozen=True)
class EvalConfig:
    """Seeded receding-horizon rollouts and the open-loop branches coherence is measured on."""

    num_seeds: int = 7
    """Episodes, one per seed."""
    first_seed: int = 10_000
    """Seeds are first_seed .. first_seed + num_seeds - 1; keep them apart from demo seeds."""
    execute_steps: int = 8
    """Actions of each sampled chunk executed before re-observing."""
    threshold: float = 0.5
    """A belief >= threshold reads as true (the planner's convention)."""
    coherence_every: int = 1
    """Branch an open-loop copy of the env at every K-th decision point."""
    branch: str = "copy"
    """'copy' (deep copy of the env, fast) or 'replay' (re-simulate from the seed with the
    executed actions: exact by the env contract, O(t) per branch)."""
    workers: int = 2
    """Rollout processes; each loads the policy itself. 0 runs the episodes in this process
    (for debugging and profiling; a worker costs ~8 s of imports on these machines)."""
    threads_per_worker: int = 1
    """torch intra-op threads in each worker (more threads than cores slows everything)."""

    def __post_init__(self):
        if self.num_seeds < 1:
            raise ValueError(f"EvalConfig.num_seeds must be >= 1, got {self.num_seeds}")
        if self.execute_steps < 1:
            raise ValueError(f"EvalConfig.execute_steps must be >= 1, got {self.execute_steps}")
        if not 0.0 < self.threshold < 1.0:
            raise ValueError(f"EvalConfig.threshold must lie in (0, 1), got {self.threshold}")
        if self.coherence_every < 1:
            raise ValueError(f"EvalConfig.coherence_every must be >= 1, got {self.coherence_every}")
        if self.branch not in BRANCH_MODES:
            raise ValueError(
                f"EvalConfig.branch must be one of {BRANCH_MODES}, got {self.branch!r}"
            )
        if self.workers < 0:
            raise ValueError(f"EvalConfig.workers must be >= 0, got {self.workers}")
        if self.threads_per_worker < 1:
            raise ValueError("EvalConfig.threads_per_worker must be >= 1")

    @property
    def seeds(self) -> list[int]:
        return list(range(self.first_seed, self.first_seed + self.num_seeds))
