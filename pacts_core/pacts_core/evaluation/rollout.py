"""One seeded receding-horizon episode, with open-loop branches for the coherence metrics.

At decision point k (after t env steps) the policy samples a chunk from the last n_obs
states; the first `execute_steps` actions are executed, then it re-observes. Row 0 of the
beliefs (z_{t+1}) is scored against the oracle after step t + 1. Every `coherence_every`-th
decision point the env is branched (deep copy, or a replay from the seed with the executed
actions) and the whole chunk is executed open loop in the branch, so that belief row h - 1
meets the oracle after h open-loop actions for every h = 1..H, not only h <= execute_steps.
"""

import copy
import time
from collections import deque
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from pacts_core.evaluation.config import EnvSpec, EvalConfig
from pacts_core.evaluation.policy import ChunkPolicy


@dataclass
class EpisodeRecord:
    """Everything the metrics need from one episode; predicates in the policy's order."""

    seed: int
    rewards: np.ndarray
    """[T] reward after each executed action."""
    oracle: np.ndarray
    """[T + 1, J] bool: row 0 after reset, row t after the t-th action."""
    decision_steps: np.ndarray
    """[K] env steps executed before each decision point."""
    next_beliefs: np.ndarray | None
    """[K, J] belief row 0 (z_{t+1}) of each sampled chunk; None without beliefs."""
    chunk_steps: np.ndarray
    """[C] decision steps at which the env was branched."""
    chunk_beliefs: np.ndarray | None
    """[C, H, J] the branched chunks' beliefs."""
    chunk_oracle: np.ndarray | None
    """[C, H, J] bool: the oracle after h open-loop actions of each branched chunk."""
    success: bool
    seconds: float

    @property
    def next_oracle(self) -> np.ndarray:
        """[K, J] the oracle one step after each decision point (every decision executes >= 1)."""
        return self.oracle[self.decision_steps + 1]


def predicate_columns(policy_names: list[str], env_names: list[str]) -> np.ndarray:
    """Indices of the policy's predicates among the env's oracle columns."""
    missing = [n for n in policy_names if n not in env_names]
    if missing:
        raise ValueError(
            f"the env's oracle lacks the policy's predicates {missing}; it has {list(env_names)}"
        )
    return np.array([env_names.index(n) for n in policy_names], dtype=int)


def chunk_seed(seed: int, decision: int) -> int:
    """A sampling seed per (episode, decision point), independent of worker and order."""
    return int(np.random.SeedSequence([seed, decision]).generate_state(1)[0])


def _state(obs) -> np.ndarray:
    return np.asarray(obs["state"] if isinstance(obs, dict) else obs, dtype=np.float32)


class Brancher:
    """Puts a private env into the live env's state, then runs a chunk open loop in it."""

    def __init__(self, mode: str, env_spec: EnvSpec, seed: int):
        self.mode = mode
        self.env_spec = env_spec
        self.seed = seed
        self.replay_env = env_spec.make(limited=False) if mode == "replay" else None

    def _branch(self, live: gym.Env, executed: list[np.ndarray], live_state: np.ndarray):
        if self.mode == "copy":
            return copy.deepcopy(live.unwrapped)
        env = self.replay_env
        obs, _ = env.reset(seed=self.seed, options=self.env_spec.reset_options)
        for action in executed:
            obs, *_ = env.step(action)
        if not np.array_equal(_state(obs), live_state):
            raise RuntimeError(
                f"{self.env_spec.env_id} replayed from seed {self.seed} with the "
                f"same {len(executed)} actions reached another state: the env is "
                "not deterministic under reset(seed); coherence needs it to be"
            )
        return env

    def open_loop(
        self, live: gym.Env, executed: list[np.ndarray], live_state: np.ndarray, actions: np.ndarray
    ) -> np.ndarray:
        """The oracle [h, J_env] after each of `actions`, executed open loop from the live state."""
        env = self._branch(live, executed, live_state)
        return np.stack([np.asarray(env.step(a)[4]["predicates"], dtype=bool) for a in actions])

    def close(self) -> None:
        if self.replay_env is not None:
            self.replay_env.close()


def rollout(policy: ChunkPolicy, env_spec: EnvSpec, config: EvalConfig, seed: int) -> EpisodeRecord:
    start = time.perf_counter()
    env = env_spec.make()
    brancher = Brancher(config.branch, env_spec, seed)
    try:
        columns = predicate_columns(
            list(policy.predicate_names), list(env.unwrapped.predicate_names)
        )
        obs, info = env.reset(seed=seed, options=env_spec.reset_options)
        state = _state(obs)
        history = deque([state] * policy.n_obs_steps, maxlen=policy.n_obs_steps)
        oracle = [np.asarray(info["predicates"], dtype=bool)]
        rewards: list[float] = []
        executed: list[np.ndarray] = []
        decisions, next_beliefs, chunk_steps, chunk_beliefs, chunk_oracle = [], [], [], [], []
        done, success, k = False, False, 0
        while not done:
            actions, beliefs = policy.sample(np.stack(history), seed=chunk_seed(seed, k))
            if actions is None:
                raise ValueError("the policy returned no actions: it cannot be rolled out")
            if len(actions) < config.execute_steps:
                raise ValueError(
                    f"chunks of {len(actions)} actions are shorter than "
                    f"execute_steps = {config.execute_steps}"
                )
            decisions.append(len(rewards))
            if beliefs is not None:
                next_beliefs.append(beliefs[0])
                if k % config.coherence_every == 0:
                    h = min(len(beliefs), len(actions))  # open loop needs an action per step
                    future = brancher.open_loop(env, executed, state, actions[:h])
                    chunk_steps.append(len(rewards))
                    chunk_beliefs.append(beliefs[:h])
                    chunk_oracle.append(future[:, columns])
            for action in actions[: config.execute_steps]:
                obs, reward, terminated, truncated, info = env.step(action)
                state = _state(obs)
                executed.append(np.asarray(action, dtype=np.float32))
                rewards.append(float(reward))
                oracle.append(np.asarray(info["predicates"], dtype=bool))
                history.append(state)
                if terminated or truncated:
                    done, success = True, bool(info.get("success", terminated))
                    break
            k += 1
    finally:
        brancher.close()
        env.close()
    with_beliefs = bool(next_beliefs)
    return EpisodeRecord(
        seed=seed,
        rewards=np.array(rewards),
        oracle=np.stack(oracle)[:, columns],
        decision_steps=np.array(decisions, dtype=int),
        next_beliefs=np.stack(next_beliefs) if with_beliefs else None,
        chunk_steps=np.array(chunk_steps, dtype=int),
        chunk_beliefs=np.stack(chunk_beliefs) if with_beliefs else None,
        chunk_oracle=np.stack(chunk_oracle) if with_beliefs else None,
        success=success,
        seconds=time.perf_counter() - start,
    )
