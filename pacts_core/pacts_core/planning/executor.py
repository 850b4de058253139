"""The plan executor: Algorithm 1 of the paper, driven by ticks, free of ROS.

Plan from the current symbolic state, run the first step's skill, read the state from the
thresholded, debounced beliefs (or an oracle), stop the skill when its PDDL effects hold or it
times out, and go on until the goal holds. Unlike executors that write an action's effects
into the state when it ends, every effect here is sensed, so a perturbation that undoes one
is seen. Replanning happens only when literals the remaining plan needs break (see monitor),
is counted and bounded, and never retries a step that keeps failing from the same state.
"""

import dataclasses
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence

from pacts_core.planning.config import ExecutorConfig
from pacts_core.planning.errors import PlanningError, UnknownNameError, UnsolvableGoalError
from pacts_core.planning.events import Event, EventKind, PlanState
from pacts_core.planning.monitor import monitor_plan, still_needed
from pacts_core.planning.planner import Planner
from pacts_core.planning.problem import PlanningProblem
from pacts_core.planning.skills import SkillHandle
from pacts_core.planning.state_source import DebouncedState
from pacts_core.planning.symbolic import Conditions, GroundAction, State

Oracle = Callable[[], Mapping[str, bool | float]]

_FINAL_EVENT = {PlanState.SUCCEEDED: EventKind.SUCCEEDED, PlanState.FAILED: EventKind.FAILED,
                PlanState.CANCELED: EventKind.CANCELED}


def _names(items: Iterable[str]) -> str:
    return ", ".join(items)


class Executor:
    """Runs skills to reach PDDL goals; call `tick(now)` periodically (10-20 Hz).

    problem: the planning problem (atoms, actions, initial state).
    skills: skill name -> ground PDDL action it performs, e.g. {"pack_red": "(pack red)"}.
    handles: skill name -> SkillHandle that starts, stops and reports beliefs for it.
    oracle: ground-truth reader (atom -> bool), required when config.state_source == "oracle".
    initial_state: the state before any reading (atom -> bool, or the atoms that hold);
        defaults to the problem's initial state.
    """

    def __init__(self, *, problem: PlanningProblem, skills: Mapping[str, str],
                 handles: Mapping[str, SkillHandle], config: ExecutorConfig | None = None,
                 oracle: Oracle | None = None,
                 initial_state: Mapping[str, bool] | Iterable[str] | None = None):
        self.problem = problem
        self.config = config or ExecutorConfig()
        self._actions = self._check_skills(skills)
        self._handles = self._check_handles(handles)
        if (self.config.state_source == "oracle") != (oracle is not None):
            raise PlanningError(f"state_source '{self.config.state_source}' "
                                f"{'needs' if oracle is None else 'does not use'} an oracle")
        self._oracle = oracle
        self._skill_of = {action.name: skill for skill, action in self._actions.items()}
        self._planner = Planner(problem=problem, actions=list(self._skill_of),
                                engine=self.config.engine,
                                step_order=self._step_order(self.config.step_order))
        start = problem.initial_state if initial_state is None else problem.state(initial_state)
        self._tracker = DebouncedState(atoms=problem.atoms, initial=start,
                                       threshold=self.config.threshold,
                                       debounce=self.config.debounce,
                                       fall_hold_s=self.config.fall_hold_s)
        self._status = PlanState.IDLE
        self._goal: Conditions | None = None
        self._goal_text = ""
        self._plan: list[GroundAction] = []
        self._monitors = []
        self._step = 0
        self._active: str | None = None
        self._started_at = 0.0
        self._step_start_state: State = frozenset()
        self._resume_at = 0.0
        self._waiting_since: float | None = None  # since when the next step waits for its skill
        self._replans = 0
        self._message = ""
        self._failures: Counter[tuple[str, State]] = Counter()
        self._now = 0.0
        self._outbox: list[Event] = []

    def _check_skills(self, skills: Mapping[str, str]) -> dict[str, GroundAction]:
        if not skills:
            raise PlanningError("the executor needs at least one skill")
        actions: dict[str, GroundAction] = {}
        for skill, text in skills.items():
            try:
                actions[skill] = self.problem.action(text)
            except PlanningError as exc:
                raise type(exc)(f"skill '{skill}': {exc}") from exc
        seen: dict[str, str] = {}
        for skill, action in actions.items():
            if action.name in seen:
                raise PlanningError(f"skills '{seen[action.name]}' and '{skill}' both perform "
                                    f"{action.name}; one skill per action")
            seen[action.name] = skill
        return actions

    def _step_order(self, skills: Sequence[str]) -> list[str]:
        if unknown := [s for s in skills if s not in self._actions]:
            raise PlanningError(f"step_order names unknown skill(s) {unknown}; skills: "
                                f"{sorted(self._actions)}")
        return [self._actions[s].name for s in skills]

    def _check_handles(self, handles: Mapping[str, SkillHandle]) -> dict[str, SkillHandle]:
        unknown = sorted(set(handles) - set(self._actions))
        if unknown:
            raise UnknownNameError(f"handles given for unknown skills {unknown}; the skills are "
                                   f"{sorted(self._actions)}")
        missing = sorted(set(self._actions) - set(handles))
        if missing:
            raise PlanningError(f"skills {missing} have no handle")
        for skill, handle in handles.items():
            if not isinstance(handle, SkillHandle):
                raise TypeError(f"handle of skill '{skill}' lacks start/stop/beliefs: {handle!r}")
        return dict(handles)

    # ----- what the planner node publishes ----------------------------------------------

    @property
    def status(self) -> PlanState:
        return self._status

    @property
    def goal(self) -> str:
        return self._goal_text

    @property
    def symbolic_state(self) -> dict[str, bool]:
        return self.problem.state_values(self._tracker.state)

    @property
    def plan(self) -> tuple[str, ...]:
        return tuple(a.name for a in self._plan)

    @property
    def step(self) -> int:
        return self._step

    @property
    def active_skill(self) -> str:
        return self._active or ""

    @property
    def replans(self) -> int:
        return self._replans

    @property
    def message(self) -> str:
        return self._message

    # ----- commands -----------------------------------------------------------------------

    def reconfigure(self, **changes: object) -> ExecutorConfig:
        """Change settings while running (threshold, debounce, timeouts, limits); validated as a
        whole first, so a refused change leaves the executor as it was. engine and
        state_source and step_order fix what was built at construction and cannot change."""
        fixed = sorted(set(changes) & {"engine", "state_source", "step_order"})
        if fixed:
            raise ValueError(f"{', '.join(fixed)} cannot change while running: restart the "
                             f"executor")
        config = dataclasses.replace(self.config, **changes)  # __post_init__ validates
        self.config = config
        self._tracker.threshold, self._tracker.debounce = config.threshold, config.debounce
        self._tracker.fall_hold_s = config.fall_hold_s
        return config

    def reset_state(self, values: Mapping[str, bool] | Iterable[str]) -> None:
        """Take `values` as the symbolic state now, without debounce (e.g. a first reading)."""
        self._tracker.reset(self.problem.state(values))

    def set_goal(self, goal: str, now: float | None = None) -> list[str]:
        """Plan for `goal` (a PDDL formula) from the current state and start executing it.

        Returns the plan as ground actions. Raises PddlError / UnknownNameError for a bad
        goal and UnsolvableGoalError when no plan reaches it; the executor is then unchanged.
        """
        self._now = self._now if now is None else now
        parsed = self.problem.parse_goal(goal)
        if self._oracle is not None:
            self._tracker.reset(self._read_oracle())
        state = self._tracker.state
        plan = self._planner.plan(state, parsed)
        if plan is None:
            raise UnsolvableGoalError(f"goal {parsed.text} is unsolvable from the current "
                                      f"state: {self._planner.explain_unsolvable(state, parsed)}")
        self._stop_active(f"preempted by goal {parsed.text}")
        self._goal, self._goal_text = parsed, parsed.text
        self._replans = 0
        self._waiting_since = None
        self._failures.clear()
        self._set_plan(plan)
        self._status = PlanState.EXECUTING
        self._emit(EventKind.GOAL_ACCEPTED, f"plan: {_names(self.plan) or '(empty)'}")
        if not plan:
            self._finish(PlanState.SUCCEEDED, f"goal {parsed.text} already holds")
        return list(self.plan)

    def cancel(self, now: float | None = None) -> bool:
        """Stop the active skill and end the goal as CANCELED; False when nothing was running."""
        self._now = self._now if now is None else now
        if self._status is not PlanState.EXECUTING:
            return False
        self._stop_active("canceled")
        self._finish(PlanState.CANCELED, f"goal {self._goal_text} canceled")
        return True

    def tick(self, now: float) -> list[Event]:
        """Sense, monitor and act once; returns the events since the last call, in order."""
        self._now = now
        self._sense()
        if self._status is PlanState.EXECUTING:
            self._advance()
        events, self._outbox = self._outbox, []
        return events

    def run_until_done(self, clock: Callable[[], float], step_fn: Callable[[], None],
                       max_ticks: int = 100_000) -> list[Event]:
        """Tick until the goal ends, calling `step_fn` (advance the world) between ticks."""
        if self._status is PlanState.IDLE:
            raise PlanningError("run_until_done needs a goal: call set_goal first")
        events: list[Event] = []
        for _ in range(max_ticks):
            events.extend(self.tick(clock()))
            if self._status.terminal:
                return events
            step_fn()
        raise PlanningError(f"goal {self._goal_text} not done after {max_ticks} ticks; last "
                            f"message: {self._message}")

    # ----- one tick ------------------------------------------------------------------------

    def _read_oracle(self) -> State:
        """One oracle reading merged over the state, without debounce (oracles do not flicker)."""
        readings = self._oracle()
        read = self.problem.state({a: float(v) >= self.config.threshold
                                   for a, v in readings.items()})
        return (self._tracker.state - set(readings)) | read

    def _sense(self) -> None:
        if self._oracle is not None:
            readings, source = self._oracle(), "oracle"
        elif self._active is not None:
            readings, source = self._handles[self._active].beliefs(), f"skill '{self._active}'"
            if readings and self.config.belief_scope == "effects":
                readings = self._in_scope(readings)
        else:
            return
        if not readings:
            return
        flips = self._tracker.update(readings, source, self._now)
        if flips:
            self._emit(EventKind.ATOMS_CHANGED, _names(
                f"{atom} -> {str(value).lower()}" for atom, value in flips))

    def _in_scope(self, readings: Mapping[str, float]) -> dict[str, float]:
        """A skill speaks for the atoms its action changes; of any other atom it may only
        report that it no longer holds (how a perturbation shows), never that it now holds."""
        own = self._plan[self._step].effect.atoms
        return {atom: belief for atom, belief in readings.items()
                if atom in own or float(belief) < self.config.threshold
                or atom not in self.problem.atoms}  # unknown atoms go on to be named

    def _advance(self) -> None:
        if self._active is not None:
            self._watch_active()
        if self._status is not PlanState.EXECUTING:
            return
        state = self._tracker.state
        if self._goal.holds(state):
            self._stop_active("the goal holds")
            self._finish(PlanState.SUCCEEDED, f"goal {self._goal_text} holds")
            return
        if self._active is not None or self._now < self._resume_at:
            return
        broken = still_needed(self._monitors, self._step, self._goal).violated(state)
        if broken:
            where = (f"step {self._step} {self._plan[self._step].name} needs"
                     if self._step < len(self._plan) else "the plan ended but the goal needs")
            self._emit(EventKind.VIOLATION, f"{where} {_names(broken)}")
            self._replan(f"{_names(broken)} do not hold")
            if self._status is not PlanState.EXECUTING:
                return
        if self._skill_ready():
            self._start_step()

    def _skill_ready(self) -> bool:
        """Is the next step's skill ready? If not, say so once and wait, up to skill_wait_s."""
        skill = self._skill_of[self._plan[self._step].name]
        if self._ready(skill):
            self._waiting_since = None
            return True
        if self._waiting_since is None:
            self._waiting_since = self._now
            later = dict.fromkeys(self._skill_of[a.name] for a in self._plan[self._step:])
            absent = [s for s in later if s == skill or not self._ready(s)]
            self._emit(EventKind.WAITING, f"waiting for {skill} to become active (up to "
                                          f"{self.config.skill_wait_s:g} s); not active yet: "
                                          f"{_names(absent)}")
        elif self._now - self._waiting_since >= self.config.skill_wait_s:
            self._waiting_since = None
            self._finish(PlanState.FAILED, f"skill {skill} never became active within "
                                           f"{self.config.skill_wait_s:g} s")
        return False

    def _ready(self, skill: str) -> bool:
        return getattr(self._handles[skill], "ready", lambda: True)()

    def _watch_active(self) -> None:
        state, monitor, skill = self._tracker.state, self._monitors[self._step], self._active
        if monitor.action.effects_hold(state):
            self._stop_active(f"effects of {monitor.action.name} hold")
            self._resume_at = self._now + self.config.step_pause_s
            self._emit(EventKind.STEP_SUCCEEDED, f"{skill} achieved {monitor.action.effect.text}")
            self._step += 1
            return
        broken = monitor.during.violated(state)
        if broken:
            own_broken = monitor.own.violated(state)
            self._emit(EventKind.VIOLATION, f"while {skill} runs, the plan needs {_names(broken)}")
            if own_broken:
                self._stop_active(f"its preconditions {_names(own_broken)} broke")
            self._replan(f"{_names(broken)} broke while {skill} ran", keep_active=not own_broken)
            return
        fault = getattr(self._handles[skill], "fault", lambda: None)()
        elapsed = self._now - self._started_at
        if fault:
            self._fail_step(monitor, state, EventKind.SKILL_FAULT, f"{skill} failed: {fault}",
                            f"{skill} failed")
        elif elapsed >= self.config.skill_timeout_s:
            self._fail_step(monitor, state, EventKind.SKILL_TIMEOUT,
                            f"{skill} did not achieve {monitor.action.effect.text} within "
                            f"{self.config.skill_timeout_s} s", f"{skill} timed out")

    def _fail_step(self, monitor, state: State, kind: EventKind, what: str, reason: str) -> None:
        self._stop_active(what)
        self._resume_at = self._now + self.config.step_pause_s
        if self.config.rollback_failed_steps:
            state = self._roll_back(monitor.action)
        self._failures[(monitor.action.name, state)] += 1
        failures = self._failures[(monitor.action.name, state)]
        self._emit(kind, f"{what} (failure {failures} of {self.config.max_step_failures} "
                         "allowed from this state)")
        self._replan(reason)

    def _roll_back(self, action: GroundAction) -> State:
        """The atoms `action` changes take their values from when its step started."""
        touched, now = action.touched, self._tracker.state
        state = (now - touched) | (self._step_start_state & touched)
        if state != now:
            self._tracker.reset(state)
            self._emit(EventKind.ATOMS_CHANGED, "rolled back after the failed step: " + _names(
                f"{atom} -> {str(atom in state).lower()}" for atom in sorted(state ^ now)))
        return state

    def _replan(self, reason: str, keep_active: bool = False) -> None:
        """Plan again from the sensed state (from the active step's outcome, if it goes on)."""
        if self._replans >= self.config.max_replans:
            self._stop_active("giving up")
            self._finish(PlanState.FAILED, f"gave up after {self._replans} replans; last "
                                           f"reason: {reason}")
            return
        self._replans += 1
        self._status = PlanState.PLANNING
        self._emit(EventKind.REPLANNING, reason)
        prefix = [self._plan[self._step]] if keep_active else []
        start = prefix[0].apply(self._tracker.state) if keep_active else self._tracker.state
        limit = self.config.max_step_failures
        excluded = sorted(a for (a, s), n in self._failures.items() if s == start and n >= limit)
        plan = self._planner.plan(start, self._goal, exclude=excluded)
        if plan is None:
            why = self._planner.explain_unsolvable(start, self._goal, exclude=excluded)
            if excluded:
                why += (f" (not retried after failing {limit} times from this state: "
                        f"{_names(excluded)})")
            self._stop_active("no plan")
            self._finish(PlanState.FAILED, f"no plan reaches {self._goal_text} after "
                                           f"'{reason}': {why}")
            return
        self._set_plan(prefix + plan)
        self._status = PlanState.EXECUTING
        self._emit(EventKind.REPLANNED, f"{reason}; plan: {_names(self.plan)}")

    # ----- helpers -------------------------------------------------------------------------

    def _set_plan(self, plan: list[GroundAction]) -> None:
        self._plan = plan
        self._monitors = monitor_plan(plan, self._goal)
        self._step = 0

    def _start_step(self) -> None:
        action = self._plan[self._step]
        skill = self._skill_of[action.name]
        self._handles[skill].start()
        self._active, self._started_at = skill, self._now
        self._step_start_state = self._tracker.state
        self._emit(EventKind.SKILL_STARTED,
                   f"{skill} runs {action.name} (step {self._step + 1} of {len(self._plan)})")

    def _stop_active(self, reason: str) -> None:
        if self._active is None:
            return
        skill = self._active
        self._handles[skill].stop()
        self._active = None
        self._emit(EventKind.SKILL_STOPPED, f"{skill} stopped: {reason}")

    def _finish(self, status: PlanState, message: str) -> None:
        self._status = status
        self._emit(_FINAL_EVENT[status], message)

    def _emit(self, kind: EventKind, message: str) -> None:
        self._message = message
        self._outbox.append(Event(kind=kind, time=self._now, goal=self._goal_text,
                                  state=self._status, plan=self.plan, step=self._step,
                                  active_skill=self.active_skill, replans=self._replans,
                                  message=message))
