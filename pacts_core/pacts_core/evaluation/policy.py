"""What a rollout samples from: a checkpoint, or a pair (actions from one, beliefs from another).

A rollout needs only `n_obs_steps`, `predicate_names` and `sample(state_history, seed) ->
(actions [H, d_a] | None, beliefs [H, J] | None)`: SkillPolicy (pacts_core.inference) has
them, PolicyPair combines two. PolicySpec is the picklable recipe each worker builds from.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from pacts_core.checkpoint import read_checkpoint
from pacts_core.inference import SkillPolicy, load_policy
from pacts_core.models.configs import APPROACHES


class ChunkPolicy(Protocol):
    n_obs_steps: int
    predicate_names: list[str]

    def sample(
        self, state: np.ndarray, seed: int | None = None
    ) -> tuple[np.ndarray | None, np.ndarray | None]: ...


class PolicyPair:
    """Actions from `actions_from`, beliefs from `beliefs_from`, both from the same history
    (how the action-only + predicate-only baseline is evaluated)."""

    def __init__(self, *, actions_from: ChunkPolicy, beliefs_from: ChunkPolicy):
        self.actions_from = actions_from
        self.beliefs_from = beliefs_from
        self.n_obs_steps = max(actions_from.n_obs_steps, beliefs_from.n_obs_steps)
        self.predicate_names = list(beliefs_from.predicate_names)

    def sample(self, state: np.ndarray, seed: int | None = None):
        actions, _ = self.actions_from.sample(state[-self.actions_from.n_obs_steps :], seed=seed)
        _, beliefs = self.beliefs_from.sample(state[-self.beliefs_from.n_obs_steps :], seed=seed)
        return actions, beliefs


def describe_checkpoint(path: str | Path) -> dict[str, Any]:
    """Approach, backbone, objective and training budget of a checkpoint, for tables."""
    config = read_checkpoint(path)["config"]
    policy = config["policy"]
    train = config.get("train", {})
    return {
        "checkpoint": str(path),
        "approach": policy["approach"],
        "backbone": policy["backbone"]["kind"],
        "objective": policy["objective"]["kind"],
        "skill": config.get("skill", ""),
        "dataset": config.get("dataset", ""),
        "predicate_key": config.get("predicate_key", "observation.predicates"),
        "train_steps": config.get("step"),
        "batch_size": train.get("batch_size"),
        "predicate_names": list(policy.get("predicate_names", [])),
    }


@dataclass(frozen=True)
class PolicySpec:
    """A checkpoint to act with, optionally a second checkpoint whose beliefs replace its own."""

    checkpoint: str
    """Checkpoint directory of the actor (any approach with actions)."""
    beliefs_checkpoint: str | None = None
    """Checkpoint directory of the belief source (e.g. predicate_only); None: the actor's own."""
    sampler_steps: int | None = None
    """Override the sampler's steps (DDIM / Euler); None keeps the checkpoint's."""
    compile: str | None = "trace"
    """SkillPolicy.compile mode ('trace', 'inductor') or None."""

    def __post_init__(self):
        if self.sampler_steps is not None and self.sampler_steps < 1:
            raise ValueError(f"PolicySpec.sampler_steps must be >= 1, got {self.sampler_steps}")

    def _load(self, path: str) -> SkillPolicy:
        policy = load_policy(path)
        if self.sampler_steps is not None and policy.config.needs_actions:
            policy.set_sampler_steps(self.sampler_steps)
        if self.compile is not None:
            policy.compile(self.compile)
        return policy

    def _check_roles(self, actor: str, believer: str | None) -> None:
        if not APPROACHES[actor].needs_actions:
            raise ValueError(
                f"{self.checkpoint} is a {actor} policy: it has no actions; "
                "pass it as beliefs_checkpoint beside an actor"
            )
        if believer is not None and not APPROACHES[believer].needs_predicates:
            raise ValueError(
                f"{self.beliefs_checkpoint} is a {believer} policy: it has no beliefs to evaluate"
            )

    def __call__(self) -> ChunkPolicy:
        actor = self._load(self.checkpoint)
        believer = None if self.beliefs_checkpoint is None else self._load(self.beliefs_checkpoint)
        self._check_roles(actor.config.approach, believer and believer.config.approach)
        if believer is None:
            return actor
        return PolicyPair(actions_from=actor, beliefs_from=believer)

    def describe(self) -> dict[str, Any]:
        """What the table needs to know; raises if the checkpoints cannot play their roles."""
        actor = describe_checkpoint(self.checkpoint)
        believer = None
        if self.beliefs_checkpoint is not None:
            believer = describe_checkpoint(self.beliefs_checkpoint)
        self._check_roles(actor["approach"], believer and believer["approach"])
        if believer is None:
            return {**actor, "label": actor["approach"], "beliefs": None}
        return {
            **actor,
            "label": f"{actor['approach']}+{believer['approach']}",
            "beliefs": believer,
            "predicate_names": believer["predicate_names"],
        }
