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
    """Samples a new chunk when enabled, right away and then every `execute_steps` observations,
    or `sample_ahead` observations sooner, so the chunk arrives before the robot runs out of
    rows (the robot skips the rows of the steps that ran meanwhile). An image-conditioned
    policy also needs the newest camera frame with every observation."""

    def __init__(self, policy: SkillPolicy, execute_steps: int = 8, seed: int = 0,
                 sample_ahead: int = 0):
        self.policy = policy
        self.execute_steps = check_execute_steps(execute_steps, policy.horizon)
        self.sample_ahead = check_sample_ahead(sample_ahead, self.execute_steps)
        self.history: deque[np.ndarray] = deque(maxlen=policy.n_obs_steps)
        self.images: deque[np.ndarray] = deque(maxlen=policy.n_obs_steps)
        self.enabled = False
        self.since_sample = 0
        self.samples = 0
        self.seed = seed

    @property
    def needs_images(self) -> bool:
        return self.policy.image_shape is not None

    def enable(self, on: bool) -> None:
        if on and not self.enabled:
            self.since_sample = self.execute_steps  # sample on the next observation
        self.enabled = on

    def warm_up(self, calls: int = 2) -> None:
        """TorchScript profiles its first call and optimises on the second: pay both before any
        goal."""
        state = np.zeros((self.policy.n_obs_steps, self.policy.state_dim), np.float32)
        images = None
        if self.needs_images:
            images = np.zeros((self.policy.n_obs_steps, *self.policy.image_shape, 3), np.uint8)
        for _ in range(calls):
            self.policy.sample(state, images)

    def observe(self, state: np.ndarray, image: np.ndarray | None = None,
                may_sample: bool = True) -> SkillSample | None:
        """Adds one observation (and camera frame); returns a fresh sample when one is due
        (and `may_sample`: the node's supervisor allows it)."""
        state = np.asarray(state, dtype=np.float32)
        if state.shape != (self.policy.state_dim,):
            raise ValueError(
                f"observation has {state.shape[0] if state.ndim == 1 else state.shape} "
                f"values; skill '{self.policy.skill}' expects {self.policy.state_dim}"
            )
        if not np.all(np.isfinite(state)):
            raise ValueError("observation contains NaN or infinity")
        if self.needs_images:
            if image is None:
                raise ValueError(f"skill '{self.policy.skill}' needs camera images; none yet "
                                 f"(is /camera/image_raw published?)")
            want = (*self.policy.image_shape, 3)
            if image.shape != want:
                raise ValueError(f"camera image has shape {image.shape}; skill "
                                 f"'{self.policy.skill}' expects {want}")
            _push(self.images, image)
        _push(self.history, state)
        self.since_sample += 1
        due = self.since_sample >= self.execute_steps - self.sample_ahead
        if not (self.enabled and may_sample and due):
            return None
        start = time.perf_counter()
        images = np.stack(self.images) if self.needs_images else None
        actions, beliefs = self.policy.sample(np.stack(self.history), images,
                                              seed=self.seed + self.samples)
        self.samples += 1
        self.since_sample = 0
        return SkillSample(actions, beliefs, time.perf_counter() - start)


def check_execute_steps(execute_steps: int, horizon: int) -> int:
    if not 1 <= execute_steps <= horizon:
        raise ValueError(f"execute_steps must be in [1, {horizon}], got {execute_steps}")
    return execute_steps


def check_sample_ahead(sample_ahead: int, execute_steps: int) -> int:
    if not 0 <= sample_ahead < execute_steps:
        raise ValueError(f"sample_ahead_steps must be in [0, {execute_steps - 1}] (below "
                         f"execute_steps), got {sample_ahead}")
    return sample_ahead


def check_state_names(names: list[str], expected: list[str], skill: str) -> None:
    """Refuse an observation whose named state is not in the checkpoint's order."""
    if not names or not expected or list(names) == expected:
        return
    if sorted(names) == sorted(expected):
        moved = next(n for n, e in zip(names, expected, strict=True) if n != e)
        raise ValueError(f"state_names are in another order than skill '{skill}' was trained "
                         f"on (first difference: {moved!r} at position {names.index(moved)}, "
                         f"expected {expected[names.index(moved)]!r})")
    missing = sorted(set(expected) - set(names))
    extra = sorted(set(names) - set(expected))
    raise ValueError(f"state_names differ from skill '{skill}''s: missing {missing}, "
                     f"unexpected {extra}")


def _push(history: deque, value: np.ndarray) -> None:
    while len(history) < history.maxlen - 1:
        history.append(value)  # pad a fresh history with the first value
    history.append(value)
