"""The perturbation rule the demo and compose-eval share, driven with dicts (no graph)."""

import random

import pytest
from pacts_ros.perturbations import PERTURBATIONS, Perturbation, PerturbationSchedule


class Sim:
    """Answers ~/perturb as sim_bridge does: refused while `refuse` is set, else landed."""

    def __init__(self, refuse=""):
        self.refuse, self.sent = refuse, []

    def __call__(self, command):
        self.sent.append(command)
        return (False, self.refuse) if self.refuse else (True, f"{command}: done")


def test_sent_once_when_the_planner_and_the_simulator_both_take_the_atom_as_done():
    schedule = PerturbationSchedule(PERTURBATIONS["cube_packing"], ["red", "yellow"])
    sim = Sim()
    oracle, symbolic = {"(packed red)": True}, {}
    assert schedule.step(oracle, symbolic, sim, now=0.0) is None  # the planner has not seen it
    symbolic["(packed red)"] = True
    assert schedule.step(oracle, symbolic, sim, now=0.1) == "unpack red: done"
    assert schedule.step(oracle, symbolic, sim, now=0.2) is None
    assert sim.sent == ["unpack red"] and schedule.flipped == "(packed red)"


def test_the_push_barrier_closing_waits_its_delay_retries_refusals_and_drops_when_through():
    rule = PERTURBATIONS["push_barrier"]
    schedule = PerturbationSchedule(rule, ["t", "l"])
    sim = Sim(refuse="a block is in the gap")
    state = {"(barrier_open)": True}
    assert schedule.step(state, state, sim, now=10.0) is None  # armed at 10 s
    assert schedule.step(state, state, sim, now=10.0 + rule.delay_s - 0.01) is None
    assert sim.sent == []
    assert schedule.step(state, state, sim, now=12.0) == "a block is in the gap"
    assert schedule.step(state, state, sim, now=12.1) is None  # retried, not printed again
    assert sim.sent == ["close_barrier", "close_barrier"] and schedule.state == "pending"
    state["(through l)"] = True
    assert schedule.step(state, state, sim, now=12.2).startswith("dropped")
    assert schedule.state == "dropped" and len(sim.sent) == 2 and schedule.flipped is None


def test_a_refusal_ends_a_rule_that_does_not_retry():
    schedule = PerturbationSchedule(PERTURBATIONS["robosuite_pick_place"], ["bread"])
    sim = Sim(refuse="nothing to knock")
    state = {"(in_bin bread)": True}
    assert schedule.step(state, state, sim, now=0.0) == "nothing to knock"
    assert schedule.step(state, state, sim, now=1.0) is None and sim.sent == ["knock bread"]


def test_a_command_given_instead_is_sent_at_the_rules_moment_and_the_target_is_seeded():
    sim = Sim()
    schedule = PerturbationSchedule(PERTURBATIONS["cube_packing"], ["red"], command="unpack blue")
    schedule.step({"(packed red)": True}, {"(packed red)": True}, sim, now=0.0)
    assert sim.sent == ["unpack blue"]
    state = {"(packed red)": True, "(packed blue)": True}
    picks = set()
    for seed in range(8):
        sim = Sim()
        PerturbationSchedule(PERTURBATIONS["cube_packing"], ["red", "blue"],
                             random.Random(seed)).step(state, state, sim, now=0.0)
        picks |= set(sim.sent)
    assert picks == {"unpack red", "unpack blue"}


def test_reports_describe_the_rule_and_a_negative_delay_is_refused():
    assert PERTURBATIONS["push_barrier"].describe() == (
        "`close_barrier`, sent 2 s after (barrier_open) holds for a goal object, unless "
        "(through o) holds for one already.")
    assert PERTURBATIONS["cube_packing"].describe() == \
        "`unpack o`, sent once (packed o) holds for a goal object."
    with pytest.raises(ValueError, match="delay_s"):
        Perturbation(undo="x", trigger="(a)", flips="(a)", delay_s=-1.0)
