"""A PDDL domain and problem loaded with unified-planning and grounded for execution.

`PlanningProblem` knows the ground atoms (the predicate names environments and skills report),
every ground action with its preconditions and effects, the initial state and the problem's
goal, and parses run-time strings (goals, atoms, actions) with errors that name the culprit.
"""

import itertools
from collections.abc import Iterable, Mapping
from functools import cache
from pathlib import Path

import pyparsing
import unified_planning.exceptions
import unified_planning.model
from unified_planning.engines import CompilationKind
from unified_planning.engines.compilers import Grounder
from unified_planning.io import PDDLReader

from pacts_core.planning.errors import PddlError, UnknownNameError
from pacts_core.planning.sexpr import SExpr, parse_sexpr, to_text
from pacts_core.planning.symbolic import Conditions, GroundAction, State, atom_text

_UNSUPPORTED_CONNECTIVES = ("or", "imply", "exists", "forall", "when", "=")


@cache
def _reader() -> PDDLReader:
    # One reader for the process: building its grammar is a large part of parsing time.
    return PDDLReader()


def _header_name(expr: SExpr, key: str, what: str) -> str:
    """The name in `(define (domain NAME) ...)` or the `(:domain NAME)` of a problem."""
    if not (isinstance(expr, list) and expr and expr[0] == "define"):
        raise PddlError(f"{what} does not start with (define ...)")
    for part in expr[1:]:
        if isinstance(part, list) and len(part) == 2 and part[0] == key:
            return str(part[1])
    raise PddlError(f"{what} has no ({key} NAME) section")


class PlanningProblem:
    """A grounded STRIPS problem (with negative preconditions), read from PDDL."""

    def __init__(self, *, domain_pddl: str, problem_pddl: str, source: str = "PDDL strings",
                 paths: tuple[str, str] | None = None):
        domain_what, problem_what = (f"domain ({source})", f"problem ({source})") if paths is None \
            else (f"domain {paths[0]}", f"problem {paths[1]}")
        self.domain_name = _header_name(parse_sexpr(domain_pddl, what=domain_what), "domain",
                                        domain_what)
        problem_domain = _header_name(parse_sexpr(problem_pddl, what=problem_what), ":domain",
                                      problem_what)
        if problem_domain != self.domain_name:
            raise PddlError(f"problem ({source}) is for domain '{problem_domain}' but the domain "
                            f"is '{self.domain_name}'")
        self.up_problem = self._read(domain_pddl, problem_pddl, source)
        self.name = self.up_problem.name
        self._check_fluents()
        self.objects: dict[str, unified_planning.model.Object] = {
            o.name: o for o in self.up_problem.all_objects
        }
        self._fluent_exps = self._ground_fluents()
        self.atoms: tuple[str, ...] = tuple(self._fluent_exps)
        self._atom_set = frozenset(self.atoms)
        self.up_grounded, self.actions, self.up_actions = self._ground_actions()
        initial = self.up_problem.initial_values
        self.initial_state: State = frozenset(
            a for a, f in self._fluent_exps.items() if initial[f].bool_constant_value()
        )
        self.goal = Conditions()
        for goal in self.up_problem.goals:
            self.goal = self.goal.union(self._up_conditions(goal, "the problem's goal"))

    @classmethod
    def from_files(cls, domain_path: str | Path, problem_path: str | Path) -> "PlanningProblem":
        texts = []
        for path in (Path(domain_path), Path(problem_path)):
            if not path.is_file():
                raise PddlError(f"PDDL file not found: {path}")
            texts.append(path.read_text(encoding="utf-8-sig"))
        return cls(domain_pddl=texts[0], problem_pddl=texts[1],
                   source=f"{domain_path}, {problem_path}",
                   paths=(str(domain_path), str(problem_path)))

    @classmethod
    def from_strings(cls, domain_pddl: str, problem_pddl: str) -> "PlanningProblem":
        return cls(domain_pddl=domain_pddl, problem_pddl=problem_pddl)

    # ----- loading -------------------------------------------------------------------------

    @staticmethod
    def _read(domain_pddl: str, problem_pddl: str, source: str) -> unified_planning.model.Problem:
        try:
            return _reader().parse_problem_string(domain_pddl, problem_pddl)
        except KeyError as exc:  # the reader looks types up in a dict
            raise UnknownNameError(f"PDDL ({source}): undeclared name {exc.args[0]!r}") from exc
        except (SyntaxError, pyparsing.ParseBaseException,
                unified_planning.exceptions.UPException) as exc:
            raise PddlError(f"PDDL ({source}): {exc}") from exc

    def _check_fluents(self) -> None:
        for fluent in self.up_problem.fluents:
            if not fluent.type.is_bool_type():
                raise PddlError(f"function '{fluent.name}' is numeric or object-valued; only "
                                f"boolean predicates (STRIPS) are supported")

    def _ground_fluents(self) -> dict[str, unified_planning.model.FNode]:
        exps = {}
        for fluent in self.up_problem.fluents:
            domains = [list(self.up_problem.objects(p.type)) for p in fluent.signature]
            for args in itertools.product(*domains):
                exps[atom_text(fluent.name, (o.name for o in args))] = fluent(*args)
        return exps

    def _ground_actions(self):
        """Ground every action on every type-correct tuple of objects, without pruning.

        Pruning by static predicates would bake the initial state into the actions, but the
        executor plans from sensed states where any atom may have changed.
        """
        em = self.up_problem.environment.expression_manager
        groundings = {
            action: [tuple(em.ObjectExp(o) for o in args) for args in itertools.product(
                *[list(self.up_problem.objects(p.type)) for p in action.parameters])]
            for action in self.up_problem.actions
        }
        grounder = Grounder(grounding_actions_map=groundings, prune_actions=False)
        result = grounder.compile(self.up_problem, CompilationKind.GROUNDING)
        actions: dict[str, GroundAction] = {}
        up_actions: dict[str, unified_planning.model.InstantaneousAction] = {}
        for up_action in result.problem.actions:
            if not isinstance(up_action, unified_planning.model.InstantaneousAction):
                raise PddlError(f"action '{up_action.name}' is not instantaneous; only "
                                f"instantaneous STRIPS actions are supported")
            lifted = result.map_back_action_instance(up_action())
            name = atom_text(lifted.action.name, (str(p) for p in lifted.actual_parameters))
            precondition = Conditions()
            for condition in up_action.preconditions:
                precondition = precondition.union(self._up_conditions(
                    condition, f"precondition of {name}"))
            actions[name] = GroundAction(name=name, precondition=precondition,
                                         effect=self._up_effects(up_action, name))
            up_actions[name] = up_action
        return result.problem, actions, up_actions

    def _up_atom(self, node: unified_planning.model.FNode) -> str:
        return atom_text(node.fluent().name, (a.object().name for a in node.args))

    def _up_conditions(self, node: unified_planning.model.FNode, what: str) -> Conditions:
        """Flatten a UP condition that is a conjunction of literals; refuse anything else."""
        true, false, stack = set(), set(), [node]
        while stack:
            x = stack.pop()
            if x.is_and():
                stack.extend(x.args)
            elif x.is_fluent_exp():
                true.add(self._up_atom(x))
            elif x.is_not() and x.arg(0).is_fluent_exp():
                false.add(self._up_atom(x.arg(0)))
            elif not (x.is_bool_constant() and x.bool_constant_value()):
                raise PddlError(f"{what}: '{x}' is not a conjunction of literals; only STRIPS "
                                f"with negative preconditions is supported")
        return Conditions(true=frozenset(true), false=frozenset(false))

    def _up_effects(self, up_action, name: str) -> Conditions:
        true, false = set(), set()
        for effect in up_action.effects:
            if effect.is_conditional() or not effect.value.is_bool_constant():
                raise PddlError(f"effect '{effect}' of {name} is conditional or not boolean; "
                                f"only STRIPS effects are supported")
            (true if effect.value.bool_constant_value() else false).add(
                self._up_atom(effect.fluent))
        return Conditions(true=frozenset(true), false=frozenset(false))

    # ----- run-time strings ----------------------------------------------------------------

    def up_fluent(self, atom: str) -> unified_planning.model.FNode:
        return self._fluent_exps[atom]

    def _ground_term(self, expr: SExpr, kind: str, names: Mapping, signature, text: str) -> str:
        """Check `(name obj ...)` against declared names, arity and types; return its text."""
        if not isinstance(expr, list) or not expr or not isinstance(expr[0], str):
            raise PddlError(f"expected a {kind} like (name obj ...) in {text!r}, got "
                            f"{to_text(expr)!r}")
        head, args = expr[0], expr[1:]
        if head not in names:
            raise UnknownNameError(f"unknown {kind} '{head}' in {text!r}; known: "
                                   f"{', '.join(sorted(names))}")
        params = signature(head)
        if len(args) != len(params):
            raise PddlError(f"{kind} '{head}' takes {len(params)} argument(s), {len(args)} "
                            f"given in {text!r}")
        for arg, param in zip(args, params, strict=True):
            if not isinstance(arg, str) or arg.startswith("?"):
                raise PddlError(f"{to_text(arg)!r} in {text!r} is not an object name; "
                                f"{kind}s here must be ground")
            if arg not in self.objects:
                raise UnknownNameError(f"unknown object '{arg}' in {text!r}; known: "
                                       f"{', '.join(self.objects)}")
            if not self.objects[arg].type.is_subtype(param.type):
                raise PddlError(f"object '{arg}' is a {self.objects[arg].type}, but {kind} "
                                f"'{head}' needs a {param.type} there ({text!r})")
        return to_text(expr)

    def _atom(self, expr: SExpr, text: str) -> str:
        fluents = {f.name: f for f in self.up_problem.fluents}
        return self._ground_term(expr, "predicate", fluents, lambda n: fluents[n].signature, text)

    def parse_atom(self, text: str) -> str:
        """Validate a ground atom such as `(packed red)` and return its canonical spelling."""
        return self._atom(parse_sexpr(text, what="atom"), text)

    def parse_goal(self, text: str) -> Conditions:
        """Parse a goal formula: a ground atom, `(not atom)`, or `(and ...)` of those, nested."""
        true, false, stack = set(), set(), [parse_sexpr(text, what="goal")]
        while stack:
            expr = stack.pop()
            head = expr[0] if isinstance(expr, list) and expr else None
            if head == "and":
                stack.extend(expr[1:])
            elif head == "not":
                if len(expr) != 2:
                    raise PddlError(f"'not' takes one atom in goal {text!r}")
                false.add(self._atom(expr[1], text))
            elif head in _UNSUPPORTED_CONNECTIVES:
                raise PddlError(f"goal {text!r} uses '{head}'; goals must be conjunctions of "
                                f"ground literals: (and (packed red) (not (holding red)))")
            else:
                true.add(self._atom(expr, text))
        if not true and not false:
            raise PddlError(f"goal {text!r} has no literals")
        try:
            return Conditions(true=frozenset(true), false=frozenset(false))
        except PddlError as exc:
            raise PddlError(f"goal {text!r} can never hold: {exc}") from exc

    def action(self, text: str) -> GroundAction:
        """The ground action named by a string such as `(pack red)` or `(open_barrier)`."""
        expr = parse_sexpr(text, what="action")
        actions = {a.name: a for a in self.up_problem.actions}
        name = self._ground_term(expr, "action", actions, lambda n: actions[n].parameters, text)
        if name not in self.actions:
            raise PddlError(f"action {name} can never run: its grounding has contradictory "
                            f"preconditions or no effects")
        return self.actions[name]

    # ----- states ---------------------------------------------------------------------------

    def state(self, values: Mapping[str, bool] | Iterable[str]) -> State:
        """A state from a map atom -> value or from the atoms that hold; names are checked."""
        if isinstance(values, Mapping):
            names, true = list(values), [a for a, v in values.items() if v]
        else:
            names = true = list(values)
        unknown = sorted(set(names) - self._atom_set)
        if unknown:
            raise UnknownNameError(f"unknown atoms {unknown}; the problem's atoms are "
                                   f"{list(self.atoms)}")
        return frozenset(true)

    def state_values(self, state: State) -> dict[str, bool]:
        """Every atom of the problem, in declaration order, with its value in `state`."""
        return {a: a in state for a in self.atoms}
