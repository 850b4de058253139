"""The executor in process on the PushBarrier simulator, with oracle-driven scripted skills.

Each skill is the scripted pushing expert: open_barrier presses the button (the expert does
that first whenever the barrier is closed in front of its first block), push_through_<b> and
align_<b> push block b first (order [b, other]).
Beliefs are the simulator's oracle predicates.
"""

from pathlib import Path

import gymnasium as gym
import pytest
from pacts_core.planning.config import ExecutorConfig
from pacts_core.planning.events import EventKind, PlanState
from pacts_core.planning.executor import Executor
from pacts_core.planning.problem import PlanningProblem
from sim_bridge.experts.push_barrier import PushBarrierExpert

import sim_bridge  # noqa: F401  (registers the environments)

PDDL = Path(__file__).resolve().parents[1] / "pddl" / "push_barrier"
MAX_TICKS = 3000  # 300 s at 10 Hz; the whole task takes ~50 s of simulated time
SKILLS = {"open_barrier": "(open_barrier)", "push_through_t": "(push_through t)",
          "push_through_l": "(push_through l)", "align_t": "(align t)", "align_l": "(align l)"}
ORDERS = {"open_barrier": ["t", "l"], "push_through_t": ["t", "l"], "push_through_l": ["l", "t"],
          "align_t": ["t", "l"], "align_l": ["l", "t"]}


class PushSim:
    def __init__(self, seed: int):
        self.env = gym.make("PACTS/PushBarrier-v0", max_episode_steps=10 * MAX_TICKS)
        self.obs, _ = self.env.reset(seed=seed)
        self.dt = 1.0 / self.env.unwrapped.control_hz
        self.time = 0.0
        self.skills: dict[str, ExpertSkill] = {}
        self.last_action = None  # with no skill running the agent stays where it was sent
        self.hooks = []

    def oracle(self) -> dict[str, bool]:
        u = self.env.unwrapped
        return dict(zip(u.predicate_names, (bool(v) for v in u.predicates()), strict=True))

    def step(self) -> None:
        running = [s for s in self.skills.values() if s.running]
        action = running[0].expert.act(self.obs) if running else self.last_action
        if action is not None:
            self.last_action = action
            self.obs, *_ = self.env.step(action)
        self.time += self.dt
        for hook in self.hooks:
            hook(self)


class ExpertSkill:
    """A push skill as a SkillHandle: the expert with a block order; beliefs from the oracle."""

    def __init__(self, sim: PushSim, name: str, seed: int):
        self.sim, self.name = sim, name
        self.expert = PushBarrierExpert(seed=seed)
        self.running = False
        self.starts = 0
        sim.skills[name] = self

    def start(self) -> None:
        self.expert.reset(self.sim.env, order=ORDERS[self.name])
        self.running = True
        self.starts += 1

    def stop(self) -> None:
        self.running = False

    def beliefs(self) -> dict[str, float] | None:
        if not self.running:
            return None
        return {a: float(v) for a, v in self.sim.oracle().items()}


@pytest.fixture(scope="module")
def problem() -> PlanningProblem:
    return PlanningProblem.from_files(PDDL / "domain.pddl", PDDL / "problem.pddl")


def make(problem, seed):
    sim = PushSim(seed)
    handles = {name: ExpertSkill(sim, name, seed) for name in SKILLS}
    executor = Executor(problem=problem, skills=SKILLS, handles=handles,
                        config=ExecutorConfig(skill_timeout_s=60.0))
    executor.reset_state(sim.oracle())
    return sim, handles, executor


def run(sim, executor):
    return executor.run_until_done(lambda: sim.time, sim.step, max_ticks=MAX_TICKS)


def test_problem_atoms_are_the_simulator_predicates(problem):
    sim = PushSim(seed=0)
    assert list(problem.atoms) == list(sim.env.unwrapped.predicate_names)
    assert problem.state(sim.oracle()) == problem.initial_state


def test_closing_the_barrier_mid_transit_is_detected_and_recovered(problem):
    sim, handles, executor = make(problem, seed=0)
    executor.set_goal(problem.goal.text)
    closed, transit_ticks = [], []

    def close_once_the_t_is_under_way(s):
        # 10 steps into push_through_t the T is still on the start side, clear of the gap.
        if executor.active_skill == "push_through_t":
            transit_ticks.append(s.time)
        if not closed and len(transit_ticks) == 10:
            ok, message = s.env.unwrapped.perturb("close_barrier")
            assert ok, message
            closed.append(s.time)

    sim.hooks.append(close_once_the_t_is_under_way)
    events = run(sim, executor)
    assert closed, "the perturbation never fired"
    assert executor.status is PlanState.SUCCEEDED, executor.message
    violation = next(e for e in events if e.kind is EventKind.VIOLATION)
    assert "(barrier_open)" in violation.message and violation.active_skill == "push_through_t"
    assert violation.time - closed[0] <= 2 * sim.dt + 1e-9  # seen within the debounce
    assert executor.replans == 1
    assert handles["open_barrier"].starts == 2  # reopened by the new plan
    assert handles["push_through_t"].starts == 2  # stopped, then run again
    truth = sim.oracle()
    assert truth["(aligned t)"] and truth["(aligned l)"]


def test_a_barrier_closed_behind_the_t_is_reopened_for_the_l_only(problem):
    sim, handles, executor = make(problem, seed=3)
    executor.set_goal("(and (aligned t) (aligned l))")
    closed = []

    def close_once_the_t_is_through(s):
        if not closed and executor.active_skill == "align_t" and not s.oracle()["(through l)"]:
            ok, message = s.env.unwrapped.perturb("close_barrier")
            assert ok, message
            closed.append(executor.active_skill)

    sim.hooks.append(close_once_the_t_is_through)
    run(sim, executor)
    assert executor.status is PlanState.SUCCEEDED, executor.message
    if closed:  # the plan aligned the T before passing the L: align_t kept running
        assert handles["align_t"].starts == 1 and handles["open_barrier"].starts == 2
    else:  # the plan passed both blocks first: the closing had nothing left to block
        assert handles["push_through_l"].starts == 1
    truth = sim.oracle()
    assert truth["(aligned t)"] and truth["(aligned l)"]


def test_a_novel_goal_aligns_only_the_l(problem):
    sim, handles, executor = make(problem, seed=1)
    assert executor.set_goal("(aligned l)") == ["(open_barrier)", "(push_through l)",
                                                "(align l)"]
    run(sim, executor)
    assert executor.status is PlanState.SUCCEEDED, executor.message
    assert handles["align_t"].starts == 0 and handles["push_through_t"].starts == 0
    # Without the aligner's far-face guard the L, just through, turned a corner back over the
    # barrier here (seed 1: two replans to push_through_l).
    assert executor.replans == 0
    assert sim.oracle()["(aligned l)"]


def test_nudging_an_aligned_block_mid_skill_is_redone_after_it(problem):
    sim, handles, executor = make(problem, seed=2)
    assert sorted(executor.set_goal(problem.goal.text)) == sorted(SKILLS.values())
    nudged = []

    def nudge_t_while_l_goes_through(s):
        truth = s.oracle()
        if not nudged and executor.active_skill == "align_l" and truth["(through l)"] \
                and truth["(aligned t)"]:
            ok, msg = s.env.unwrapped.perturb("nudge t")
            assert ok, msg
            nudged.append(s.time)

    sim.hooks.append(nudge_t_while_l_goes_through)
    events = run(sim, executor)
    assert nudged, "the perturbation never fired"
    assert executor.status is PlanState.SUCCEEDED, executor.message
    violation = next(e for e in events if e.kind is EventKind.VIOLATION)
    assert "(aligned t)" in violation.message
    # align_l did not need (aligned t): it kept running, and the T was realigned after it.
    replanned = next(e for e in events if e.kind is EventKind.REPLANNED)
    assert replanned.plan == ("(align l)", "(align t)") and replanned.active_skill == "align_l"
    assert handles["align_l"].starts == 1 and handles["align_t"].starts == 2
    truth = sim.oracle()
    assert truth["(aligned t)"] and truth["(aligned l)"]
