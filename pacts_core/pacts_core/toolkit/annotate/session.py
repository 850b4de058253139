"""One person's keyframe annotation of one dataset: edits, saves on every change, undo, export.

Plain Python (no web): the server in server.py only translates requests to these calls.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pacts_core.data.lerobot import LeRobotDataset, VideoEncoding
from pacts_core.toolkit.annotation import (
    Annotation,
    AnnotationError,
    Keyframe,
    load_annotation,
    save_annotation,
)
from pacts_core.toolkit.labels import (
    LABELS_FEATURE,
    ORACLE_FEATURE,
    dense_labels,
    keyframes_from_labels,
    oracle_columns,
    oracle_labels,
)
from pacts_core.toolkit.predicates import GroundDomain, SkillEffects
from pacts_core.toolkit.segment import (
    INTERRUPTION_FRAMES,
    find_segments,
    label_episodes,
    write_labelled_dataset,
    write_skill_datasets,
)
from pacts_core.toolkit.skills import skills_from_mapping

log = logging.getLogger("pacts.annotate")

UNDO_DEPTH = 500  # edits kept for undo; a session of many episodes stays small in memory


def true_runs(column: np.ndarray) -> list[list[int]]:
    """[start, stop) of every run of True in a bool column."""
    padded = np.concatenate([[False], column.astype(bool), [False]])
    edges = np.flatnonzero(padded[1:] != padded[:-1])
    return [[int(a), int(b)] for a, b in zip(edges[::2], edges[1::2], strict=True)]


@dataclass
class ExportProgress:
    """What the page shows of a running or finished export."""

    state: str = "idle"  # idle | running | done | failed
    done: int = 0
    total: int = 0
    stage: str = ""
    message: str = ""
    outputs: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class _Edit:
    episode: int
    keyframes: list[Keyframe] | None  # the episode's keyframes before the edit (None: none)
    checked: bool


class AnnotationSession:
    """Keyframes of one dataset under one PDDL domain, saved to `keyframes_path` on every change.

    The input dataset is only read. Thread-safe: the server calls it from a thread pool."""

    def __init__(
        self,
        dataset: str | Path,
        domain: GroundDomain,
        keyframes_path: str | Path,
        *,
        skills: dict[str, SkillEffects] | None = None,
        min_hold: int = 1,
        interruption_frames: int = INTERRUPTION_FRAMES,
        oracle_feature: str = ORACLE_FEATURE,
        output_dir: str | Path | None = None,
        labelled_output: str | Path | None = None,
        video: VideoEncoding | None = None,
    ) -> None:
        self.ds = LeRobotDataset(dataset)
        self.domain = domain
        self.keyframes_path = Path(keyframes_path)
        self.lengths = [int(n) for n in self.ds.episodes["length"]]
        if self.keyframes_path.exists():
            self.annotation = load_annotation(self.keyframes_path, domain)
            self.annotation.check_dataset(self.lengths)
            self.annotation.domain = domain.name
        else:
            self.annotation = Annotation(episodes={}, domain=domain.name)
        self.skills = skills or skills_from_mapping(domain.ground_actions(), domain)
        self.min_hold, self.interruption_frames = min_hold, interruption_frames
        self.oracle_feature = oracle_feature if oracle_feature in self.ds.features else None
        if self.oracle_feature is not None:
            oracle_columns(self.ds, self.oracle_feature, domain)  # names must be domain atoms
        self.output_dir = Path(output_dir) if output_dir else None
        self.labelled_output = Path(labelled_output) if labelled_output else None
        self.video = video or VideoEncoding()
        self.export_progress = ExportProgress()
        self._undo: list[_Edit] = []
        self._lock = threading.RLock()

    # --- reading ---------------------------------------------------------------------------

    def episode_state(self, episode: int) -> str:
        if episode in self.annotation.checked:
            return "checked"
        return "labelled" if episode in self.annotation.episodes else "unlabelled"

    def summary(self) -> dict:
        """What the page needs once: the domain, the dataset, and every episode's state."""
        with self._lock:
            return {
                "dataset": str(self.ds.root),
                "domain": self.domain.name,
                "atoms": self.domain.atoms,
                "initial": [self.domain.initial[a] for a in self.domain.atoms],
                "skills": list(self.skills),
                "fps": self.ds.fps,
                "video_keys": self.ds.video_keys,
                "oracle": self.oracle_feature,
                "keyframes_path": str(self.keyframes_path),
                "export_to": str(self.output_dir) if self.output_dir else None,
                "episodes": [
                    {"index": e, "length": n, "state": self.episode_state(e)}
                    for e, n in enumerate(self.lengths)
                ],
            }

    def episode_view(self, episode: int) -> dict:
        """Keyframes, dense labels (runs of true per atom), the oracle's, and the segments."""
        with self._lock:
            length = self.episode_length(episode)
            keyframes = self.annotation.episodes.get(episode, [])
            labels = dense_labels(keyframes, length, self.domain)
            view = {
                "episode": episode,
                "length": length,
                "state": self.episode_state(episode),
                "keyframes": [{"frame": k.frame, "set": dict(k.values)} for k in keyframes],
                "labels": [true_runs(labels[:, j]) for j in range(labels.shape[1])],
                "oracle": None,
                "segments": [],
                "segment_error": None,
            }
            changes = {k.frame for k in keyframes} | set(_change_frames(labels))
            if self.oracle_feature is not None:
                oracle = oracle_labels(self.ds, episode, self.domain, self.oracle_feature)
                view["oracle"] = [true_runs(oracle[:, j]) for j in range(oracle.shape[1])]
                changes |= set(_change_frames(oracle))
            view["changes"] = sorted(changes)
            if keyframes:
                try:
                    segments = find_segments(
                        labels,
                        episode,
                        self.skills,
                        self.domain,
                        self.min_hold,
                        self.interruption_frames,
                    )
                    view["segments"] = [
                        {
                            "skill": s.skill,
                            "start": s.start,
                            "end": s.end,
                            "interruption": s.interruption,
                        }
                        for s in segments
                    ]
                except AnnotationError as exc:
                    view["segment_error"] = str(exc)
            return view

    def channels(self, episode: int) -> dict:
        """State and action channels of an episode for the plots: {feature: {names, values}}."""
        self.episode_length(episode)
        data = self.ds.episode(episode)
        shown = [k for k in ("observation.state", "action") if k in data]
        shown += sorted(
            k
            for k, v in data.items()
            if k.startswith("observation.")
            and k not in shown
            and k not in (self.oracle_feature, LABELS_FEATURE)
            and np.asarray(v).ndim == 2
            and np.issubdtype(np.asarray(v).dtype, np.floating)
        )
        out = {}
        for key in shown:
            values = np.asarray(data[key], dtype=np.float64)
            names = self.ds.features[key].get("names")
            if not isinstance(names, list) or len(names) != values.shape[1]:
                names = [f"{key}[{i}]" for i in range(values.shape[1])]
            finite = np.where(np.isfinite(values), _plot_precision(values), None)  # no NaN in JSON
            out[key] = {"names": [str(n) for n in names], "values": finite.T.tolist()}
        return out

    # --- editing ---------------------------------------------------------------------------

    def set_atom(self, episode: int, frame: int, atom: str, value: bool | None) -> dict:
        """Set `atom` true/false from `frame` on (a keyframe), or with None take it out of the
        keyframe at `frame`. Saved before returning."""
        where = f"episode {episode}, frame {frame}"
        if value is not None and not isinstance(value, bool):
            raise AnnotationError(f"{where}: value must be true, false or null, got {value!r}")
        with self._lock:
            length = self.episode_length(episode)
            if not isinstance(frame, int) or isinstance(frame, bool) or not 0 <= frame < length:
                raise AnnotationError(
                    f"{where}: frame out of range; the episode has {length} frames "
                    f"(0..{length - 1})"
                )
            try:
                canonical = self.domain.check_atom(str(atom), where)
            except ValueError as exc:
                raise AnnotationError(str(exc)) from None
            keyframes = list(self.annotation.episodes.get(episode, []))
            current = next((k for k in keyframes if k.frame == frame), None)
            values = dict(current.values) if current else {}
            if value is None:
                if canonical not in values:
                    return self.episode_view(episode)
                del values[canonical]
            else:
                values[canonical] = value
            keyframes = [k for k in keyframes if k.frame != frame]
            if values:
                keyframes.append(Keyframe(frame=frame, values=values))
            self._change(episode, sorted(keyframes, key=lambda k: k.frame))
            log.info("episode %d frame %d: %s = %s", episode, frame, canonical, value)
            return self.episode_view(episode)

    def take_oracle(self, episode: int) -> dict:
        """Replace the episode's keyframes with the oracle's, for a person to correct."""
        with self._lock:
            self.episode_length(episode)
            if self.oracle_feature is None:
                raise AnnotationError(
                    f"dataset {self.ds.root} has no oracle feature {ORACLE_FEATURE!r} to start from"
                )
            oracle = oracle_labels(self.ds, episode, self.domain, self.oracle_feature)
            self._change(episode, keyframes_from_labels(oracle, self.domain))
            log.info("episode %d: keyframes taken from the oracle", episode)
            return self.episode_view(episode)

    def set_checked(self, episode: int, checked: bool) -> dict:
        with self._lock:
            self.episode_length(episode)
            if checked and episode not in self.annotation.episodes:
                raise AnnotationError(f"episode {episode} has no keyframes to check")
            self._change(episode, self.annotation.episodes.get(episode), checked=checked)
            return self.episode_view(episode)

    def undo(self) -> int | None:
        """Undo the last edit; return the episode it changed (None when nothing is left)."""
        with self._lock:
            if not self._undo:
                return None
            edit = self._undo.pop()
            self._apply(edit.episode, edit.keyframes, edit.checked)
            log.info("episode %d: undone", edit.episode)
            return edit.episode

    def _change(
        self, episode: int, keyframes: list[Keyframe] | None, checked: bool = False
    ) -> None:
        """Apply and save one edit (any edit of keyframes clears the episode's check)."""
        before = _Edit(
            episode,
            self.annotation.episodes.get(episode),
            episode in self.annotation.checked,
        )
        self._apply(episode, keyframes, checked)
        self._undo = [*self._undo[-(UNDO_DEPTH - 1) :], before]

    def _apply(self, episode: int, keyframes: list[Keyframe] | None, checked: bool) -> None:
        episodes, marked = dict(self.annotation.episodes), set(self.annotation.checked)
        if keyframes:
            episodes[episode] = keyframes
        else:
            episodes.pop(episode, None)
        marked.discard(episode)
        if checked and keyframes:
            marked.add(episode)
        updated = Annotation(episodes=episodes, checked=marked, domain=self.domain.name)
        save_annotation(updated, self.keyframes_path, f"keyframes of {self.ds.root}")
        self.annotation = updated  # only once saved: memory never runs ahead of the file

    def episode_length(self, episode: int) -> int:
        if not isinstance(episode, int) or not 0 <= episode < len(self.lengths):
            raise AnnotationError(
                f"episode {episode} does not exist; the dataset has {len(self.lengths)} "
                f"episode(s) (0..{len(self.lengths) - 1})"
            )
        return self.lengths[episode]

    # --- export ----------------------------------------------------------------------------

    def start_export(self) -> ExportProgress:
        """Segment the labelled episodes into per-skill datasets in a background thread."""
        with self._lock:
            if self.output_dir is None:
                raise AnnotationError(
                    "no export folder: start pacts annotate with --output-dir DIR to export"
                )
            if self.export_progress.state == "running":
                raise AnnotationError("an export is already running")
            if not self.annotation.episodes:
                raise AnnotationError("no episode has keyframes yet; nothing to export")
            annotation = self.annotation
            self.export_progress = ExportProgress(state="running", stage="labelling")
        threading.Thread(target=self._export, args=(annotation,), daemon=True).start()
        return self.export_progress

    def _export(self, annotation: Annotation) -> None:
        progress = self.export_progress

        def report(stage: str):
            def update(done: int, total: int) -> None:
                progress.stage, progress.done, progress.total = stage, done, total

            return update

        try:
            labelling = label_episodes(
                self.ds,
                self.domain,
                annotation,
                self.skills,
                self.min_hold,
                self.interruption_frames,
            )
            roots = write_skill_datasets(
                self.ds,
                self.domain,
                labelling,
                self.output_dir,
                skills=list(self.skills),
                video=self.video,
                progress=report("segmenting"),
            )
            progress.outputs = [str(r) for r in roots.values()]
            if self.labelled_output is not None:
                write_labelled_dataset(
                    self.ds,
                    self.domain,
                    labelling,
                    self.labelled_output,
                    skills=list(self.skills),
                    video=self.video,
                    progress=report("labelled copy"),
                )
                progress.outputs.append(str(self.labelled_output))
            progress.message = f"wrote {len(progress.outputs)} dataset(s)"
            progress.state = "done"
            log.info("export: %s", ", ".join(progress.outputs))
        except (AnnotationError, ValueError, FileExistsError, OSError) as exc:
            progress.message, progress.state = str(exc), "failed"
            log.error("export failed: %s", exc)


def _change_frames(labels: np.ndarray) -> list[int]:
    """Frames where any atom takes a new value (the first frame of the new value)."""
    return [int(f) + 1 for f in np.flatnonzero((labels[1:] != labels[:-1]).any(axis=1))]


def _plot_precision(values: np.ndarray) -> np.ndarray:
    """Rounded to 1e-4 of each channel's range: finer than a plot shows, a third of the JSON."""
    finite = np.where(np.isfinite(values), values, np.nan)
    span = np.nanmax(finite, axis=0) - np.nanmin(finite, axis=0) if finite.size else np.zeros(0)
    out = values.copy()
    for c, width in enumerate(span):
        if np.isfinite(width) and width > 0:
            decimals = max(0, 4 - int(np.floor(np.log10(width))))
            out[:, c] = np.round(values[:, c], decimals)
    return out
