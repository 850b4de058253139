"""Sparse keyframe annotations: the YAML file format, its loader, checker and writer.

    version: 1
    domain: cube_packing                   # optional: the PDDL domain the atoms come from
    checked: [0]                           # optional: episodes a person has reviewed
    episodes:
      0:                                   # episode index in the dataset
        - frame: 0                         # frame index within the episode
          set: {"(gripper_empty)": true}
        - frame: 41
          set: {"(holding red)": true, "(gripper_empty)": false}

A keyframe sets the listed atoms from its frame on; atoms keep their value until a later
keyframe changes them. Atoms not set at frame 0 start at the PDDL problem's initial state.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from pacts_core.toolkit.predicates import GroundDomain

FORMAT_VERSION = 1


class AnnotationError(ValueError):
    """A keyframe annotation that does not fit the domain or the dataset."""


@dataclass(frozen=True)
class Keyframe:
    frame: int
    values: dict[str, bool] = field(hash=False)

    def __post_init__(self) -> None:
        if self.frame < 0:
            raise AnnotationError(f"keyframe frame must be >= 0, got {self.frame}")
        if not self.values:
            raise AnnotationError(f"keyframe at frame {self.frame} sets no predicate")


@dataclass
class Annotation:
    """Keyframes per episode index, each list sorted by frame."""

    episodes: dict[int, list[Keyframe]]
    checked: set[int] = field(default_factory=set)  # episodes a person marked as reviewed
    domain: str | None = None  # name of the PDDL domain the keyframes were made for

    def __post_init__(self) -> None:
        unlabelled = sorted(self.checked - set(self.episodes))
        if unlabelled:
            raise AnnotationError(
                f"episode(s) {unlabelled} are marked checked but have no keyframes"
            )
        for episode, keyframes in self.episodes.items():
            frames = [k.frame for k in keyframes]
            repeated = sorted({f for f in frames if frames.count(f) > 1})
            if repeated:
                raise AnnotationError(f"episode {episode} lists frame(s) {repeated} more than once")
            self.episodes[episode] = sorted(keyframes, key=lambda k: k.frame)

    def check_dataset(self, episode_lengths: list[int]) -> None:
        """Every annotated episode exists and every keyframe lies inside its episode."""
        for episode, keyframes in sorted(self.episodes.items()):
            if not 0 <= episode < len(episode_lengths):
                raise AnnotationError(
                    f"episode {episode} is annotated but the dataset has "
                    f"{len(episode_lengths)} episode(s)"
                )
            length = episode_lengths[episode]
            outside = [k.frame for k in keyframes if k.frame >= length]
            if outside:
                raise AnnotationError(
                    f"episode {episode}: keyframe(s) at frame {outside} out of range; "
                    f"the episode has {length} frames (0..{length - 1})"
                )


def annotation_from_data(data: object, domain: GroundDomain, source: str) -> Annotation:
    """Check parsed YAML against the format and the domain's ground atoms."""
    if not isinstance(data, dict) or "episodes" not in data:
        raise AnnotationError(f"{source}: expected a mapping with 'version' and 'episodes'")
    if data.get("version") != FORMAT_VERSION:
        raise AnnotationError(
            f"{source}: version {data.get('version')!r}, expected {FORMAT_VERSION}"
        )
    if not isinstance(data["episodes"], dict):
        raise AnnotationError(f"{source}: 'episodes' must map episode index -> keyframe list")
    made_for = data.get("domain")
    if made_for is not None and made_for != domain.name:
        raise AnnotationError(
            f"{source}: keyframes made for PDDL domain {made_for!r}, but "
            f"{domain.domain_path} is domain {domain.name!r}"
        )
    reviewed = data.get("checked", [])
    if not isinstance(reviewed, list) or not all(
        isinstance(e, int) and not isinstance(e, bool) for e in reviewed
    ):
        raise AnnotationError(f"{source}: 'checked' must be a list of episode indices")
    episodes: dict[int, list[Keyframe]] = {}
    for episode, entries in data["episodes"].items():
        if not isinstance(episode, int) or isinstance(episode, bool):
            raise AnnotationError(f"{source}: episode key {episode!r} is not an integer index")
        if not isinstance(entries, list) or not entries:
            raise AnnotationError(f"{source}: episode {episode} needs a non-empty keyframe list")
        keyframes = []
        for entry in entries:
            if not isinstance(entry, dict) or set(entry) != {"frame", "set"}:
                raise AnnotationError(
                    f"{source}: episode {episode}: each keyframe is {{frame: int, set: {{...}}}}, "
                    f"got {entry!r}"
                )
            frame, values = entry["frame"], entry["set"]
            where = f"{source}: episode {episode}, frame {frame}"
            if not isinstance(frame, int) or isinstance(frame, bool) or frame < 0:
                raise AnnotationError(f"{where}: frame must be an integer >= 0")
            if not isinstance(values, dict) or not values:
                raise AnnotationError(f"{where}: 'set' must map predicates to true/false")
            checked = {}
            for atom, value in values.items():
                try:
                    canonical = domain.check_atom(str(atom), where)
                except ValueError as exc:
                    raise AnnotationError(str(exc)) from None
                if not isinstance(value, bool):
                    raise AnnotationError(f"{where}: {atom} must be true or false, got {value!r}")
                checked[canonical] = value
            keyframes.append(Keyframe(frame=frame, values=checked))
        episodes[episode] = keyframes
    try:
        return Annotation(episodes=episodes, checked=set(reviewed), domain=made_for)
    except AnnotationError as exc:
        raise AnnotationError(f"{source}: {exc}") from None


def load_annotation(path: str | Path, domain: GroundDomain) -> Annotation:
    try:
        data = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as exc:
        raise AnnotationError(f"{path}: not valid YAML: {exc}") from None
    return annotation_from_data(data, domain, str(path))


def save_annotation(annotation: Annotation, path: str | Path, comment: str = "") -> None:
    """Write the YAML atomically: a reader (or a crash) sees the old file or the new one."""
    data: dict = {"version": FORMAT_VERSION}
    if annotation.domain is not None:
        data["domain"] = annotation.domain
    if annotation.checked:
        data["checked"] = sorted(annotation.checked)
    data["episodes"] = {
        int(e): [{"frame": k.frame, "set": dict(k.values)} for k in kfs]
        for e, kfs in sorted(annotation.episodes.items())
    }
    header = "".join(f"# {line}\n" for line in comment.splitlines())
    body = yaml.safe_dump(data, sort_keys=False)
    path = Path(path)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as file:
            file.write(header + body)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
