"""The receding-horizon loop of one skill, free of ROS: observations in, chunks out."""

import time
from collections import deque
from dataclasses import dataclass

import numpy as np
from pacts_core.inference import SkillPolicy


@dataclass
class SkillSample:
    actions: np.ndarray
    """[H, d_a] in env units."""
    beliefs: np.ndarray
    """[H, J] in [0, 1]."""
    latency_s: float


class SkillRunner:
    """Samples a new chunk when enabled, right away and then every `execute_steps` observations."""

    def __init__(self, policy: SkillPolicy, execute_steps: int = 8, seed: int = 0):
        if not 1 <= execute_steps <= policy.horizon:
            raise ValueError(f"execute_steps must be in [1, {policy.horizon}], got {execute_steps}")
        self.policy = policy
        self.execute_steps = execute_steps
        self.history: deque[np.ndarray] = deque(maxlen=policy.n_obs_steps)
        self.enabled = False
        self.since_sample = 0
        self.samples = 0
        self.seed = seed

    def enable(self, on: bool) -> None:
        if on and not self.enabled:
            self.since_sample = self.execute_steps  # sample on the next observation
        self.enabled = on

    def observe(self, state: np.ndarray) -> SkillSample | None:
        """Adds one observation; returns a fresh sample when one is due."""
        state = np.asarray(state, dtype=np.float32)
        if state.shape != (self.policy.state_dim,):
            raise ValueError(
                f"observation has {state.shape[0] if state.ndim == 1 else state.shape} "
                f"values; skill '{self.policy.skill}' expects {self.policy.state_dim}"
            )
        if not np.all(np.isfinite(state)):
            raise ValueError("observation contains NaN or infinity")
        while len(self.history) < self.history.maxlen - 1:
            self.history.append(state)  # pad a fresh history with the first observation
        self.history.append(state)
        self.since_sample += 1
        if not self.enabled or self.since_sample < self.execute_steps:
            return None
        start = time.perf_counter()
        actions, beliefs = self.policy.sample(np.stack(self.history), seed=self.seed + self.samples)
        self.samples += 1
        self.since_sample = 0
        return SkillSample(actions, beliefs, time.perf_counter() - start)
