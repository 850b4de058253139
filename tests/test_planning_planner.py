"""Planning from arbitrary states with unified-planning engines, and the plan monitor."""

from itertools import combinations
from pathlib import Path

import pytest
from pacts_core.planning.errors import PlanningError
from pacts_core.planning.monitor import monitor_plan
from pacts_core.planning.planner import Planner
from pacts_core.planning.problem import PlanningProblem

PDDL = Path(__file__).resolve().parents[1] / "pddl"
COLORS = ["red", "green", "blue", "yellow"]


def load(domain: str, problem: str = "problem") -> PlanningProblem:
    return PlanningProblem.from_files(PDDL / domain / "domain.pddl",
                                      PDDL / domain / f"{problem}.pddl")


@pytest.fixture(scope="module")
def cubes() -> PlanningProblem:
    return load("cube_packing")


@pytest.fixture(scope="module")
def cube_planner(cubes) -> Planner:
    return Planner(problem=cubes)


def replay(plan, state, goal) -> bool:
    for action in plan:
        if not action.applicable(state):
            return False
        state = action.apply(state)
    return goal.holds(state)


def test_every_subset_goal_gets_a_shortest_valid_plan(cubes, cube_planner):
    for k in range(1, 5):
        for subset in combinations(COLORS, k):
            goal = cubes.parse_goal("(and " + " ".join(f"(packed {c})" for c in subset) + ")")
            plan = cube_planner.plan(cubes.initial_state, goal)
            assert sorted(a.name for a in plan) == sorted(f"(pack {c})" for c in subset)
            assert replay(plan, cubes.initial_state, goal)


def test_replanning_from_a_sensed_state_skips_what_holds(cubes, cube_planner):
    state = frozenset({"(gripper_empty)", "(packed red)", "(packed blue)"})
    plan = cube_planner.plan(state, cubes.goal)
    assert sorted(a.name for a in plan) == ["(pack green)", "(pack yellow)"]
    # Back to the initial state: the planner's incremental state update must not keep stale atoms.
    assert len(cube_planner.plan(cubes.initial_state, cubes.goal)) == 4
    assert cube_planner.plan(cubes.initial_state | {"(packed red)"}, cubes.parse_goal(
        "(packed red)")) == []


def test_unsolvable_and_excluded(cubes, cube_planner):
    holding = cubes.parse_goal("(holding red)")
    assert cube_planner.plan(cubes.initial_state, holding) is None
    assert "no available action makes (holding red) true" in cube_planner.explain_unsolvable(
        cubes.initial_state, holding)
    red = cubes.parse_goal("(packed red)")
    assert cube_planner.plan(cubes.initial_state, red, exclude=["(pack red)"]) is None
    assert len(cube_planner.plan(cubes.initial_state, red)) == 1  # exclusion is per call
    busy = frozenset({"(holding green)"})  # gripper not empty: no pack applies
    assert cube_planner.plan(busy, red) is None
    assert cube_planner.explain_unsolvable(busy, red) == (
        "(packed red) is out of reach from this state: (pack red) needs (gripper_empty)")


def test_a_restricted_action_set_plans_only_with_those(cubes):
    two = Planner(problem=cubes, actions=["(pack red)", "(pack green)"])
    assert two.plan(cubes.initial_state, cubes.parse_goal("(packed blue)")) is None
    assert [a.name for a in two.plan(cubes.initial_state, cubes.parse_goal("(packed green)"))] \
        == ["(pack green)"]


def test_negative_goals_plan_through_the_compiled_twins():
    push = load("push_barrier")
    planner = Planner(problem=push)
    goal = push.parse_goal("(and (aligned t) (not (through l)))")
    plan = planner.plan(push.initial_state, goal)
    assert [a.name for a in plan] == ["(open_barrier)", "(push_through t)", "(align t)"]
    assert planner.plan(frozenset({"(through l)"}), goal) is None  # nothing undoes (through l)
    assert "no available action makes (through l) false" in planner.explain_unsolvable(
        frozenset({"(through l)"}), goal)
    # Passing needs the barrier open and nothing closes it: only the search can tell.
    closed = push.parse_goal("(and (aligned t) (not (barrier_open)))")
    assert planner.plan(push.initial_state, closed) is None
    assert "found no sequence" in planner.explain_unsolvable(push.initial_state, closed)


def test_push_barrier_plan_opens_the_barrier_first():
    push = load("push_barrier")
    plan = Planner(problem=push).plan(push.initial_state, push.goal)
    names = [a.name for a in plan]
    assert names[0] == "(open_barrier)" and len(names) == 5
    for b in ("t", "l"):  # each block passes before it is aligned
        assert names.index(f"(push_through {b})") < names.index(f"(align {b})")


def test_step_order_moves_free_steps_first_and_keeps_every_dependency():
    push = load("push_barrier")
    order = ["(push_through l)", "(align l)", "(push_through t)", "(align t)", "(open_barrier)"]
    plan = Planner(problem=push, step_order=order).plan(push.initial_state, push.goal)
    assert [a.name for a in plan] == ["(open_barrier)", "(push_through l)", "(align l)",
                                      "(push_through t)", "(align t)"]


def test_step_order_ranks_the_robosuite_objects_tallest_first():
    objects = load("robosuite_pick_place")
    goal = objects.parse_goal("(and (in_bin milk) (in_bin bread) (in_bin cereal) (in_bin can))")
    planned = [a.name for a in Planner(problem=objects).plan(objects.initial_state, goal)]
    tallest_first = ["(pick_place cereal)", "(pick_place milk)", "(pick_place can)"]
    plan = Planner(problem=objects, step_order=tallest_first).plan(objects.initial_state, goal)
    assert planned != [a.name for a in plan]  # the engine's own order is another one
    assert [a.name for a in plan] == [*tallest_first, "(pick_place bread)"]
    assert replay(plan, objects.initial_state, goal)


def test_step_order_names_only_planned_actions_once(cubes):
    with pytest.raises(PlanningError, match=r"step_order names action\(s\) \['\(pack red\)'\]"):
        Planner(problem=cubes, actions=["(pack blue)"], step_order=["(pack red)"])
    with pytest.raises(PlanningError, match="names an action twice"):
        Planner(problem=cubes, step_order=["(pack red)", "(pack red)"])


def test_fast_downward_engine_plans_the_twelve_cube_variant():
    twelve = load("cube_packing", "problem_12_cubes")
    plan = Planner(problem=twelve, engine="fast-downward").plan(twelve.initial_state, twelve.goal)
    assert len(plan) == 12 and replay(plan, twelve.initial_state, twelve.goal)


def test_unknown_engine_and_action_are_named(cubes):
    with pytest.raises(PlanningError, match="unknown planning engine 'ff'.*pyperplan"):
        Planner(problem=cubes, engine="ff")
    with pytest.raises(PlanningError, match="unknown object 'pink'"):
        Planner(problem=cubes, actions=["(pack pink)"])


def test_monitor_protects_what_later_steps_and_the_goal_need(cubes, cube_planner):
    goal = cubes.parse_goal("(and (packed red) (packed green))")
    plan = [cubes.action("(pack red)"), cubes.action("(pack green)")]
    first, second = monitor_plan(plan, goal)
    assert first.before.true == {"(gripper_empty)"}
    assert first.before.false == {"(packed red)", "(packed green)"}
    # While red is packed, green must stay unpacked (pack green needs it); the gripper is free
    # to be busy: pack red itself sets (gripper_empty).
    assert first.during.true == frozenset() and first.during.false == {"(packed green)"}
    # While green is packed, red must stay packed: the goal needs it and no step redoes it.
    assert second.during.true == {"(packed red)"} and second.during.false == frozenset()
    # pack sets every atom of its own precondition, so nothing of it is protected while it runs.
    assert len(first.own) == 0 and len(second.own) == 0


def test_the_push_barrier_skills_file_takes_one_block_through_and_aligned_before_the_other():
    """As the whole-scene demonstrations do: a block left just past the gap lies in the other's way.
    The file's `order` ranks give that plan whatever order the actions are listed in."""
    from pacts_ros.nodes.planner_node import parse_skills, step_order

    skills = parse_skills(str(PDDL.parent / "pacts_ros" / "config" / "push_barrier_skills.yaml"))
    problem = load("push_barrier")
    goal = problem.parse_goal("(and (aligned t) (aligned l))")
    actions = [spec["action"] for spec in skills.values()]
    ranked = [skills[s]["action"] for s in step_order(skills)]
    for listed in (actions, actions[::-1], sorted(actions)):
        plan = Planner(problem=problem, actions=listed, step_order=ranked).plan(
            problem.initial_state, goal)
        assert [a.name for a in plan] == ["(open_barrier)", "(push_through t)", "(align t)",
                                          "(push_through l)", "(align l)"], listed
