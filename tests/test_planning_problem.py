"""Loading PDDL, grounding, and parsing goals/atoms/actions, with errors that name the culprit."""

import subprocess
import sys
from pathlib import Path

import pytest
from pacts_core.planning.errors import PddlError, UnknownNameError
from pacts_core.planning.problem import PlanningProblem
from pacts_core.planning.symbolic import Conditions

PDDL = Path(__file__).resolve().parents[1] / "pddl"
CUBE_DOMAIN = (PDDL / "cube_packing" / "domain.pddl").read_text()
CUBE_PROBLEM = (PDDL / "cube_packing" / "problem.pddl").read_text()


@pytest.fixture(scope="module")
def cubes() -> PlanningProblem:
    return PlanningProblem.from_files(PDDL / "cube_packing" / "domain.pddl",
                                      PDDL / "cube_packing" / "problem.pddl")


@pytest.fixture(scope="module")
def push() -> PlanningProblem:
    return PlanningProblem.from_files(PDDL / "push_barrier" / "domain.pddl",
                                      PDDL / "push_barrier" / "problem.pddl")


def test_cube_packing_atoms_are_the_environment_predicate_names(cubes):
    colors = ["red", "green", "blue", "yellow"]
    # The CubePacking env's predicate_names, in its order (sim_bridge/envs/cube_packing.py).
    expected = ([f"(holding {c})" for c in colors] + [f"(packed {c})" for c in colors]
                + ["(gripper_empty)"])
    assert list(cubes.atoms) == expected
    assert cubes.initial_state == {"(gripper_empty)"}
    assert cubes.goal == Conditions(true=frozenset(f"(packed {c})" for c in colors))


def test_pack_effects_are_what_the_skill_beliefs_show_at_its_end(cubes):
    pack = cubes.action("(pack red)")
    assert pack.precondition == Conditions(true=frozenset({"(gripper_empty)"}),
                                           false=frozenset({"(packed red)"}))
    assert pack.effect == Conditions(true=frozenset({"(packed red)", "(gripper_empty)"}),
                                     false=frozenset({"(holding red)"}))
    mid_skill = frozenset({"(holding red)"})
    end_of_skill = frozenset({"(packed red)", "(gripper_empty)"})
    assert not pack.effects_hold(mid_skill)
    assert pack.effects_hold(end_of_skill)
    assert pack.apply(frozenset({"(gripper_empty)", "(holding red)"})) == end_of_skill


def test_push_barrier_atoms_and_actions(push):
    assert list(push.atoms) == ["(barrier_open)", "(through t)", "(through l)", "(aligned t)",
                                "(aligned l)"]
    assert sorted(push.actions) == ["(align l)", "(align t)", "(open_barrier)",
                                    "(push_through l)", "(push_through t)"]
    transit = push.action("(push_through t)")
    assert transit.precondition.true == {"(barrier_open)"}
    assert transit.precondition.false == {"(through t)"}
    assert transit.effect.true == {"(through t)"}
    align = push.action("(align t)")
    assert align.precondition.true == {"(through t)"} and not align.precondition.false
    assert align.effect.true == {"(aligned t)"}
    assert push.initial_state == frozenset()


def test_parse_goal_accepts_nested_conjunctions_of_literals(cubes):
    goal = cubes.parse_goal("(AND (packed red) (and (not (holding blue)) (packed Green)))")
    assert goal == Conditions(true=frozenset({"(packed red)", "(packed green)"}),
                              false=frozenset({"(holding blue)"}))
    assert cubes.parse_goal(goal.text) == goal  # the canonical text parses back
    assert cubes.parse_goal("(gripper_empty)").true == {"(gripper_empty)"}


@pytest.mark.parametrize("goal, error, named", [
    ("(packed purple)", UnknownNameError, "purple"),
    ("(pakced red)", UnknownNameError, "pakced"),
    ("(and (packed red) (not (holding ?c)))", PddlError, "?c"),
    ("(packed red blue)", PddlError, "takes 1 argument"),
    ("(or (packed red) (packed blue))", PddlError, "'or'"),
    ("(and (packed red) (not (packed red)))", PddlError, "(packed red)"),
    ("(and (packed red)", PddlError, "missing 1 closing"),
    ("(packed red))", PddlError, "unbalanced"),
    ("(and)", PddlError, "no literals"),
    ("  ", PddlError, "empty"),
])
def test_bad_goals_raise_errors_that_name_the_problem(cubes, goal, error, named):
    with pytest.raises(error) as info:
        cubes.parse_goal(goal)
    assert named in str(info.value)


def test_actions_and_atoms_are_checked(cubes, push):
    assert cubes.parse_atom("(Packed  RED)") == "(packed red)"
    with pytest.raises(UnknownNameError, match="unknown action 'pick'"):
        cubes.action("(pick red)")
    with pytest.raises(UnknownNameError, match="unknown object 't'"):
        cubes.action("(pack t)")
    with pytest.raises(PddlError, match="takes 0 argument"):
        push.action("(open_barrier t)")
    with pytest.raises(UnknownNameError, match="unknown atoms"):
        cubes.state({"(packed red)": True, "(packed pink)": False})
    assert cubes.state({"(packed red)": True, "(holding red)": False}) == {"(packed red)"}


def test_type_mismatch_is_named():
    domain = """(define (domain typed) (:requirements :strips :typing)
      (:types cube block) (:predicates (packed ?c - cube))
      (:action pack :parameters (?c - cube) :precondition (and) :effect (packed ?c)))"""
    problem = """(define (problem p) (:domain typed) (:objects red - cube t - block)
      (:init) (:goal (packed red)))"""
    typed = PlanningProblem.from_strings(domain, problem)
    with pytest.raises(PddlError, match="object 't' is a block"):
        typed.parse_goal("(packed t)")
    assert sorted(typed.actions) == ["(pack red)"]  # never grounded on the block


@pytest.mark.parametrize("domain, problem, error, named", [
    (CUBE_DOMAIN, CUBE_PROBLEM.rstrip()[:-1], PddlError, "missing 1 closing"),
    (CUBE_DOMAIN.replace("(not (holding ?c))", "(not (holdin ?c))"), CUBE_PROBLEM, PddlError,
     "holdin"),
    (CUBE_DOMAIN, CUBE_PROBLEM.replace("(:init (gripper_empty))", "(:init (gripper_emty))"),
     PddlError, "gripper_emty"),
    (CUBE_DOMAIN, CUBE_PROBLEM.replace("(packed yellow))", "(packed purple))"), PddlError,
     "purple"),
    (CUBE_DOMAIN, CUBE_PROBLEM.replace("- cube", "- cub"), UnknownNameError, "cub"),
    (CUBE_DOMAIN, CUBE_PROBLEM.replace("(:domain cube_packing)", "(:domain push_barrier)"),
     PddlError, "push_barrier"),
    (CUBE_DOMAIN.replace(":effect", ":efect"), CUBE_PROBLEM, PddlError, "line"),
])
def test_malformed_pddl_raises_errors_that_name_the_problem(domain, problem, error, named):
    with pytest.raises(error) as info:
        PlanningProblem.from_strings(domain, problem)
    assert named in str(info.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(PddlError, match="not found: .*nowhere.pddl"):
        PlanningProblem.from_files(tmp_path / "nowhere.pddl", PDDL / "cube_packing/problem.pddl")


def test_unsupported_pddl_features_are_refused():
    domain = """(define (domain d) (:requirements :strips :disjunctive-preconditions)
      (:predicates (a) (b))
      (:action go :parameters () :precondition (or (a) (b)) :effect (a)))"""
    problem = "(define (problem p) (:domain d) (:init (b)) (:goal (a)))"
    with pytest.raises(PddlError, match="not a conjunction of literals"):
        PlanningProblem.from_strings(domain, problem)


def test_twelve_cube_variant_grounds_twelve_pack_actions():
    twelve = PlanningProblem.from_files(PDDL / "cube_packing" / "domain.pddl",
                                        PDDL / "cube_packing" / "problem_12_cubes.pddl")
    assert len(twelve.actions) == 12
    assert len(twelve.atoms) == 2 * 12 + 1
    assert len(twelve.goal.true) == 12


def test_planning_imports_neither_ros_nor_simulators():
    # pacts_core must stay importable without ROS and without the simulators (DESIGN section 2).
    code = ("import sys, pacts_core.planning; "
            "bad = [m for m in sys.modules if m.split('.')[0] in "
            "('rclpy', 'pacts_ros', 'sim_bridge', 'mujoco', 'pymunk')]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
