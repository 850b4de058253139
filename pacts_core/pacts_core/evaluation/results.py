"""Episode records -> per-seed metrics -> mean +- SE over seeds, written as JSON."""

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from pacts_core.evaluation.metrics import (
    base_rate_beliefs,
    base_rates,
    coherence_curves,
    constant_beliefs,
    mean_se,
    predicate_scores,
    reward_scores,
)
from pacts_core.evaluation.rollout import EpisodeRecord

FORMAT = "pacts-eval/1"
SCALARS = ("max_reward", "steps_to_max_reward", "success", "f1", "precision", "recall", "accuracy")
CURVES = ("cross_cons", "cross_brier", "cross_nll")
BASELINES = ("constant", "base_rate")


def dataset_base_rates(
    path: str | Path, predicate_names: list[str], predicate_key: str = "observation.predicates"
) -> np.ndarray:
    """Per-predicate frequency of true labels in a LeRobot dataset, in `predicate_names` order."""
    from pacts_core.data.lerobot import LeRobotDataset  # deferred: pyarrow/av import is slow

    dataset = LeRobotDataset(path)
    if predicate_key not in dataset.features:
        raise ValueError(f"dataset {path} has no {predicate_key!r} feature to take base rates from")
    names = list(dataset.features[predicate_key].get("names") or [])
    missing = [n for n in predicate_names if n not in names]
    if missing:
        raise ValueError(f"dataset {path} lacks predicates {missing}; it has {names}")
    labels = np.concatenate(
        [dataset.episode(i)[predicate_key] for i in range(dataset.num_episodes)]
    )
    return base_rates(labels[:, [names.index(n) for n in predicate_names]])


def _curves(beliefs: np.ndarray, oracle: np.ndarray, threshold: float) -> dict[str, list]:
    c = coherence_curves(beliefs, oracle, threshold)
    return {
        "cross_cons": c.cons.tolist(),
        "cross_brier": c.brier.tolist(),
        "cross_nll": c.nll.tolist(),
    }


def episode_metrics(
    record: EpisodeRecord, rates: np.ndarray | None, threshold: float
) -> dict[str, Any]:
    """The metrics of one episode; predicate and coherence metrics only if it has beliefs."""
    max_reward, steps_to_max = reward_scores(record.rewards)
    row: dict[str, Any] = {
        "seed": record.seed,
        "max_reward": max_reward,
        "steps_to_max_reward": steps_to_max,
        "success": float(record.success),
        "steps": len(record.rewards),
        "decisions": len(record.decision_steps),
        "seconds": record.seconds,
    }
    if record.next_beliefs is None:
        return row
    scores = predicate_scores(record.next_beliefs, record.next_oracle, threshold)
    row.update(
        f1=scores.f1,
        precision=scores.precision,
        recall=scores.recall,
        accuracy=scores.accuracy,
        f1_per_predicate=list(scores.f1_per_predicate),
        # which atoms the episode ever made true: task progress that a sparse reward hides
        reached=record.oracle.any(axis=0).astype(float).tolist(),
    )
    shape = record.chunk_oracle.shape
    row.update(_curves(record.chunk_beliefs, record.chunk_oracle, threshold))
    row["chunks"] = shape[0]
    row["baselines"] = {
        "constant": _curves(constant_beliefs(shape), record.chunk_oracle, threshold)
    }
    if rates is not None:
        row["baselines"]["base_rate"] = _curves(
            base_rate_beliefs(rates, shape), record.chunk_oracle, threshold
        )
    return row


def _aggregate(rows: list[dict[str, Any]], keys) -> dict[str, Any]:
    out = {}
    for key in keys:
        if key in rows[0]:
            mean, se = mean_se([r[key] for r in rows])
            out[key] = {"mean": np.asarray(mean).tolist(), "se": np.asarray(se).tolist()}
    return out


def summarize(
    records: list[EpisodeRecord], *, threshold: float, rates: np.ndarray | None
) -> dict[str, Any]:
    """Per-seed metrics and their mean +- SE over seeds (baselines on the same chunks)."""
    if not records:
        raise ValueError("no episodes to summarize")
    rows = [episode_metrics(r, rates, threshold) for r in records]
    summary = _aggregate(rows, (*SCALARS, "f1_per_predicate", "reached", *CURVES))
    if "baselines" in rows[0]:
        summary["baselines"] = {
            name: _aggregate([r["baselines"][name] for r in rows], CURVES)
            for name in BASELINES
            if name in rows[0]["baselines"]
        }
    return {"per_seed": rows, "summary": summary}


def _finite(value):
    """JSON has no NaN: undefined values (an SE over one seed) are written as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def write_result(result: dict[str, Any], path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_finite({"format": FORMAT, **result}), indent=1, allow_nan=False))
    return path


def read_result(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"cannot read evaluation result {path}: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"{path} is not a {FORMAT} result")
    return data
