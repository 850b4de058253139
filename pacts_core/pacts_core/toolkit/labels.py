"""Dense per-step predicate labels: forward fill of keyframes, oracle labels, and agreement."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.toolkit.annotation import Annotation, AnnotationError, Keyframe
from pacts_core.toolkit.predicates import GroundDomain

ORACLE_FEATURE = "observation.oracle_predicates"
LABELS_FEATURE = "observation.predicates"


def require_feature(ds: LeRobotDataset, key: str, purpose: str) -> dict:
    """The feature's spec, or an error naming the missing feature and what needed it."""
    if key not in ds.features:
        raise AnnotationError(
            f"dataset {ds.root} has no feature {key!r}, needed {purpose}; "
            f"it has {sorted(ds.features)}"
        )
    return ds.features[key]


def dense_labels(keyframes: list[Keyframe], length: int, domain: GroundDomain) -> np.ndarray:
    """Forward-fill sparse keyframes to bool [length, J] in domain.atoms order."""
    labels = np.empty((length, len(domain.atoms)), dtype=bool)
    labels[:] = [domain.initial[a] for a in domain.atoms]
    for keyframe in keyframes:  # sorted by frame: later keyframes overwrite from their frame on
        for atom, value in keyframe.values.items():
            labels[keyframe.frame :, domain.index(atom)] = value
    return labels


def oracle_columns(ds: LeRobotDataset, feature: str, domain: GroundDomain) -> list[int]:
    """For each domain atom, its column in the oracle feature (-1 where the oracle lacks it)."""
    spec = require_feature(ds, feature, "to read oracle predicate labels")
    names = spec.get("names")
    if not isinstance(names, list) or len(names) != spec["shape"][0]:
        raise AnnotationError(
            f"feature {feature!r} must list one ground atom name per column, got names={names!r}"
        )
    canonical = [domain.check_atom(str(n), f"feature {feature!r} names") for n in names]
    position = {a: i for i, a in enumerate(canonical)}
    return [position.get(a, -1) for a in domain.atoms]


def oracle_labels(
    ds: LeRobotDataset, episode: int, domain: GroundDomain, feature: str = ORACLE_FEATURE
) -> np.ndarray:
    """Oracle values as bool [T, J] in domain.atoms order (values > 0.5 are true); atoms the
    oracle does not report keep their initial value."""
    columns = oracle_columns(ds, feature, domain)
    values = ds.column(feature, ds.episode_rows(episode)).reshape(len(ds.episode_rows(episode)), -1)
    labels = np.empty((len(values), len(domain.atoms)), dtype=bool)
    for j, (atom, column) in enumerate(zip(domain.atoms, columns, strict=True)):
        labels[:, j] = values[:, column] > 0.5 if column >= 0 else domain.initial[atom]
    return labels


def keyframes_from_labels(labels: np.ndarray, domain: GroundDomain) -> list[Keyframe]:
    """The sparsest keyframes that forward-fill back to `labels`: frame 0 lists every atom that
    differs from the initial state (or all atoms if none does), later keyframes the changes."""
    initial = np.array([domain.initial[a] for a in domain.atoms])
    first = np.flatnonzero(labels[0] != initial)
    first_atoms = first if len(first) else np.arange(len(domain.atoms))
    keyframes = [Keyframe(0, {domain.atoms[j]: bool(labels[0, j]) for j in first_atoms})]
    changed_frames, changed_atoms = np.nonzero(labels[1:] != labels[:-1])
    for frame in np.unique(changed_frames):
        atoms = changed_atoms[changed_frames == frame]
        keyframes.append(
            Keyframe(int(frame) + 1, {domain.atoms[j]: bool(labels[frame + 1, j]) for j in atoms})
        )
    return keyframes


def annotation_from_oracle(
    ds: LeRobotDataset, domain: GroundDomain, feature: str = ORACLE_FEATURE
) -> Annotation:
    """Keyframes at every frame where any oracle predicate changes, for all episodes."""
    return Annotation(
        episodes={
            e: keyframes_from_labels(oracle_labels(ds, e, domain, feature), domain)
            for e in range(ds.num_episodes)
        },
        domain=domain.name,
    )


@dataclass(frozen=True)
class LabelAgreement:
    """Per-step agreement of labels with the oracle; mismatches within `tolerance` frames of an
    oracle transition of the same atom are counted as transition jitter, not as errors."""

    frames: int
    mismatched_steps: int
    outside_tolerance: list[tuple[int, str]]
    tolerance: int

    @property
    def ok(self) -> bool:
        return not self.outside_tolerance


def label_agreement(
    labels: np.ndarray, oracle: np.ndarray, domain: GroundDomain, tolerance: int
) -> LabelAgreement:
    if labels.shape != oracle.shape:
        raise ValueError(f"labels have shape {labels.shape}, oracle {oracle.shape}")
    mismatch = labels != oracle
    near = np.zeros_like(mismatch)
    frames, atoms = np.nonzero(oracle[1:] != oracle[:-1])
    for frame, atom in zip(frames + 1, atoms, strict=True):  # frame = first step of new value
        near[max(frame - tolerance, 0) : frame + tolerance, atom] = True
    bad_frames, bad_atoms = np.nonzero(mismatch & ~near)
    return LabelAgreement(
        frames=len(labels),
        mismatched_steps=int(mismatch.any(axis=1).sum()),
        outside_tolerance=[
            (int(f), domain.atoms[j]) for f, j in zip(bad_frames, bad_atoms, strict=True)
        ],
        tolerance=tolerance,
    )
