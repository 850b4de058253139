"""The symbolic state the executor plans from: thresholded readings, debounced per atom."""

from collections.abc import Mapping, Sequence

from pacts_core.planning.errors import UnknownNameError
from pacts_core.planning.symbolic import State


class DebouncedState:
    """Takes a new value for an atom only after `debounce` consecutive readings show it.

    Readings are beliefs in [0, 1] (true when >= threshold) or booleans (an oracle). Atoms a
    reading does not mention keep their last known value: a skill's beliefs are merged over
    the state the planner already holds.
    """

    def __init__(self, *, atoms: Sequence[str], initial: State, threshold: float, debounce: int):
        self._atoms = frozenset(atoms)
        self.threshold = threshold
        self.debounce = debounce
        self.state: State = frozenset(initial)
        self._pending: dict[str, int] = {}  # atom -> consecutive readings against the state

    def reset(self, state: State) -> None:
        """Take `state` as it is (no debounce), e.g. a fresh oracle reading at goal time."""
        self.state = frozenset(state)
        self._pending.clear()

    def update(self, readings: Mapping[str, float | bool], source: str) -> list[tuple[str, bool]]:
        """Feed one reading; returns the atoms whose value changed, with the new value."""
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
                continue
            count = self._pending.get(atom, 0) + 1
            if count < self.debounce:
                self._pending[atom] = count
                continue
            self._pending.pop(atom, None)
            flips.append((atom, value))
        if flips:
            self.state = (self.state - {a for a, v in flips if not v}) | {a for a, v in flips if v}
        return flips
