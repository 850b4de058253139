"""Grounding atoms and action effects from PDDL, and the skills map formats."""

import pytest
from pacts_core.toolkit.predicates import GroundDomain, SkillEffects, parse_ground_term
from pacts_core.toolkit.skills import load_skills, skills_from_mapping
from pacts_core.toolkit.synthetic import write_pddl

PUSH_DOMAIN = """(define (domain push_barrier)
  (:requirements :strips :typing :negative-preconditions)
  (:types block)
  (:predicates (barrier_open) (through ?b - block) (aligned ?b - block))
  (:action open_barrier :parameters () :precondition (not (barrier_open))
    :effect (barrier_open))
  (:action align :parameters (?b - block) :precondition (barrier_open)
    :effect (and (through ?b) (aligned ?b))))
"""
PUSH_PROBLEM = """(define (problem p) (:domain push_barrier)
  (:objects t l - block) (:init) (:goal (and (aligned t) (aligned l))))
"""


@pytest.fixture(scope="module")
def cube(tmp_path_factory):
    folder = write_pddl(tmp_path_factory.mktemp("pddl"))
    return GroundDomain(folder / "domain.pddl", folder / "problem.pddl")


@pytest.fixture(scope="module")
def push(tmp_path_factory):
    folder = tmp_path_factory.mktemp("push")
    (folder / "domain.pddl").write_text(PUSH_DOMAIN)
    (folder / "problem.pddl").write_text(PUSH_PROBLEM)
    return GroundDomain(folder / "domain.pddl", folder / "problem.pddl")


def test_cube_packing_atoms_and_initial_state(cube):
    colors = ["red", "green", "blue", "yellow"]
    assert cube.atoms == (
        [f"(holding {c})" for c in colors] + [f"(packed {c})" for c in colors] + ["(gripper_empty)"]
    )
    assert [a for a, v in cube.initial.items() if v] == ["(gripper_empty)"]


def test_effects_and_preconditions_come_from_the_action_definition(cube, push):
    assert cube.action_effects("(pack red)") == SkillEffects(
        add=("(packed red)", "(gripper_empty)"),
        delete=("(holding red)",),
        requires=("(gripper_empty)",),
        requires_not=("(packed red)",),
    )
    assert cube.action_effects("( PACK  blue )").add[0] == "(packed blue)"
    assert push.action_effects("(open_barrier)") == SkillEffects(
        add=("(barrier_open)",), delete=(), requires_not=("(barrier_open)",)
    )
    assert push.action_effects("(align l)").add == ("(through l)", "(aligned l)")
    assert push.action_effects("(align l)").requires == ("(barrier_open)",)
    assert push.ground_actions() == {
        "open_barrier": "(open_barrier)",
        "align_t": "(align t)",
        "align_l": "(align l)",
    }


@pytest.mark.parametrize(
    ("action", "message"),
    [
        ("(place red)", "unknown action 'place'"),
        ("(pack)", "takes 1 argument"),
        ("(pack purple)", "unknown object 'purple'"),
        ("pack red", "not a ground PDDL term"),
    ],
)
def test_bad_ground_actions_are_named(cube, action, message):
    with pytest.raises(ValueError, match=message):
        cube.action_effects(action)


def test_check_atom_names_the_unknown_predicate(cube):
    assert cube.check_atom("(Packed  RED)", "here") == "(packed red)"
    with pytest.raises(ValueError, match=r"here: unknown predicate '\(packed purple\)'"):
        cube.check_atom("(packed purple)", "here")


def test_skills_map_formats(cube, tmp_path):
    skills = skills_from_mapping(
        {
            "pack_red": "(pack red)",
            "pack_green": {"action": "(pack green)", "node": "pack_green"},
            "grab_blue": {"add": ["(holding blue)"], "del": ["(gripper_empty)"]},
        },
        cube,
    )
    assert skills["pack_green"].delete == ("(holding green)",)
    assert skills["grab_blue"] == SkillEffects(add=("(holding blue)",), delete=("(gripper_empty)",))
    path = tmp_path / "skills.yaml"
    path.write_text("skills:\n  pack_red: {action: '(pack red)', node: pack_red}\n")
    assert load_skills(path, cube)["pack_red"] == cube.action_effects("(pack red)")


@pytest.mark.parametrize(
    ("mapping", "message"),
    [
        ({"pack_red": "(pack purple)"}, "skill 'pack_red': .*unknown object 'purple'"),
        ({"s": {"add": ["(packed pink)"]}}, r"skill 's' add: unknown predicate '\(packed pink\)'"),
        ({"s": {"add": [], "del": []}}, "skill 's': a skill needs at least one effect"),
        ({"s": {"adds": ["(packed red)"]}}, r"unknown key\(s\) \['adds'\]"),
        ({}, "non-empty mapping"),
    ],
)
def test_bad_skills_maps_are_named(cube, mapping, message):
    with pytest.raises(ValueError, match=message):
        skills_from_mapping(mapping, cube)


def test_missing_pddl_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="domain.pddl does not exist"):
        GroundDomain(tmp_path / "domain.pddl", tmp_path / "problem.pddl")


def test_parse_ground_term():
    assert parse_ground_term("(gripper_empty)") == ("gripper_empty", ())
    assert parse_ground_term("(on a b)") == ("on", ("a", "b"))
