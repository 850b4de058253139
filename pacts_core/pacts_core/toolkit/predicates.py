"""Ground predicates and ground-action effects read from a PDDL domain and problem."""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from pathlib import Path

import pyparsing
from unified_planning.exceptions import UPException
from unified_planning.io import PDDLReader

from pacts_core.planning.errors import PddlError
from pacts_core.planning.sexpr import parse_sexpr

DOMAIN_NAME = re.compile(r"\(\s*define\s*\(\s*domain\s+([^\s()]+)", re.IGNORECASE)
GROUND_TERM = re.compile(r"^\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)$")


def atom_name(name: str, args: list[str] | tuple[str, ...]) -> str:
    """A ground atom in PDDL syntax, lower case: ('packed', ['red']) -> '(packed red)'."""
    return "(" + " ".join([name, *args]).lower() + ")"


def parse_ground_term(text: str) -> tuple[str, tuple[str, ...]]:
    """'(pack red)' -> ('pack', ('red',)); raises ValueError on anything else."""
    match = GROUND_TERM.match(text.strip().lower())
    if match is None:
        raise ValueError(f"{text!r} is not a ground PDDL term like '(pack red)'")
    return match.group(1), tuple(match.group(2).split())


@dataclass(frozen=True)
class SkillEffects:
    """What must hold when a skill is done: atoms made true (add) and made false (delete);
    and, when known, what must hold for it to run (requires true, requires_not false)."""

    add: tuple[str, ...]
    delete: tuple[str, ...]
    requires: tuple[str, ...] = ()
    requires_not: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        both = sorted(set(self.add) & set(self.delete))
        if both:
            raise ValueError(f"atoms {both} are both added and deleted")
        if not self.add and not self.delete:
            raise ValueError("a skill needs at least one effect")


class GroundDomain:
    """A PDDL domain + problem, with every ground fluent enumerated as an atom name."""

    def __init__(self, domain: str | Path, problem: str | Path) -> None:
        for path in (domain, problem):
            if not Path(path).is_file():
                raise FileNotFoundError(f"PDDL file {path} does not exist")
        self.domain_path, self.problem_path = Path(domain), Path(problem)
        for path, what in ((self.domain_path, "domain"), (self.problem_path, "problem")):
            parse_sexpr(path.read_text(encoding="utf-8-sig"), what=f"{what} {path}")
        try:
            self.problem = PDDLReader().parse_problem(str(domain), str(problem))
        except (SyntaxError, pyparsing.ParseBaseException, UPException) as exc:
            raise PddlError(f"PDDL {domain}, {problem}: {exc}") from exc
        named = DOMAIN_NAME.search(self.domain_path.read_text())
        self.name = named.group(1).lower() if named else self.domain_path.stem
        self.atoms: list[str] = []
        self.initial: dict[str, bool] = {}
        initial_values = self.problem.initial_values
        # Order: fluents as declared, objects in declaration order (stable across runs).
        for fluent in self.problem.fluents:
            if not fluent.type.is_bool_type():
                raise ValueError(f"fluent {fluent.name!r} is not boolean; only predicates ground")
            domains = [list(self.problem.objects(p.type)) for p in fluent.signature]
            for objects in itertools.product(*domains):
                name = atom_name(fluent.name, [o.name for o in objects])
                self.atoms.append(name)
                value = initial_values[fluent(*objects)]
                self.initial[name] = value.bool_constant_value()
        self._index = {a: i for i, a in enumerate(self.atoms)}

    def index(self, atom: str) -> int:
        return self._index[atom]

    def check_atom(self, atom: str, where: str) -> str:
        """Return the atom in canonical form, or raise naming it and where it was found."""
        try:
            name, args = parse_ground_term(atom)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        canonical = atom_name(name, args)
        if canonical not in self._index:
            raise ValueError(
                f"{where}: unknown predicate {atom!r}; {self.domain_path.name} + "
                f"{self.problem_path.name} ground: {self.atoms}"
            )
        return canonical

    def ground_actions(self) -> dict[str, str]:
        """Every ground action, keyed by its conventional skill name: '(pack red)' -> pack_red."""
        actions = {}
        for action in self.problem.actions:
            domains = [list(self.problem.objects(p.type)) for p in action.parameters]
            for objects in itertools.product(*domains):
                args = [o.name for o in objects]
                actions["_".join([action.name, *args]).lower()] = atom_name(action.name, args)
        return actions

    def action_effects(self, ground_action: str) -> SkillEffects:
        """Effects of a ground action such as '(pack red)', taken from the domain."""
        name, args = parse_ground_term(ground_action)
        actions = {a.name.lower(): a for a in self.problem.actions}
        if name not in actions:
            raise ValueError(
                f"unknown action {name!r} in {ground_action!r}; domain has {list(actions)}"
            )
        action = actions[name]
        if len(action.parameters) != len(args):
            raise ValueError(
                f"{ground_action!r}: action {name!r} takes {len(action.parameters)} "
                f"argument(s), got {len(args)}"
            )
        objects = {o.name.lower(): o for o in self.problem.all_objects}
        binding = {}
        for parameter, arg in zip(action.parameters, args, strict=True):
            if arg not in objects:
                raise ValueError(
                    f"{ground_action!r}: unknown object {arg!r}; objects: {list(objects)}"
                )
            if objects[arg] not in set(self.problem.objects(parameter.type)):
                raise ValueError(f"{ground_action!r}: {arg!r} is not of type {parameter.type}")
            binding[parameter.name] = arg
        add, delete = [], []
        for effect in action.effects:
            if effect.is_conditional() or effect.is_forall():
                raise ValueError(f"{ground_action!r}: conditional/forall effects are not supported")
            atom = _ground_atom(effect.fluent, binding)
            (add if effect.value.bool_constant_value() else delete).append(atom)
        requires, requires_not = _literals(action.preconditions, binding)
        return SkillEffects(
            add=tuple(add), delete=tuple(delete), requires=requires, requires_not=requires_not
        )


def _ground_atom(fluent_exp, binding: dict[str, str]) -> str:
    terms = [
        binding[arg.parameter().name] if arg.is_parameter_exp() else arg.object().name
        for arg in fluent_exp.args
    ]
    return atom_name(fluent_exp.fluent().name, terms)


def _literals(preconditions, binding: dict[str, str]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(atoms required true, atoms required false) of a conjunction of literals; a precondition
    of any other form (or, exists, ...) makes both empty: unknown, so nothing is checked."""
    positive, negative = [], []
    pending = list(preconditions)
    while pending:
        node = pending.pop(0)
        if node.is_and():
            pending[:0] = list(node.args)
        elif node.is_fluent_exp():
            positive.append(_ground_atom(node, binding))
        elif node.is_not() and node.arg(0).is_fluent_exp():
            negative.append(_ground_atom(node.arg(0), binding))
        else:
            return (), ()
    return tuple(positive), tuple(negative)
