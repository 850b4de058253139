"""Skill segmentation at goal-achieving predicate configurations, and the datasets it writes.

A skill's segment ends at the first step where all its effects hold (its add atoms true, its
delete atoms false, for `min_hold` consecutive steps); the executing phase before it is
back-filled to the previous segment's end (episode start for the first), so consecutive
segments share their boundary frame: it is the last frame of one skill and the first of the
next. Steps after the last completed skill belong to no segment.

An interrupted attempt is cut out of a segment: when the skill's preconditions stop holding
mid-segment and another skill's effects then restore them (the barrier closed in front of the
block, the button pressed again), the segment becomes the interrupted attempt (ending a few
frames into the interruption, which are marked `interruption`), the recovering skill's
segment, and the rest of the attempt.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from pacts_core.data.lerobot import LeRobotDataset, VideoEncoding
from pacts_core.toolkit.annotation import Annotation, AnnotationError
from pacts_core.toolkit.export import EpisodeSource, copied_features, labels_spec, open_writer
from pacts_core.toolkit.labels import LABELS_FEATURE, dense_labels, require_feature
from pacts_core.toolkit.predicates import GroundDomain, SkillEffects

SOURCE_FEATURES = {
    "source.episode_index": {"dtype": "int64", "shape": [1], "names": None},
    "source.frame_index": {"dtype": "int64", "shape": [1], "names": None},
}
SKILL_INDEX_FEATURE = "skill_index"
INTERRUPTION_FEATURE = "interruption"
FRAME_MARK_SPEC = {"dtype": "bool", "shape": [1], "names": None}  # one flag per frame
AFTER_END_FEATURE = "after_end"  # frames a completed segment keeps past its end (keep_after)
INTERRUPTION_FRAMES = 8  # frames of an interruption an attempt keeps, for the beliefs to learn it


@dataclass(frozen=True)
class Segment:
    skill: str
    episode: int
    start: int  # first frame, inclusive
    end: int  # the frame where the skill's effects first all hold (or an attempt stops), inclusive
    interruption: int | None = None  # frame where its preconditions broke: from it, no action

    def __post_init__(self) -> None:
        if not 0 <= self.start < self.end:
            raise ValueError(f"segment of {self.skill!r} needs 0 <= start < end, got {self}")


def effects_hold(labels: np.ndarray, effects: SkillEffects, domain: GroundDomain) -> np.ndarray:
    """bool [T]: whether every effect of the skill holds at each step."""
    return _all_hold(labels, effects.add, effects.delete, domain)


def requirements_hold(
    labels: np.ndarray, effects: SkillEffects, domain: GroundDomain
) -> np.ndarray:
    """bool [T]: whether the skill's known preconditions hold at each step."""
    return _all_hold(labels, effects.requires, effects.requires_not, domain)


def _all_hold(labels, true_atoms, false_atoms, domain: GroundDomain) -> np.ndarray:
    hold = np.ones(len(labels), dtype=bool)
    for atom in true_atoms:
        hold &= labels[:, domain.index(atom)].astype(bool)
    for atom in false_atoms:
        hold &= ~labels[:, domain.index(atom)].astype(bool)
    return hold


def completion_step(hold: np.ndarray, min_hold: int) -> int | None:
    """First step at which `hold` starts a run of at least min_hold true steps, or None if the
    effects already hold at step 0 (the skill was not executed) or never hold long enough."""
    if hold[0]:
        return None
    runs = np.convolve(hold.astype(int), np.ones(min_hold, dtype=int), mode="valid")
    steps = np.flatnonzero(runs == min_hold)
    return int(steps[0]) if len(steps) else None


def find_segments(
    labels: np.ndarray,
    episode: int,
    skills: dict[str, SkillEffects],
    domain: GroundDomain,
    min_hold: int = 1,
    interruption_frames: int = INTERRUPTION_FRAMES,
) -> list[Segment]:
    """The skill segments of one episode, in time order, from its dense labels [T, J]."""
    if min_hold < 1:
        raise ValueError(f"min_hold must be >= 1, got {min_hold}")
    if interruption_frames < 1:
        raise ValueError(f"interruption_frames must be >= 1, got {interruption_frames}")
    ends = {}
    for skill, effects in skills.items():
        step = completion_step(effects_hold(labels, effects, domain), min_hold)
        if step is not None:
            ends[skill] = step
    order = sorted(ends, key=ends.get)
    for first, second in zip(order, order[1:], strict=False):
        if ends[first] == ends[second]:
            raise AnnotationError(
                f"episode {episode}: skills {first!r} and {second!r} both complete at frame "
                f"{ends[first]}, so their segments would overlap; move a keyframe or "
                "make the skills' effects distinct"
            )
    segments, start = [], 0
    for skill in order:
        segment = Segment(skill=skill, episode=episode, start=start, end=ends[skill])
        segments.extend(
            split_interruptions(segment, labels, skills, domain, min_hold, interruption_frames)
        )
        start = ends[skill]
    return segments


def split_interruptions(
    segment: Segment,
    labels: np.ndarray,
    skills: dict[str, SkillEffects],
    domain: GroundDomain,
    min_hold: int = 1,
    interruption_frames: int = INTERRUPTION_FRAMES,
) -> list[Segment]:
    """The segment, or its interrupted attempts, recovering segments and the final attempt. An
    attempt keeps up to `interruption_frames` frames from the interruption on (never the frame
    where the preconditions hold again): they show it, so the beliefs can learn it."""
    own = skills[segment.skill]
    ok = requirements_hold(labels, own, domain)
    s, e = segment.start, segment.end
    broken = np.flatnonzero(~ok[s + 1 : e]) + s + 1
    if not ok[s] or not len(broken):
        return [segment]
    c = int(broken[0])
    restored = np.flatnonzero(ok[c + 1 : e]) + c + 1
    if not len(restored):  # never restored: the skill went on without them (a closed barrier
        return [segment]  # behind blocks already through)
    r = int(restored[0])
    violated = {a for a in own.requires if not labels[c, domain.index(a)]}
    violated_not = {a for a in own.requires_not if labels[c, domain.index(a)]}
    recovering = []
    for name, other in skills.items():
        hold = effects_hold(labels, other, domain)
        starts = completion_step(hold[r - 1 :], min_hold) == 1
        restores = violated & set(other.add) or violated_not & set(other.delete)
        if (
            name != segment.skill
            and starts
            and restores
            and requirements_hold(labels[c : c + 1], other, domain)[0]
        ):
            recovering.append(name)
    if len(recovering) != 1:  # none, or ambiguous: keep the segment whole
        return [segment]
    episode = segment.episode
    rest = Segment(segment.skill, episode, r, e)
    return [
        Segment(segment.skill, episode, s, min(c + interruption_frames, r) - 1, interruption=c),
        Segment(recovering[0], episode, c, r),
        *split_interruptions(rest, labels, skills, domain, min_hold, interruption_frames),
    ]


def skill_index(segments: list[Segment], skills: list[str], length: int) -> np.ndarray:
    """Per-step index into `skills` of the skill being executed; -1 after the last segment.
    A shared boundary frame goes to the later skill, which starts acting there."""
    index = np.full(length, -1, dtype=np.int64)
    for segment in segments:
        index[segment.start : segment.end + 1] = skills.index(segment.skill)
    return index


@dataclass(frozen=True)
class Labelling:
    """Dense labels and segments of every annotated episode."""

    labels: dict[int, np.ndarray]
    segments: dict[int, list[Segment]]


def label_episodes(
    ds: LeRobotDataset,
    domain: GroundDomain,
    annotation: Annotation,
    skills: dict[str, SkillEffects] | None = None,
    min_hold: int = 1,
    interruption_frames: int = INTERRUPTION_FRAMES,
) -> Labelling:
    """Check the annotation against the dataset, forward-fill it, and segment if skills given."""
    annotation.check_dataset([int(n) for n in ds.episodes["length"]])
    labels, segments = {}, {}
    for episode, keyframes in sorted(annotation.episodes.items()):
        length = int(ds.episodes["length"].iloc[episode])
        labels[episode] = dense_labels(keyframes, length, domain)
        if skills is not None:
            segments[episode] = find_segments(
                labels[episode], episode, skills, domain, min_hold, interruption_frames
            )
    return Labelling(labels=labels, segments=segments)


Progress = Callable[[int, int], None]  # (episodes done, episodes in all), after each episode


def _with_progress(items: dict, desc: str, progress: Progress | None) -> Iterable:
    """The items with a tqdm bar, reporting to `progress` (a page, say) as well."""
    for done, item in enumerate(tqdm(items.items(), desc=desc, unit="episode"), start=1):
        yield item
        if progress is not None:
            progress(done, len(items))


def _check_inputs(ds: LeRobotDataset, labels_feature: str, outputs: list[Path]) -> None:
    require_feature(ds, "action", "in every skill dataset")
    if labels_feature in ds.video_keys:
        raise AnnotationError(f"labels feature {labels_feature!r} is a video feature of the input")
    for path in outputs:
        if path.exists():
            raise FileExistsError(f"output {path} already exists; the toolkit never overwrites")


def _source_columns(episode: int, start: int, stop: int) -> dict[str, np.ndarray]:
    return {
        "source.episode_index": np.full(stop - start, episode, dtype=np.int64),
        "source.frame_index": np.arange(start, stop, dtype=np.int64),
    }


def write_labelled_dataset(
    ds: LeRobotDataset,
    domain: GroundDomain,
    labelling: Labelling,
    output: str | Path,
    *,
    skills: list[str] | None = None,
    labels_feature: str = LABELS_FEATURE,
    video: VideoEncoding | None = None,
    progress: Progress | None = None,
) -> Path:
    """A copy of the annotated episodes with dense labels (and skill_index when segmented)."""
    output = Path(output)
    _check_inputs(ds, labels_feature, [output])
    replaced = {labels_feature, SKILL_INDEX_FEATURE, *SOURCE_FEATURES}
    keys = list(copied_features(ds, replaced))
    features = copied_features(ds, replaced)
    features[labels_feature] = labels_spec(domain)
    if skills is not None:
        features[SKILL_INDEX_FEATURE] = {"dtype": "int64", "shape": [1], "names": skills}
    features.update(SOURCE_FEATURES)
    with open_writer(ds, output, features, video) as writer:
        for episode, labels in _with_progress(labelling.labels, "label", progress):
            source = EpisodeSource(ds, episode, keys)
            extra = {labels_feature: labels, **_source_columns(episode, 0, len(labels))}
            if skills is not None:
                extra[SKILL_INDEX_FEATURE] = skill_index(
                    labelling.segments[episode], skills, len(labels)
                )
            source.copy_span(writer, 0, len(labels), extra)
    return output


def write_skill_datasets(
    ds: LeRobotDataset,
    domain: GroundDomain,
    labelling: Labelling,
    output_dir: str | Path,
    *,
    skills: list[str],
    labels_feature: str = LABELS_FEATURE,
    video: VideoEncoding | None = None,
    progress: Progress | None = None,
    keep_after: int = 0,
) -> dict[str, Path]:
    """One new dataset per skill at output_dir/<skill>, one episode per segment, task = skill;
    `interruption` marks the frames an interrupted attempt keeps from its interruption on:
    their actions are the recovery's, and earlier frames could not have foreseen them, so
    training gives their actions no loss and lets only windows from within them learn them.
    `keep_after`: a completed segment also keeps up to this many frames after its end (the
    demonstrator moving on, its effects holding), so a skill learns what holds once it is done
    from states past its end, which the executor sees before it stops the skill; those frames
    are marked `after_end`: their actions are the demonstrator's next skill's, so training gives
    them no loss (the beliefs keep theirs).

    Skills with no segment get no dataset. Returns skill -> dataset root."""
    if keep_after < 0:
        raise ValueError(f"keep_after must be >= 0 frames, got {keep_after}")
    output_dir = Path(output_dir)
    found = sorted(
        {s.skill for segs in labelling.segments.values() for s in segs}, key=skills.index
    )
    _check_inputs(ds, labels_feature, [output_dir / s for s in found])
    replaced = {
        labels_feature,
        SKILL_INDEX_FEATURE,
        INTERRUPTION_FEATURE,
        AFTER_END_FEATURE,
        *SOURCE_FEATURES,
    }
    keys = list(copied_features(ds, replaced))
    features = copied_features(ds, replaced)
    features[labels_feature] = labels_spec(domain)
    features[INTERRUPTION_FEATURE] = FRAME_MARK_SPEC
    features[AFTER_END_FEATURE] = FRAME_MARK_SPEC
    features.update(SOURCE_FEATURES)
    writers = {s: open_writer(ds, output_dir / s, features, video) for s in found}
    try:
        for episode, segments in _with_progress(labelling.segments, "segment", progress):
            if not segments:
                continue
            source = EpisodeSource(ds, episode, keys)
            labels = labelling.labels[episode]
            length = len(labels)
            for segment in segments:
                stop = segment.end + 1
                if segment.interruption is None:
                    stop = min(stop + keep_after, length)
                frames = np.arange(segment.start, stop)
                first = segment.interruption if segment.interruption is not None else stop
                extra = {
                    labels_feature: labels[segment.start : stop],
                    INTERRUPTION_FEATURE: frames >= first,
                    AFTER_END_FEATURE: frames > segment.end,
                    **_source_columns(episode, segment.start, stop),
                }
                source.copy_span(
                    writers[segment.skill], segment.start, stop, extra, task=segment.skill
                )
    except BaseException:
        for writer in writers.values():
            writer.abort()
        raise
    return {skill: writer.finalize() for skill, writer in writers.items()}
