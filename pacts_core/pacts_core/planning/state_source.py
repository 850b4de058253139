"""The symbolic state the executor plans from: thresholded readings, debounced per atom."""

from collections.abc import Mapping, Sequence

from pacts_core.planning.errors import UnknownNameError
from pacts_core.planning.symbolic import State


class DebouncedState:
    """Takes a new value for an atom only after `debounce` consecutive readings show it; a true
    atom is dropped only once its false readings also span `fall_hold_s` seconds.

    Readings are beliefs in [0, 1] (true when >= threshold) or booleans (an oracle). Atoms a
    reading does not mention keep their last known value: a skill's beliefs are merged over
    the state the planner already holds.
    """

    def __init__(self, *, atoms: Sequence[str], initial: State, threshold: float, debounce: int,
                 fall_hold_s: float = 0.0):
        self._atoms = frozenset(atoms)
        self.threshold = threshold
        self.debounce = debounce
        self.fall_hold_s = fall_hold_s
        self.state: State = frozenset(initial)
        self._pending: dict[str, int] = {}  # atom -> consecutive readings against the state
        self._falling_since: dict[str, float] = {}  # true atom -> its first false reading's time

    def reset(self, state: State) -> None:
        """Take `state` as it is (no debounce), e.g. a fresh oracle reading at goal time."""
        self.state = frozenset(state)
        self._pending.clear()
        self._falling_since.clear()

    def update(self, readings: Mapping[str, float | bool], source: str,
               now: float = 0.0) -> list[tuple[str, bool]]:
        """Feed one reading taken at `now` (s); returns the atoms whose value changed, with the
        new value."""
        unknown = sorted(set(readings) - self._atoms)
        if unknown:
            raise UnknownNameError(f"{source} reported unknown atoms {unknown}")
        flips: list[tuple[str, bool]] = []
        for atom, reading in readings.items():
            belief = float(reading)  # booleans (oracle readings) become 0.0 / 1.0
            if not 0.0 <= belief <= 1.0:  # also refuses NaN
                raise ValueError(f"{source} reported belief {reading!r} for {atom}; beliefs "
                                 f"must lie in [0, 1]")
            value = belief >= self.threshold
            if value == (atom in self.state):
                self._pending.pop(atom, None)
                self._falling_since.pop(atom, None)
                continue
            count = self._pending.get(atom, 0) + 1
            held_s = now - self._falling_since.setdefault(atom, now) if not value else None
            if count < self.debounce or (held_s is not None and held_s < self.fall_hold_s):
                self._pending[atom] = count
                continue
            self._pending.pop(atom, None)
            self._falling_since.pop(atom, None)
            flips.append((atom, value))
        if flips:
            self.state = (self.state - {a for a, v in flips if not v}) | {a for a, v in flips if v}
        return flips
