"""The plan executor (Algorithm 1) against a small fake world: scripted atoms, no physics.

FakeWorld holds the true atoms; a FakeSkill, while running, changes them on a script (tick k
of its run -> atoms to set) and reports beliefs = the world's atoms it models, optionally
with injected belief flicker. Perturbations edit the world between ticks.
"""

from itertools import combinations
from pathlib import Path

import pytest
from pacts_core.planning.config import ExecutorConfig
from pacts_core.planning.errors import (
    PddlError,
    PlanningError,
    UnknownNameError,
    UnsolvableGoalError,
)
from pacts_core.planning.events import EventKind, PlanState
from pacts_core.planning.executor import Executor
from pacts_core.planning.problem import PlanningProblem

PDDL = Path(__file__).resolve().parents[1] / "pddl"
COLORS = ["red", "green", "blue", "yellow"]
DT = 0.05  # a 20 Hz tick, the cube-packing control rate


class FakeWorld:
    def __init__(self, atoms: set[str], universe: tuple[str, ...]):
        self.atoms = set(atoms)
        self.universe = universe
        self.time = 0.0
        self.skills: list[FakeSkill] = []
        self.tick_hooks = []  # callables run once per step: perturbations

    def step(self) -> None:
        self.time += DT
        for skill in self.skills:
            skill.advance()
        for hook in self.tick_hooks:
            hook(self)

    def oracle(self) -> dict[str, bool]:
        return {a: a in self.atoms for a in self.universe}


class FakeSkill:
    def __init__(self, world: FakeWorld, script: dict[int, dict[str, bool]]):
        self.world = world
        self.script = script
        self.flicker: dict[int, dict[str, float]] = {}  # run tick -> beliefs to report instead
        self.running = False
        self.ticks = 0
        self.starts = 0
        self.stops = 0
        world.skills.append(self)

    def start(self) -> None:
        self.running, self.ticks = True, 0
        self.starts += 1

    def stop(self) -> None:
        self.running = False
        self.stops += 1

    def advance(self) -> None:
        if not self.running:
            return
        self.ticks += 1
        for atom, value in self.script.get(self.ticks, {}).items():
            (self.world.atoms.add if value else self.world.atoms.discard)(atom)

    def beliefs(self) -> dict[str, float] | None:
        if self.ticks == 0:
            return None  # no sample yet since start
        beliefs = {a: 1.0 if a in self.world.atoms else 0.0 for a in self.world.universe}
        beliefs.update(self.flicker.get(self.ticks, {}))
        return beliefs


def pack_script(color: str) -> dict[int, dict[str, bool]]:
    """Grasp at run tick 3, release in the container at run tick 6."""
    return {3: {f"(holding {color})": True, "(gripper_empty)": False},
            6: {f"(packed {color})": True, f"(holding {color})": False, "(gripper_empty)": True}}


@pytest.fixture(scope="module")
def cubes() -> PlanningProblem:
    return PlanningProblem.from_files(PDDL / "cube_packing" / "domain.pddl",
                                      PDDL / "cube_packing" / "problem.pddl")


@pytest.fixture(scope="module")
def push() -> PlanningProblem:
    return PlanningProblem.from_files(PDDL / "push_barrier" / "domain.pddl",
                                      PDDL / "push_barrier" / "problem.pddl")


def cube_setup(problem, config=None, scripts=None, oracle=False, colors=COLORS):
    world = FakeWorld(problem.initial_state, problem.atoms)
    scripts = scripts or {}
    handles = {f"pack_{c}": FakeSkill(world, scripts.get(c, pack_script(c))) for c in colors}
    executor = Executor(problem=problem, skills={f"pack_{c}": f"(pack {c})" for c in colors},
                        handles=handles, config=config or ExecutorConfig(),
                        oracle=world.oracle if oracle else None)
    return world, handles, executor


def run(executor, world, max_ticks=2000):
    return executor.run_until_done(lambda: world.time, world.step, max_ticks=max_ticks)


def kinds(events):
    return [e.kind for e in events]


def test_every_nonempty_subset_of_cubes_is_reached_without_replanning(cubes):
    for k in range(1, len(COLORS) + 1):
        for subset in combinations(COLORS, k):
            world, handles, executor = cube_setup(cubes)
            goal = "(and " + " ".join(f"(packed {c})" for c in subset) + ")"
            plan = executor.set_goal(goal)
            assert sorted(plan) == sorted(f"(pack {c})" for c in subset)
            events = run(executor, world)
            assert executor.status is PlanState.SUCCEEDED, executor.message
            assert executor.replans == 0
            assert {a for a in world.atoms if a.startswith("(packed")} == {
                f"(packed {c})" for c in subset}
            assert all(handles[f"pack_{c}"].starts == (c in subset) for c in COLORS)
            assert kinds(events).count(EventKind.STEP_SUCCEEDED) == k


def test_events_report_each_transition_with_plan_status_fields(cubes):
    world, handles, executor = cube_setup(cubes)
    executor.set_goal("(packed red)", now=0.0)
    events = run(executor, world)
    assert kinds(events) == [EventKind.GOAL_ACCEPTED, EventKind.SKILL_STARTED,
                             EventKind.ATOMS_CHANGED, EventKind.ATOMS_CHANGED,
                             EventKind.SKILL_STOPPED, EventKind.STEP_SUCCEEDED,
                             EventKind.SUCCEEDED]
    started = events[1]
    assert (started.goal, started.state, started.plan, started.step, started.active_skill,
            started.replans) == ("(packed red)", PlanState.EXECUTING, ("(pack red)",), 0,
                                 "pack_red", 0)
    assert int(events[-1].state) == 3 and events[-1].step == 1  # PlanStatus.SUCCEEDED
    assert [int(s) for s in PlanState] == [0, 1, 2, 3, 4, 5]
    assert "(packed red) -> true" in events[3].message
    # Debounce 2 at 20 Hz: the release (world tick 6 of the run) is adopted one tick later.
    assert events[-1].time == pytest.approx(7 * DT)
    assert handles["pack_red"].stops == 1 and not handles["pack_red"].running


def test_unpacking_a_packed_cube_mid_skill_is_seen_and_replanned(cubes):
    world, handles, executor = cube_setup(cubes)
    executor.set_goal("(and (packed red) (packed green))")
    first, second = (handles[executor.plan[0].replace("(pack ", "pack_")[:-1]],
                     handles[executor.plan[1].replace("(pack ", "pack_")[:-1]])
    first_atom = "(packed " + executor.plan[0][6:-1] + ")"

    def unpack_when_second_grasps(w):
        if second.running and second.ticks == 4 and first_atom in w.atoms:
            w.atoms.discard(first_atom)  # the cube goes back to its start region

    world.tick_hooks.append(unpack_when_second_grasps)
    events = run(executor, world)
    assert executor.status is PlanState.SUCCEEDED, executor.message
    violations = [e for e in events if e.kind is EventKind.VIOLATION]
    assert len(violations) == 1 and first_atom in violations[0].message
    assert executor.replans == 1
    # The running skill was not interrupted: it finished, then the unpacked cube was redone.
    assert second.starts == 1 and first.starts == 2
    assert {"(packed red)", "(packed green)"} <= world.atoms


def push_setup(problem, script_overrides=None):
    world = FakeWorld(problem.initial_state, problem.atoms)
    scripts = {"open_barrier": {2: {"(barrier_open)": True}}}
    for b in ("t", "l"):
        scripts[f"push_through_{b}"] = {6: {f"(through {b})": True}}
        scripts[f"align_{b}"] = {5: {f"(aligned {b})": True}}
    scripts.update(script_overrides or {})
    handles = {name: FakeSkill(world, s) for name, s in scripts.items()}
    skills = {"open_barrier": "(open_barrier)", "align_t": "(align t)", "align_l": "(align l)",
              "push_through_t": "(push_through t)", "push_through_l": "(push_through l)"}
    return world, handles, Executor(problem=problem, skills=skills, handles=handles)


def test_closing_the_barrier_mid_transit_stops_the_skill_and_replans(push):
    world, handles, executor = push_setup(push)
    executor.set_goal("(and (aligned t) (aligned l))")
    closed = []

    def close_once(w):
        active = handles[executor.active_skill] if executor.active_skill else None
        if not closed and executor.active_skill.startswith("push_through") and active.ticks == 3:
            w.atoms.discard("(barrier_open)")
            closed.append(executor.active_skill)

    world.tick_hooks.append(close_once)
    events = run(executor, world)
    assert executor.status is PlanState.SUCCEEDED, executor.message
    assert executor.replans == 1
    violation = next(e for e in events if e.kind is EventKind.VIOLATION)
    assert "(barrier_open)" in violation.message
    replanned = next(e for e in events if e.kind is EventKind.REPLANNED)
    assert replanned.plan[0] == "(open_barrier)"  # the planner reopens it before passing
    assert handles["open_barrier"].starts == 2
    # The transit skill that lost its precondition was stopped, not left running.
    assert handles[closed[0]].starts == 2


def test_unsolvable_goals_are_refused_with_their_reason(cubes):
    world, handles, executor = cube_setup(cubes, colors=["red", "green"])
    with pytest.raises(UnsolvableGoalError, match="no available action makes \\(packed blue\\)"):
        executor.set_goal("(packed blue)")
    with pytest.raises(UnsolvableGoalError, match="\\(holding red\\) true"):
        executor.set_goal("(holding red)")
    assert executor.status is PlanState.IDLE and executor.plan == ()
    assert all(h.starts == 0 for h in handles.values())


def test_a_goal_made_unreachable_mid_run_fails_with_its_reason(cubes):
    # pack_red drops green into a state the domain cannot leave: (holding green) forever.
    script = {3: {"(holding green)": True, "(gripper_empty)": False}}
    config = ExecutorConfig(skill_timeout_s=1.0, rollback_failed_steps=False)
    world, handles, executor = cube_setup(cubes, scripts={"red": script}, config=config)
    executor.set_goal("(packed red)")
    events = run(executor, world)
    assert executor.status is PlanState.FAILED
    assert events[-1].kind is EventKind.FAILED
    assert "no plan reaches (packed red)" in executor.message
    assert "(pack red) needs (gripper_empty)" in executor.message
    assert not handles["pack_red"].running


def test_bad_goals_and_names_raise_clear_errors(cubes):
    world, handles, executor = cube_setup(cubes)
    with pytest.raises(UnknownNameError, match="unknown predicate 'pakced'"):
        executor.set_goal("(pakced red)")
    with pytest.raises(UnknownNameError, match="unknown object 'purple'"):
        executor.set_goal("(packed purple)")
    with pytest.raises(PddlError, match="missing 1 closing"):
        executor.set_goal("(and (packed red)")
    skills = {"pack_red": "(pack red)"}
    with pytest.raises(UnknownNameError, match="unknown skills \\['pack_pink'\\]"):
        Executor(problem=cubes, skills=skills,
                 handles={"pack_red": handles["pack_red"], "pack_pink": handles["pack_blue"]})
    with pytest.raises(UnknownNameError, match="skill 'pack_pink': unknown object 'pink'"):
        Executor(problem=cubes, skills={"pack_pink": "(pack pink)"},
                 handles={"pack_pink": handles["pack_red"]})
    with pytest.raises(UnknownNameError, match="skill 'grab': unknown action 'grab'"):
        Executor(problem=cubes, skills={"grab": "(grab red)"},
                 handles={"grab": handles["pack_red"]})
    with pytest.raises(PlanningError, match="\\['pack_green'\\] have no handle"):
        Executor(problem=cubes, skills={**skills, "pack_green": "(pack green)"},
                 handles={"pack_red": handles["pack_red"]})
    with pytest.raises(PlanningError, match="both perform \\(pack red\\)"):
        Executor(problem=cubes, skills={**skills, "again": "(pack red)"},
                 handles={"pack_red": handles["pack_red"], "again": handles["pack_blue"]})
    with pytest.raises(TypeError, match="lacks start/stop/beliefs"):
        Executor(problem=cubes, skills=skills, handles={"pack_red": object()})


def test_step_order_runs_those_skills_first_and_is_fixed_at_start(cubes):
    config = ExecutorConfig(step_order=("pack_yellow", "pack_blue"))
    world, handles, executor = cube_setup(cubes, config)
    plan = executor.set_goal("(and (packed red) (packed green) (packed blue) (packed yellow))")
    assert plan[:2] == ["(pack yellow)", "(pack blue)"]
    run(executor, world)
    assert executor.status is PlanState.SUCCEEDED, executor.message
    with pytest.raises(ValueError, match="step_order cannot change"):
        executor.reconfigure(step_order=("pack_red",))
    with pytest.raises(PlanningError,
                       match="step_order names unknown skill\\(s\\) \\['pack_pink'\\]"):
        cube_setup(cubes, ExecutorConfig(step_order=("pack_pink",)))


def test_unknown_atoms_in_beliefs_are_named(cubes):
    world, handles, executor = cube_setup(cubes)
    handles["pack_red"].flicker = {1: {"(packed pink)": 1.0}}
    executor.set_goal("(packed red)")
    with pytest.raises(UnknownNameError, match="skill 'pack_red' reported unknown atoms "
                                               "\\['\\(packed pink\\)'\\]"):
        run(executor, world)


@pytest.mark.parametrize("debounce, replanned", [(2, False), (1, True)])
def test_belief_flicker_does_not_cause_replans(cubes, debounce, replanned):
    world, handles, executor = cube_setup(cubes, config=ExecutorConfig(debounce=debounce))
    executor.set_goal("(and (packed red) (packed green))")
    second = handles[executor.plan[1].replace("(pack ", "pack_")[:-1]]
    first_atom = "(packed " + executor.plan[0][6:-1] + ")"
    # One reading in which the first cube looks unpacked, and one that doubts the second's grasp.
    second.flicker = {2: {first_atom: 0.2}, 4: {"(gripper_empty)": 0.9}}
    events = run(executor, world)
    assert executor.status is PlanState.SUCCEEDED, executor.message
    # With debounce 1 (no debounce) the same flicker replans: the debounce is what prevents it.
    # (Twice: once when the cube looks unpacked, once when it looks packed again.)
    assert (executor.replans > 0) == replanned
    assert (EventKind.VIOLATION in kinds(events)) == replanned


def test_atoms_no_remaining_step_needs_do_not_cause_replans(cubes):
    world, handles, executor = cube_setup(cubes)
    world.atoms.add("(packed blue)")
    executor.reset_state(world.atoms)
    executor.set_goal("(packed red)")

    def unpack_blue(w):
        if handles["pack_red"].ticks == 2:
            w.atoms.discard("(packed blue)")

    world.tick_hooks.append(unpack_blue)
    events = run(executor, world)
    assert executor.status is PlanState.SUCCEEDED
    assert any("(packed blue) -> false" in e.message for e in events)  # it was seen ...
    assert executor.replans == 0 and EventKind.VIOLATION not in kinds(events)  # ... and ignored


def test_a_timed_out_skill_replans_then_fails_within_the_bound(cubes):
    config = ExecutorConfig(skill_timeout_s=1.0, max_step_failures=2)
    world, handles, executor = cube_setup(cubes, config=config, scripts={"red": {}})
    executor.set_goal("(packed red)")
    events = run(executor, world)
    assert executor.status is PlanState.FAILED
    assert kinds(events).count(EventKind.SKILL_TIMEOUT) == 2
    assert executor.replans == 2 and handles["pack_red"].starts == 2
    assert "not retried after failing 2 times from this state: (pack red)" in executor.message
    assert events[-1].time == pytest.approx(2.0, abs=2 * DT)  # two timeouts, no third try


def stuck_holding(color: str) -> dict[int, dict[str, bool]]:
    """Grasps at run tick 3, then never lets go: the way a slipped pick ends."""
    return {3: {f"(holding {color})": True, "(gripper_empty)": False}}


@pytest.mark.parametrize("rollback", [True, False])
def test_a_skill_that_times_out_half_way_is_rolled_back_and_retried(cubes, rollback):
    config = ExecutorConfig(skill_timeout_s=1.0, max_step_failures=3,
                            rollback_failed_steps=rollback)
    world, handles, executor = cube_setup(cubes, config=config, scripts={"red": stuck_holding(
        "red")})
    executor.set_goal("(packed red)")
    # The second try works (the robot went home in between).
    world.tick_hooks.append(lambda w: handles["pack_red"].starts == 2 and handles[
        "pack_red"].script.update(pack_script("red")))
    events = run(executor, world)
    if rollback:
        assert executor.status is PlanState.SUCCEEDED and handles["pack_red"].starts == 2
        assert any("rolled back after the failed step" in e.message and
                   "(gripper_empty) -> true" in e.message for e in events)
    else:  # (gripper_empty) is false and no action applies: the dead end rollback avoids
        assert executor.status is PlanState.FAILED and handles["pack_red"].starts == 1
        assert "no plan reaches (packed red)" in executor.message


def test_after_a_step_ends_or_fails_the_next_waits_for_the_step_pause(cubes):
    config = ExecutorConfig(skill_timeout_s=1.0, step_pause_s=0.5, max_step_failures=2)
    world, handles, executor = cube_setup(cubes, config=config, scripts={"red": {}})
    executor.set_goal("(packed red)")
    events = run(executor, world)
    starts = [e.time for e in events if e.kind is EventKind.SKILL_STARTED]
    timeout = next(e.time for e in events if e.kind is EventKind.SKILL_TIMEOUT)
    assert len(starts) == 2 and starts[1] - timeout == pytest.approx(0.5, abs=2 * DT)
    world, handles, executor = cube_setup(cubes, config=config)
    executor.set_goal("(and (packed red) (packed blue))")
    events = run(executor, world)
    assert executor.status is PlanState.SUCCEEDED
    done = next(e.time for e in events if e.kind is EventKind.STEP_SUCCEEDED)
    second = [e.time for e in events if e.kind is EventKind.SKILL_STARTED][1]
    assert second - done == pytest.approx(0.5, abs=2 * DT)


def test_a_skill_that_reports_a_fault_fails_at_once_without_waiting_for_the_timeout(cubes):
    config = ExecutorConfig(skill_timeout_s=30.0, max_step_failures=2)
    world, handles, executor = cube_setup(cubes, config=config, scripts={"red": {}})
    handles["pack_red"].fault = lambda: "node /pack_red is gone"
    executor.set_goal("(packed red)")
    events = run(executor, world)
    assert executor.status is PlanState.FAILED
    assert kinds(events).count(EventKind.SKILL_FAULT) == 2
    assert any("node /pack_red is gone" in e.message for e in events)
    assert events[-1].time < 1.0  # long before the 30 s timeout


@pytest.mark.parametrize("scope,yellow_runs", [("effects", 1), ("all", 0)])
def test_a_skill_cannot_make_true_an_atom_its_action_does_not_change(cubes, scope, yellow_runs):
    world, handles, executor = cube_setup(cubes, config=ExecutorConfig(belief_scope=scope))
    # A false claim of the red skill about a cube it does not touch:
    handles["pack_red"].flicker = {t: {"(packed yellow)": 1.0} for t in range(1, 8)}
    executor.set_goal("(and (packed red) (packed yellow))")
    run(executor, world)
    assert executor.status is PlanState.SUCCEEDED
    assert handles["pack_yellow"].starts == yellow_runs  # with "all", the claim skips yellow


def test_max_replans_bounds_replanning(cubes):
    config = ExecutorConfig(skill_timeout_s=0.5, max_replans=0)
    world, handles, executor = cube_setup(cubes, config=config, scripts={"red": {}})
    executor.set_goal("(packed red)")
    run(executor, world)
    assert executor.status is PlanState.FAILED and executor.replans == 0
    assert executor.message.startswith("gave up after 0 replans; last reason: pack_red timed out")


def test_oracle_state_source_needs_no_beliefs(cubes):
    silent = {c: pack_script(c) for c in COLORS}
    world, handles, executor = cube_setup(cubes, config=ExecutorConfig(state_source="oracle"),
                                          scripts=silent, oracle=True)
    for handle in handles.values():
        handle.beliefs = lambda: None  # only the oracle speaks
    executor.set_goal("(and (packed blue) (packed yellow))")
    run(executor, world)
    assert executor.status is PlanState.SUCCEEDED
    assert executor.symbolic_state["(packed blue)"] and executor.symbolic_state["(packed yellow)"]
    with pytest.raises(PlanningError, match="state_source 'oracle' needs an oracle"):
        Executor(problem=cubes, skills={"pack_red": "(pack red)"},
                 handles={"pack_red": handles["pack_red"]},
                 config=ExecutorConfig(state_source="oracle"))


def test_cancel_stops_the_skill_and_a_new_goal_preempts(cubes):
    world, handles, executor = cube_setup(cubes)
    executor.set_goal("(packed red)")
    executor.tick(0.0)
    assert executor.active_skill == "pack_red"
    executor.set_goal("(packed green)")  # preempts: red stops, green is planned
    assert handles["pack_red"].stops == 1 and executor.plan == ("(pack green)",)
    executor.tick(DT)
    assert executor.cancel() and executor.status is PlanState.CANCELED
    assert handles["pack_green"].stops == 1 and executor.active_skill == ""
    assert executor.tick(2 * DT)[-1].kind is EventKind.CANCELED
    assert not executor.cancel()  # nothing left to cancel


def test_a_goal_that_already_holds_succeeds_at_once(cubes):
    world, handles, executor = cube_setup(cubes)
    assert executor.set_goal("(gripper_empty)") == []
    assert executor.status is PlanState.SUCCEEDED
    assert kinds(executor.tick(0.0)) == [EventKind.GOAL_ACCEPTED, EventKind.SUCCEEDED]
    with pytest.raises(PlanningError, match="needs a goal"):
        cube_setup(cubes)[2].run_until_done(lambda: 0.0, lambda: None)


@pytest.mark.parametrize("field, value, named", [
    ("threshold", 1.0, "threshold"), ("debounce", 0, "debounce"),
    ("skill_timeout_s", 0.0, "skill_timeout_s"), ("max_replans", -1, "max_replans"),
    ("step_pause_s", -1.0, "step_pause_s"), ("step_order", ("",), "step_order"),
    ("max_step_failures", 0, "max_step_failures"), ("state_source", "camera", "state_source"),
    ("fall_hold_s", -0.1, "fall_hold_s"), ("fall_hold_s", float("nan"), "fall_hold_s"),
])
def test_config_is_validated(field, value, named):
    with pytest.raises(ValueError, match=named):
        ExecutorConfig(**{field: value})


def test_a_step_waits_for_its_skill_to_become_ready_and_names_the_absent_ones(cubes):
    world, handles, executor = cube_setup(cubes, config=ExecutorConfig(skill_wait_s=1.0))
    up = {"pack_red": False, "pack_yellow": False}
    for skill in up:
        handles[skill].ready = lambda s=skill: up[s]  # its node not yet active
    executor.set_goal("(and (packed red) (packed yellow))", now=0.0)
    events = executor.tick(0.0)
    waiting = [e for e in events if e.kind is EventKind.WAITING]
    assert len(waiting) == 1 and executor.status is PlanState.EXECUTING
    assert "waiting for pack_red" in waiting[0].message
    assert "not active yet: pack_red, pack_yellow" in waiting[0].message
    assert EventKind.WAITING not in kinds(executor.tick(0.5))  # said once, not every tick
    assert handles["pack_red"].starts == 0
    up.update(pack_red=True, pack_yellow=True)
    events = run(executor, world)
    assert executor.status is PlanState.SUCCEEDED, executor.message
    assert handles["pack_red"].starts == 1 and handles["pack_yellow"].starts == 1


def test_a_skill_that_never_becomes_ready_ends_the_goal_naming_it(cubes):
    world, handles, executor = cube_setup(cubes, config=ExecutorConfig(skill_wait_s=1.0))
    handles["pack_blue"].ready = lambda: False
    executor.set_goal("(packed blue)", now=0.0)
    run(executor, world)
    assert executor.status is PlanState.FAILED
    assert executor.message == "skill pack_blue never became active within 1 s"
    assert handles["pack_blue"].starts == 0
    with pytest.raises(ValueError, match="skill_wait_s must be >= 0"):
        ExecutorConfig(skill_wait_s=-1.0)
