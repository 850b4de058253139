"""Plan from any symbolic state to a goal with a unified-planning engine.

The UP problem is compiled once: grounded on the executable actions, then through UP's
negative-conditions remover (pyperplan handles positive STRIPS only). A replan then only sets
the initial values of the atoms that changed since the last call and the goal literals on the
compiled problem, and calls the engine: no re-parsing and no re-compilation per replan.

Engines: "pyperplan" runs in process (a few ms on the shipped domains); "fast-downward" runs
the Fast Downward binary in a subprocess (100-300 ms of start-up, scales to large domains).
Any other UP one-shot engine name installed here is accepted as well.

`step_order` names actions that go first, in that order, wherever a plan's steps may run in
either order (e.g. tall objects before short ones, whose grasp could topple a tall neighbour).
"""

from collections.abc import Iterable, Sequence

import unified_planning.exceptions
from unified_planning.engines import CompilationKind, PlanGenerationResultStatus
from unified_planning.engines.compilers import NegativeConditionsRemover
from unified_planning.shortcuts import Not, OneshotPlanner, get_environment

from pacts_core.planning.errors import PlanningError
from pacts_core.planning.problem import PlanningProblem
from pacts_core.planning.symbolic import Conditions, GroundAction, State

_SOLVED = (PlanGenerationResultStatus.SOLVED_SATISFICING,
           PlanGenerationResultStatus.SOLVED_OPTIMALLY)
_UNSOLVABLE = (PlanGenerationResultStatus.UNSOLVABLE_PROVEN,
               PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY)


def _make_engine(name: str):
    env = get_environment()
    env.credits_stream = None  # UP prints engine credits on every engine creation otherwise
    try:
        engine = OneshotPlanner(name=name)
    except unified_planning.exceptions.UPException as exc:
        installed = sorted(env.factory.engines)
        raise PlanningError(f"unknown planning engine '{name}'; installed: {installed}") from exc
    engine.skip_checks = True  # the compiled problem's kind was checked once, at construction
    return engine


class Planner:
    """Plans over the given ground actions (default: all of the problem's)."""

    def __init__(self, *, problem: PlanningProblem, actions: Iterable[str] | None = None,
                 engine: str = "pyperplan", step_order: Sequence[str] = ()):
        self.problem = problem
        self.engine_name = engine
        names = list(problem.actions) if actions is None else [problem.action(a).name
                                                              for a in actions]
        if not names:
            raise PlanningError("a planner needs at least one action")
        self.actions: dict[str, GroundAction] = {n: problem.actions[n] for n in names}
        ordered = [problem.action(a).name for a in step_order]
        if stray := [a for a in ordered if a not in self.actions]:
            raise PlanningError(f"step_order names action(s) {stray} the planner does not use; "
                                f"it plans with {sorted(self.actions)}")
        if len(set(ordered)) != len(ordered):
            raise PlanningError(f"step_order names an action twice: {list(step_order)}")
        self.step_order = ordered
        self._compile()
        self._engine = _make_engine(engine)
        if not self._engine.supports(self._compiled.kind):
            raise PlanningError(f"engine '{engine}' cannot solve problems of kind "
                                f"{self._compiled.kind.features}")

    def _compile(self) -> None:
        """Ground problem restricted to our actions, negative conditions compiled away.

        The goal used for compiling is the negation of every atom, so that the compiler makes a
        negation twin for each atom; the compiled goals list them in order: atom -> twin.
        """
        grounded = self.problem.up_grounded.clone()
        grounded.clear_actions()
        grounded.add_actions(self.problem.up_actions[n] for n in self.actions)
        grounded.clear_goals()
        for atom in self.problem.atoms:
            grounded.add_goal(Not(self.problem.up_fluent(atom)))
        result = NegativeConditionsRemover().compile(
            grounded, CompilationKind.NEGATIVE_CONDITIONS_REMOVING)
        self._compiled = result.problem
        self._twin = dict(zip(self.problem.atoms, self._compiled.goals, strict=True))
        self._action_of = dict(zip(self._compiled.actions, self.actions.values(), strict=True))
        self._all_compiled_actions = list(self._compiled.actions)
        self._excluded: frozenset[str] = frozenset()
        self._last_state: State | None = None

    def _set_state(self, state: State) -> None:
        changed = self.problem.atoms if self._last_state is None else state ^ self._last_state
        for atom in changed:
            value = atom in state
            self._compiled.set_initial_value(self.problem.up_fluent(atom), value)
            self._compiled.set_initial_value(self._twin[atom], not value)
        self._last_state = state

    def _set_goal(self, goal: Conditions) -> None:
        self._compiled.clear_goals()
        for atom in sorted(goal.true):
            self._compiled.add_goal(self.problem.up_fluent(atom))
        for atom in sorted(goal.false):
            self._compiled.add_goal(self._twin[atom])

    def _set_excluded(self, excluded: frozenset[str]) -> None:
        if excluded == self._excluded:
            return
        self._compiled.clear_actions()
        self._compiled.add_actions(a for a in self._all_compiled_actions
                                   if self._action_of[a].name not in excluded)
        self._excluded = excluded

    def plan(self, state: State, goal: Conditions,
             exclude: Iterable[str] = ()) -> list[GroundAction] | None:
        """A plan from `state` to `goal` avoiding the `exclude`d actions, or None if none exists."""
        if goal.holds(state):
            return []
        excluded = frozenset(exclude)
        self._set_state(state)
        self._set_goal(goal)
        self._set_excluded(excluded)
        result = self._engine.solve(self._compiled)
        if result.status in _UNSOLVABLE:
            return None
        if result.status not in _SOLVED:
            raise PlanningError(f"engine '{self.engine_name}' ended with {result.status.name} "
                                f"planning for {goal.text}")
        plan = [self._action_of[step.action] for step in result.plan.actions]
        self._validate(plan, state, goal)
        return order_steps(plan, state, self.step_order)

    def _validate(self, plan: Sequence[GroundAction], state: State, goal: Conditions) -> None:
        """Replay the plan symbolically: a wrong plan would drive a robot, so never trust one."""
        for i, action in enumerate(plan):
            if not action.applicable(state):
                raise PlanningError(f"engine '{self.engine_name}' returned a plan whose step {i} "
                                    f"{action.name} is not applicable: "
                                    f"{action.precondition.violated(state)}")
            state = action.apply(state)
        if not goal.holds(state):
            raise PlanningError(f"engine '{self.engine_name}' returned a plan that misses "
                                f"{goal.violated(state)}")

    def explain_unsolvable(self, state: State, goal: Conditions,
                           exclude: Iterable[str] = ()) -> str:
        """Why no plan exists, as precisely as a cheap delete-relaxed check can tell."""
        excluded = frozenset(exclude)
        usable = [a for n, a in self.actions.items() if n not in excluded]
        deletes = frozenset().union(*(a.effect.false for a in usable))
        reasons = [f"no available action makes {a} false"
                   for a in sorted((goal.false & state) - deletes)]
        reachable, grew = set(state), True
        while grew:  # atoms some sequence could make true, ignoring deletes and negations
            grew = False
            for action in usable:
                if action.precondition.true <= reachable and not action.effect.true <= reachable:
                    reachable |= action.effect.true
                    grew = True
        for atom in sorted(goal.true - reachable):
            adders = [a for a in usable if atom in a.effect.true]
            if not adders:
                reasons.append(f"no available action makes {atom} true")
                continue
            blocked = "; ".join(f"{a.name} needs {_names(sorted(a.precondition.true - reachable))}"
                                for a in adders)
            reasons.append(f"{atom} is out of reach from this state: {blocked}")
        if reasons:
            return "; ".join(reasons)
        return (f"the planner ({self.engine_name}) found no sequence of the available actions "
                f"that reaches the goal")


def commute(first: GroundAction, second: GroundAction, state: State) -> bool:
    """Both orders of the two steps apply from `state` and end in the same state."""
    if not (first.applicable(state) and second.applicable(state)):
        return False
    after_first, after_second = first.apply(state), second.apply(state)
    return (second.applicable(after_first) and first.applicable(after_second)
            and second.apply(after_first) == first.apply(after_second))


def order_steps(plan: Sequence[GroundAction], state: State,
                step_order: Sequence[str]) -> list[GroundAction]:
    """The plan with its steps moved towards `step_order` (action names, first first; the others
    after them, as planned) wherever two neighbours commute: the same goal, the same end state."""
    # UP's SequentialPlan deordering keeps every pair of steps that touch a common fluent: each
    # pick_place reads and sets (gripper_empty), so it would find no freedom at all.
    rank = {name: i for i, name in enumerate(step_order)}
    plan = list(plan)
    moved = True
    while moved:  # a bubble sort, swapping only neighbours that commute where they stand
        moved = False
        before = state
        for i in range(len(plan) - 1):
            first, second = plan[i], plan[i + 1]
            if (rank.get(second.name, len(rank)) < rank.get(first.name, len(rank))
                    and commute(first, second, before)):
                plan[i], plan[i + 1] = second, first
                moved = True
            before = plan[i].apply(before)
    return plan


def _names(atoms: Iterable[str]) -> str:
    return ", ".join(atoms)
