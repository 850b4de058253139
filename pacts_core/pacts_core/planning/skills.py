"""What the executor needs from a skill and from the world: the SkillHandle protocol."""

from collections.abc import Mapping
from typing import Protocol, runtime_checkable


@runtime_checkable
class SkillHandle(Protocol):
    """A running skill, seen from the executor (a ROS skill node, a scripted expert, a fake).

    start() begins the receding-horizon loop, stop() ends it; both must be safe to call again.
    beliefs() gives the latest next-step beliefs (row 0 of the predicate-belief trajectory) for
    every predicate the skill models, as ground atom -> belief in [0, 1], or None before the
    first sample. A handle may also define fault() -> str | None: a reason why the skill
    cannot run (e.g. its node is gone), which the executor treats as a failed step, and
    ready() -> bool: whether the skill can start now (its node is up and active); a step
    waits for its skill to be ready, up to the config's skill_wait_s.
    """

    def start(self) -> None: ...

    def stop(self) -> None: ...

    def beliefs(self) -> Mapping[str, float] | None: ...
