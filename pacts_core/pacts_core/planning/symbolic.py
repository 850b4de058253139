"""Symbolic states, conjunctions of ground literals, and ground actions checked against them.

A state is the frozenset of ground atoms that hold (closed world), e.g. {"(packed red)",
"(gripper_empty)"}. Checks are set operations, a few microseconds each.
"""

from collections.abc import Iterable
from dataclasses import dataclass

from pacts_core.planning.errors import PddlError

State = frozenset[str]


def atom_text(predicate: str, args: Iterable[str] = ()) -> str:
    """The canonical spelling of a ground atom: `(packed red)`, `(gripper_empty)`."""
    return "(" + " ".join([predicate, *args]) + ")"


def literal_text(atom: str, value: bool) -> str:
    return atom if value else f"(not {atom})"


@dataclass(frozen=True)
class Conditions:
    """A conjunction of ground literals: atoms that must hold and atoms that must not."""

    true: frozenset[str] = frozenset()
    false: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        clash = self.true & self.false
        if clash:
            raise PddlError(f"contradictory literals, both required and forbidden: "
                            f"{sorted(clash)}")

    def holds(self, state: State) -> bool:
        return self.true <= state and self.false.isdisjoint(state)

    def violated(self, state: State) -> list[str]:
        """The literals that do not hold in `state`, spelled as PDDL."""
        missing = [literal_text(a, True) for a in sorted(self.true - state)]
        return missing + [literal_text(a, False) for a in sorted(self.false & state)]

    def union(self, other: "Conditions") -> "Conditions":
        return Conditions(true=self.true | other.true, false=self.false | other.false)

    def without_atoms(self, atoms: frozenset[str]) -> "Conditions":
        """Drop every literal over `atoms`, whichever its sign."""
        return Conditions(true=self.true - atoms, false=self.false - atoms)

    @property
    def atoms(self) -> frozenset[str]:
        return self.true | self.false

    @property
    def literals(self) -> list[str]:
        return [literal_text(a, True) for a in sorted(self.true)] + [
            literal_text(a, False) for a in sorted(self.false)
        ]

    @property
    def text(self) -> str:
        """PDDL formula: the literal itself when there is one, else `(and ...)`."""
        literals = self.literals
        if len(literals) == 1:
            return literals[0]
        return "(and " + " ".join(literals) + ")" if literals else "(and)"

    def __len__(self) -> int:
        return len(self.true) + len(self.false)


@dataclass(frozen=True)
class GroundAction:
    """A STRIPS action with negative preconditions, grounded: `(pack red)`."""

    name: str
    precondition: Conditions
    effect: Conditions

    def applicable(self, state: State) -> bool:
        return self.precondition.holds(state)

    def effects_hold(self, state: State) -> bool:
        """True when `state` shows every effect: the test that stops a running skill."""
        return self.effect.holds(state)

    def apply(self, state: State) -> State:
        return (state - self.effect.false) | self.effect.true

    @property
    def touched(self) -> frozenset[str]:
        """Atoms this action sets, either way; they may change while its skill runs."""
        return self.effect.atoms
