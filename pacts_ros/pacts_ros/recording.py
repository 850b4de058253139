"""A rerun .rrd of a run: camera, actions, per-predicate beliefs against the oracle, plan steps."""

from pathlib import Path

import numpy as np
import rerun as rr


class RunRecording:
    """Writes straight to a .rrd file (no viewer); every log call takes the run time in seconds."""

    def __init__(self, path: str | Path, application: str = "pacts"):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        self.path = Path(path)
        self.rec = rr.RecordingStream(application)
        self.rec.save(str(path))

    def _at(self, t: float) -> None:
        self.rec.set_time("time", duration=float(t))

    def image(self, t: float, image: np.ndarray) -> None:
        self._at(t)
        self.rec.log("camera", rr.Image(image))

    def actions(self, t: float, skill: str, names: list[str], first: np.ndarray) -> None:
        self._at(t)
        for name, value in zip(names, first, strict=False):
            self.rec.log(f"actions/{name}", rr.Scalars(float(value)))
        self.rec.log("actions/skill", rr.TextLog(skill))

    def beliefs(self, t: float, skill: str, names: list[str], next_step: np.ndarray) -> None:
        self._at(t)
        for name, value in zip(names, next_step, strict=True):
            self.rec.log(f"predicates/{_entity(name)}/belief", rr.Scalars(float(value)))

    def oracle(self, t: float, names: list[str], values: list[bool]) -> None:
        self._at(t)
        for name, value in zip(names, values, strict=True):
            self.rec.log(f"predicates/{_entity(name)}/oracle", rr.Scalars(float(value)))

    def plan(self, t: float, step: int, replans: int, state: int, message: str) -> None:
        self._at(t)
        self.rec.log("plan/step", rr.Scalars(float(step)))
        self.rec.log("plan/replans", rr.Scalars(float(replans)))
        self.rec.log("plan/state", rr.Scalars(float(state)))
        self.rec.log("plan/log", rr.TextLog(message))

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()


def _entity(atom: str) -> str:
    """'(packed red)' -> 'packed_red': rerun entity paths take no spaces or parentheses."""
    return atom.strip("()").replace(" ", "_")
