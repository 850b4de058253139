"""Evaluation: seeded receding-horizon rollouts, the paper's metrics, tables and plots.

Environments are reached through gymnasium ids only (EnvSpec.env_module imports the module
that registers them, e.g. "sim_bridge.envs"); pacts_core imports no simulator.
"""

from pacts_core.evaluation.config import EnvSpec, EvalConfig
from pacts_core.evaluation.metrics import (
    CoherenceCurves,
    PredicateScores,
    base_rate_beliefs,
    base_rates,
    coherence_curves,
    constant_beliefs,
    mean_se,
    predicate_scores,
    reward_scores,
)
from pacts_core.evaluation.parallel import evaluate
from pacts_core.evaluation.policy import PolicyPair, PolicySpec
from pacts_core.evaluation.rollout import EpisodeRecord, rollout

__all__ = [
    "CoherenceCurves",
    "EnvSpec",
    "EpisodeRecord",
    "EvalConfig",
    "PolicyPair",
    "PolicySpec",
    "PredicateScores",
    "base_rate_beliefs",
    "base_rates",
    "coherence_curves",
    "constant_beliefs",
    "evaluate",
    "mean_se",
    "predicate_scores",
    "reward_scores",
    "rollout",
]
