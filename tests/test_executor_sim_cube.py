"""The executor in process on the CubePacking simulator, with oracle-driven scripted skills.

Each pack_<color> skill is the scripted waypoint expert restricted to that cube; its "beliefs"
are the simulator's oracle predicates, so these tests check the executor against real contact
physics (grasps, releases, a cube put back by a perturbation), not against the learned models.

The executor stops a pack skill as soon as its effects hold, with the open gripper still low
in the container; the expert's script assumes it starts at hover height, so each skill here
first backs straight up to it (as a skill segmented from demonstrations would).
"""

from itertools import combinations
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from pacts_core.planning.config import ExecutorConfig
from pacts_core.planning.events import EventKind, PlanState
from pacts_core.planning.executor import Executor
from pacts_core.planning.problem import PlanningProblem
from sim_bridge.experts.cube_packing import CubePackingExpert

import sim_bridge  # noqa: F401  (registers the environments)

PDDL = Path(__file__).resolve().parents[1] / "pddl" / "cube_packing"
COLORS = ["red", "green", "blue", "yellow"]
MAX_TICKS = 1500  # ~75 s of simulated time; all four cubes take ~270 control steps
RETREAT_Z = 0.10  # the expert's hover height: skills start there, an idle gripper backs off
RETREAT_STEP = 0.02  # m per control step (0.4 m/s, the expert's top speed)
RETREAT_TOLERANCE = 0.005  # m below RETREAT_Z that counts as arrived (the expert's is 4 mm)
SETTLE_STEPS = 20  # 1 s at 20 Hz: the gripper has left the container, cubes lie still


class CubeSim:
    """The environment, its clock, and the action of whichever skill is running."""

    def __init__(self, seed: int):
        self.env = gym.make("PACTS/CubePacking-v0", max_episode_steps=10 * MAX_TICKS)
        self.obs, _ = self.env.reset(seed=seed)
        self.dt = 1.0 / self.env.unwrapped.control_hz
        self.time = 0.0
        self.skills: dict[str, ExpertPackSkill] = {}
        self.last_action = None
        self.hooks = []  # called once per control step with the sim: perturbations

    def oracle(self) -> dict[str, bool]:
        u = self.env.unwrapped
        return dict(zip(u.predicate_names, (bool(v) for v in u.predicates()), strict=True))

    def step(self) -> None:
        running = [s for s in self.skills.values() if s.running]
        if running:
            action = running[0].act(self.obs)
        elif self.last_action is not None:
            # A stopped pack skill leaves open fingers in the container, where they can touch
            # a neighbouring cube (which then does not count as packed): back off upwards.
            action = np.array([*self.last_action[:2], RETREAT_Z, self.last_action[3]])
        else:
            action = None
        if action is not None:
            self.last_action = action
            self.obs, *_ = self.env.step(action)
        self.time += self.dt
        for hook in self.hooks:
            hook(self)


class ExpertPackSkill:
    """pack_<color> as a SkillHandle: the expert with order=[color]; beliefs from the oracle."""

    def __init__(self, sim: CubeSim, color: str, seed: int):
        self.sim, self.color = sim, color
        self.expert = CubePackingExpert(seed=seed)
        self.running = False
        self.starts = 0
        sim.skills[f"pack_{color}"] = self

    def start(self) -> None:
        self.running, self.retreating = True, True
        self.starts += 1

    def act(self, obs) -> np.ndarray:
        u = self.sim.env.unwrapped
        z = obs[u.state_names.index("gripper_z")]
        last = self.sim.last_action
        if self.retreating and last is not None and z < RETREAT_Z - RETREAT_TOLERANCE:
            return np.array([*last[:2], min(last[2] + RETREAT_STEP, RETREAT_Z), last[3]],
                            dtype=np.float32)
        if self.retreating:
            self.retreating = False
            self.expert.reset(self.sim.env, order=[self.color])
        return self.expert.act(obs)

    def stop(self) -> None:
        self.running = False

    def beliefs(self) -> dict[str, float] | None:
        if not self.running:
            return None
        return {a: float(v) for a, v in self.sim.oracle().items()}


@pytest.fixture(scope="module")
def problem() -> PlanningProblem:
    return PlanningProblem.from_files(PDDL / "domain.pddl", PDDL / "problem.pddl")


def make(problem, seed=0, config=None):
    sim = CubeSim(seed)
    handles = {f"pack_{c}": ExpertPackSkill(sim, c, seed) for c in COLORS}
    executor = Executor(problem=problem, skills={f"pack_{c}": f"(pack {c})" for c in COLORS},
                        handles=handles, config=config or ExecutorConfig(skill_timeout_s=20.0))
    executor.reset_state(sim.oracle())
    return sim, handles, executor


def run(sim, executor):
    return executor.run_until_done(lambda: sim.time, sim.step, max_ticks=MAX_TICKS)


def settled_truth(sim) -> dict[str, bool]:
    """The oracle once the idle gripper has retreated: the state the goal leaves behind."""
    for _ in range(SETTLE_STEPS):
        sim.step()
    return sim.oracle()


def test_problem_atoms_are_the_simulator_predicates(problem):
    sim = CubeSim(seed=0)
    assert list(problem.atoms) == list(sim.env.unwrapped.predicate_names)
    assert problem.state(sim.oracle()) == problem.initial_state


def test_every_nonempty_subset_of_cubes_is_packed(problem):
    goals = [s for k in range(1, 5) for s in combinations(COLORS, k)]
    for seed, subset in enumerate(goals):
        sim, handles, executor = make(problem, seed=seed)
        executor.set_goal("(and " + " ".join(f"(packed {c})" for c in subset) + ")")
        run(sim, executor)
        assert executor.status is PlanState.SUCCEEDED, (subset, executor.message)
        truth = settled_truth(sim)
        assert [truth[f"(packed {c})"] for c in COLORS] == [c in subset for c in COLORS]
        assert executor.replans == 0
        assert sum(h.starts for h in handles.values()) == len(subset)


def test_unpacking_a_packed_cube_mid_skill_is_detected_and_repacked(problem):
    sim, handles, executor = make(problem, seed=3)
    plan = executor.set_goal("(and (packed red) (packed green))")
    first, second = (a[6:-1] for a in plan)
    perturbed = []

    def unpack_first_while_second_is_held(s):
        truth = s.oracle()
        if not perturbed and truth[f"(holding {second})"] and truth[f"(packed {first})"]:
            ok, msg = s.env.unwrapped.perturb(f"unpack {first}")
            assert ok, msg
            perturbed.append(s.time)

    sim.hooks.append(unpack_first_while_second_is_held)
    events = run(sim, executor)
    assert perturbed, "the perturbation never fired"
    assert executor.status is PlanState.SUCCEEDED, executor.message
    violation = next(e for e in events if e.kind is EventKind.VIOLATION)
    assert f"(packed {first})" in violation.message
    # Detected within the debounce (2 readings at 20 Hz) of the perturbation.
    assert violation.time - perturbed[0] <= 2 * sim.dt + 1e-9
    assert executor.replans == 1
    assert handles[f"pack_{first}"].starts == 2 and handles[f"pack_{second}"].starts == 1
    truth = settled_truth(sim)
    assert truth["(packed red)"] and truth["(packed green)"]


def test_a_skill_that_cannot_finish_times_out_and_fails_bounded(problem):
    config = ExecutorConfig(skill_timeout_s=1.0, max_step_failures=2)  # a pack needs ~3.5 s
    sim, handles, executor = make(problem, seed=5, config=config)
    executor.set_goal("(packed blue)")
    events = run(sim, executor)
    assert executor.status is PlanState.FAILED
    assert EventKind.SKILL_TIMEOUT in [e.kind for e in events]
    assert executor.replans <= config.max_replans
    # Either the retry also timed out from the same state (and is not tried a third time), or
    # it timed out holding the cube, from where no pack can start.
    assert ("not retried after failing 2 times from this state: (pack blue)" in executor.message
            or "(pack blue) needs (gripper_empty)" in executor.message), executor.message
    assert not any(h.running for h in handles.values())
    assert np.isfinite(sim.time) and sim.time < 10.0  # ended soon after the timeouts
