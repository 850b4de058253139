"""The paper's metrics as pure numpy functions (no env, no model), each tested by hand.

Conventions: a belief >= threshold reads as true. Precision, recall and F1 of a predicate
whose ratio is 0/0 (nothing predicted, or nothing to find) count as 1.0, as scikit-learn's
zero_division=1.0 does: an episode in which an atom never holds and is never predicted is a
perfect prediction of that atom, not an undefined one.
"""

from dataclasses import dataclass

import numpy as np

NLL_EPS = (
    1e-6  # beliefs are clipped to [eps, 1 - eps] so a confident miss costs ~13.8 nats, not inf
)


@dataclass(frozen=True)
class PredicateScores:
    """Macro averages over predicates, plus the plain accuracy over all (step, predicate) cells."""

    f1: float
    precision: float
    recall: float
    accuracy: float
    f1_per_predicate: tuple[float, ...]


@dataclass(frozen=True)
class CoherenceCurves:
    """Per open-loop step h = 1..H (index h - 1), averaged over chunks and predicates."""

    cons: np.ndarray
    brier: np.ndarray
    nll: np.ndarray


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    return np.divide(num, den, out=np.ones_like(num, dtype=float), where=den > 0)


def _check_pair(
    beliefs: np.ndarray, oracle: np.ndarray, ndim: int
) -> tuple[np.ndarray, np.ndarray]:
    beliefs = np.asarray(beliefs, dtype=float)
    oracle = np.asarray(oracle)
    if beliefs.shape != oracle.shape or beliefs.ndim != ndim:
        raise ValueError(
            f"beliefs {beliefs.shape} and oracle {oracle.shape} must have the same {ndim}-d shape"
        )
    if beliefs.size == 0:
        raise ValueError("no beliefs to score")
    if np.any((beliefs < 0) | (beliefs > 1)) or not np.all(np.isfinite(beliefs)):
        raise ValueError("beliefs must lie in [0, 1]")
    return beliefs, oracle.astype(bool)


def predicate_scores(
    beliefs: np.ndarray, oracle: np.ndarray, threshold: float = 0.5
) -> PredicateScores:
    """beliefs [N, J] in [0, 1] against oracle [N, J] (bool): macro F1, precision, recall."""
    beliefs, oracle = _check_pair(beliefs, oracle, 2)
    predicted = beliefs >= threshold
    tp = np.sum(predicted & oracle, axis=0)
    fp = np.sum(predicted & ~oracle, axis=0)
    fn = np.sum(~predicted & oracle, axis=0)
    f1 = _ratio(2.0 * tp, 2.0 * tp + fp + fn)
    return PredicateScores(
        f1=float(np.mean(f1)),
        precision=float(np.mean(_ratio(tp.astype(float), tp + fp))),
        recall=float(np.mean(_ratio(tp.astype(float), tp + fn))),
        accuracy=float(np.mean(predicted == oracle)),
        f1_per_predicate=tuple(float(v) for v in f1),
    )


def coherence_curves(
    beliefs: np.ndarray, oracle: np.ndarray, threshold: float = 0.5
) -> CoherenceCurves:
    """beliefs [N, H, J] (chunk n's belief row h - 1) against oracle [N, H, J] (the predicates
    after executing chunk n's first h actions open loop): CrossCons, CrossBrier, CrossNLL(h)."""
    beliefs, oracle = _check_pair(beliefs, oracle, 3)
    target = oracle.astype(float)
    clipped = np.clip(beliefs, NLL_EPS, 1.0 - NLL_EPS)
    nll = -(target * np.log(clipped) + (1.0 - target) * np.log(1.0 - clipped))
    return CoherenceCurves(
        cons=np.mean((beliefs >= threshold) == oracle, axis=(0, 2)),
        brier=np.mean((beliefs - target) ** 2, axis=(0, 2)),
        nll=np.mean(nll, axis=(0, 2)),
    )


def constant_beliefs(shape: tuple[int, ...], value: float = 0.5) -> np.ndarray:
    """The uninformed baseline: every belief is `value`."""
    return np.full(shape, value, dtype=float)


def base_rate_beliefs(base_rates: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """The prior baseline: belief in predicate j is its frequency in the training data."""
    base_rates = np.asarray(base_rates, dtype=float)
    if base_rates.shape != (shape[-1],):
        raise ValueError(f"base rates {base_rates.shape} do not match {shape[-1]} predicates")
    return np.broadcast_to(base_rates, shape).copy()


def base_rates(labels: np.ndarray) -> np.ndarray:
    """Per-predicate frequency of true labels [J] over frames [N, J]."""
    labels = np.asarray(labels, dtype=float)
    if labels.ndim != 2 or len(labels) == 0:
        raise ValueError(
            f"labels must be a non-empty [frames, predicates] array, got {labels.shape}"
        )
    return (labels > 0.5).mean(axis=0)


def reward_scores(rewards: np.ndarray) -> tuple[float, int]:
    """(Max Reward, Steps to Max Reward): step k is the reward after the k-th action (1-based),
    and the steps are those to the first step that reaches the maximum."""
    rewards = np.asarray(rewards, dtype=float)
    if rewards.ndim != 1 or len(rewards) == 0:
        raise ValueError(f"rewards must be a non-empty 1-d array, got shape {rewards.shape}")
    best = float(rewards.max())
    return best, int(np.argmax(rewards >= best)) + 1


def mean_se(values) -> tuple[np.ndarray | float, np.ndarray | float]:
    """Mean and standard error (sample std / sqrt(n)) over the first axis; SE is NaN for n = 1."""
    values = np.asarray(values, dtype=float)
    if len(values) == 0:
        raise ValueError("mean_se of no values")
    mean = values.mean(axis=0)
    if len(values) == 1:
        return (mean, np.full_like(mean, np.nan)) if np.ndim(mean) else (float(mean), float("nan"))
    se = values.std(axis=0, ddof=1) / np.sqrt(len(values))
    return (mean, se) if np.ndim(mean) else (float(mean), float(se))
