"""A skill evaluated alone (evaluation.skill_eval), with scripted PushBarrier button pressers
whose beliefs are the true future, the future shifted by one step, or silence; and chains of
skills in one scene, with the scripted cube-packing expert as the skills."""

import copy

import gymnasium as gym
import numpy as np
import pytest
import sim_bridge.envs  # noqa: F401  (registers the gymnasium ids)
from pacts_core.evaluation.skill_eval import (
    SkillEpisode,
    effect_lag,
    evaluate_skill,
    perturbation_seen,
    perturbation_summary,
    run_skill_chain,
    run_skill_episode,
    run_skill_from,
)
from sim_bridge.envs.push_barrier import through_start_options
from sim_bridge.experts.cube_packing import CubePackingExpert
from sim_bridge.experts.push_barrier import PushBarrierExpert

ENV_ID = "PACTS/PushBarrier-v0"
EFFECTS = {"(barrier_open)": True}
SEEDS = [0, 1, 2]


class ButtonPresser:
    """Heads for the button; its beliefs come from a private copy of each episode."""

    skill, n_obs_steps, horizon = "open_barrier", 2, 8

    def __init__(self, beliefs: str = "true", move: bool = True):
        self.env = gym.make(ENV_ID).unwrapped
        self.beliefs, self.move = beliefs, move

    def sample(self, history, seed=None):
        # Recover the episode's world: the evaluator resets with the seed it passes here.
        episode_seed = seed // 100_003
        if seed % 100_003 == 0:
            self.env.reset(seed=episode_seed)
        target = np.array(self.env.layout.button_center, np.float32)
        actions = np.repeat((target if self.move else history[-1][:2])[None], self.horizon, 0)
        future = copy.deepcopy(self.env)
        truth = np.stack([future.step(a)[4]["predicates"] for a in actions]).astype(float)
        for a in actions[:4]:  # the evaluator executes 4 actions per chunk in these tests
            self.env.step(a)
        if self.beliefs == "silent":
            return actions, np.zeros_like(truth)
        if self.beliefs == "none":  # as an action-only skill samples
            return actions, None
        if self.beliefs == "late":  # every belief one step behind the truth
            return actions, np.vstack([truth[:1], truth[:-1]])
        return actions, truth


def evaluate(policy, **kwargs):
    return evaluate_skill(ENV_ID, policy, EFFECTS, SEEDS, max_steps=80, execute_steps=4,
                          **kwargs)


class AligningExpert:
    """The scripted expert as an align_t skill, one action per chunk, on a private copy of each
    episode; it keeps the coverages its copy reaches, to check the evaluator's against."""

    skill, n_obs_steps, horizon = "align_t", 1, 1

    def __init__(self):
        self.env = gym.make(ENV_ID).unwrapped
        self.coverages: dict[int, list[dict]] = {}

    def sample(self, history, seed=None):
        episode_seed, step = divmod(seed, 100_003)
        if step == 0:
            self.env.reset(seed=episode_seed, options=through_start_options("t", episode_seed))
            self.expert = PushBarrierExpert(seed=0)
            self.expert.reset(self.env, order=["t", "l"])
            self.coverages[episode_seed] = []
        action = self.expert.act(history[-1])
        self.coverages[episode_seed].append(self.env.step(action)[4]["coverage"])
        return action[None], np.zeros((1, len(self.env.predicate_names)))


def test_the_best_coverage_each_block_reaches_is_reported():
    """PushBarrier's near-miss measure: per block, the highest coverage of any step."""
    expert, seeds = AligningExpert(), [20000, 20001, 20002]
    result = evaluate_skill(ENV_ID, expert, {"(aligned t)": True}, seeds,
                            lambda s: through_start_options("t", s), max_steps=400,
                            execute_steps=1)
    assert result["success_rate"] > 0
    for block in ("t", "l"):
        replayed = [max(c[block] for c in expert.coverages[s]) for s in seeds]
        assert result["best_coverage"][block]["per_episode"] == pytest.approx(replayed, abs=1e-4)
    threshold = expert.env.layout.success_coverage
    aligned = [v >= threshold for v in result["best_coverage"]["t"]["per_episode"]]
    assert sum(aligned) == round(result["success_rate"] * len(seeds))


def test_a_skill_with_true_beliefs_succeeds_and_scores_perfectly():
    result = evaluate(ButtonPresser())
    assert result["success_rate"] == 1.0 and result["episodes"] == 3
    assert result["belief_macro_f1"] == 1.0 and result["belief_macro_f1_pooled"] == 1.0


class OneAtomButtonPresser(ButtonPresser):
    """A skill that models only its effect atom, as `pacts train --set predicates=[...]` makes."""

    predicate_names = ["(barrier_open)"]

    def sample(self, history, seed=None):
        actions, truth = super().sample(history, seed)
        return actions, truth[:, [0]]  # (barrier_open) is the env's first atom


def test_a_skill_of_a_subset_of_atoms_is_scored_on_its_atoms():
    for stop_on_beliefs in (False, True):
        result = evaluate(OneAtomButtonPresser(), stop_on_beliefs=stop_on_beliefs)
        assert result["success_rate"] == 1.0
        assert result["f1_per_predicate_pooled"] == {"(barrier_open)": 1.0}
    with pytest.raises(ValueError, match=r"effects \['\(through t\)'\] are not among"):
        evaluate_skill(ENV_ID, OneAtomButtonPresser(), {"(through t)": True}, SEEDS[:1],
                       max_steps=8, execute_steps=4, stop_on_beliefs=True)


def test_an_action_only_skill_is_scored_on_success_alone():
    result = evaluate(ButtonPresser(beliefs="none"))
    assert result["success_rate"] == 1.0 and "belief_macro_f1" not in result
    with pytest.raises(ValueError, match="needs a skill with beliefs"):
        evaluate(ButtonPresser(beliefs="none"), stop_on_beliefs=True)


def test_late_and_silent_beliefs_lose_f1_and_a_still_skill_never_succeeds():
    late = evaluate(ButtonPresser(beliefs="late"))
    silent = evaluate(ButtonPresser(beliefs="silent"))
    assert late["success_rate"] == silent["success_rate"] == 1.0
    # 5 atoms; silence about (barrier_open), which holds at the end of each episode, zeroes
    # that atom's F1 and leaves the other four (never true, never predicted) at 1: 4/5.
    assert silent["belief_macro_f1"] == pytest.approx(0.8)
    assert 0.8 < late["belief_macro_f1"] < 1.0
    still = evaluate(ButtonPresser(move=False))
    assert still["success_rate"] == 0.0 and np.isnan(still["mean_steps_success"])


def test_the_effect_lag_counts_steps_from_the_oracle_to_the_beliefs_showing_the_effects():
    assert evaluate(ButtonPresser(), hold=6)["effect_lag_steps"] == [0, 0, 0]
    # Atom 0 must become true, atom 1 false. The oracle shows both from row 2 on (a flicker at
    # row 0 does not count: only the final run does).
    oracle = np.array([[1, 0], [0, 0], [1, 0], [1, 0], [1, 0], [1, 0]], bool)
    targets = [(0, True), (1, False)]

    def lag(belief_rows):
        beliefs = np.array(belief_rows, float)
        return effect_lag(SkillEpisode(True, 6, beliefs, oracle), targets)

    assert lag([[0, 0], [0, 0], [0, 0], [0.9, 0.2], [1, 0], [1, 0]]) == 1
    assert lag([[0, 0], [0.6, 0], [0.8, 0], [1, 0], [1, 0], [1, 0]]) == -1
    assert lag([[0, 0], [0, 0], [1, 0], [1, 0], [1, 0.7], [1, 0]]) == 3
    assert lag([[0, 0], [0, 0], [1, 0], [1, 0], [1, 0], [0.4, 0]]) is None


def test_stopping_on_beliefs_fails_a_skill_that_never_believes_it_is_done():
    """As the planner ends a step: a skill whose world is right but whose beliefs stay silent
    runs out its steps, although stopping on the oracle would count it a success."""
    assert evaluate(ButtonPresser(), stop_on_beliefs=True)["success_rate"] == 1.0
    silent = evaluate(ButtonPresser(beliefs="silent"), stop_on_beliefs=True)
    assert silent["success_rate"] == 0.0


class Claimer:
    """Stands still and claims the barrier open in the samples `pattern` marks (cycled)."""

    skill, n_obs_steps, horizon = "open_barrier", 2, 8

    def __init__(self, pattern: list[bool], belief: float = 1.0):
        self.pattern, self.calls, self.belief = pattern, 0, belief

    def sample(self, history, seed=None):
        claim = self.pattern[self.calls % len(self.pattern)]
        self.calls += 1
        beliefs = np.zeros((self.horizon, 5))
        beliefs[:, 0] = self.belief * claim  # (barrier_open), the env's first atom
        return np.repeat(history[-1][None, :2], self.horizon, 0), beliefs


def test_stopping_on_beliefs_counts_samples_as_the_planners_debounce_does():
    """The planner debounces row 0 of each sample (RosSkillHandle.beliefs): a claim that one
    sample makes in every row, and the next does not repeat, never ends the step."""
    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=0)
    steady = run_skill_from(env, obs, Claimer([True]), EFFECTS, 0, max_steps=40,
                            execute_steps=4, hold=2, stop_on_beliefs=True)
    assert steady.believed_done and steady.steps == 5  # row 0 of the 1st and the 2nd sample
    assert not steady.success  # the oracle judges: the barrier never opened
    obs, _ = env.reset(seed=0)
    flicker = run_skill_from(env, obs, Claimer([True, False]), EFFECTS, 0, max_steps=40,
                             execute_steps=4, hold=2, stop_on_beliefs=True)
    assert not flicker.believed_done and flicker.steps == 40


def test_stopping_on_beliefs_reads_them_at_the_planners_threshold():
    env = gym.make(ENV_ID)
    for threshold, done in ((0.5, True), (0.8, False)):
        obs, _ = env.reset(seed=0)
        episode = run_skill_from(env, obs, Claimer([True], belief=0.7), EFFECTS, 0, max_steps=24,
                                 execute_steps=4, stop_on_beliefs=True, threshold=threshold)
        assert episode.believed_done == done and episode.steps == (5 if done else 24)


class ScriptedPacker:
    """The cube-packing expert for one cube, as a skill; its beliefs are the oracle now, or
    with `blind` the oracle at its first call, forever, or with `silent` all false."""

    n_obs_steps = 1

    def __init__(self, env, color: str, move: bool = True, blind: bool = False,
                 silent: bool = False):
        self.env, self.color, self.move, self.blind = env.unwrapped, color, move, blind
        self.silent = silent
        self.skill = f"pack_{color}"
        self.expert = CubePackingExpert(seed=0)

    def sample(self, history, seed=None):
        if seed % 100_003 == 0:  # run_skill_from starts counting steps at 0
            self.expert.reset(self.env, order=[self.color])
            self.first = self.env.predicates()
        action = self.expert.act(history[-1]) if self.move else history[-1][:4]
        beliefs = self.first if self.blind else self.env.predicates()
        if self.silent:
            beliefs = np.zeros_like(beliefs)
        return action[None].astype(np.float32), beliefs[None].astype(float)


def cube_effects(color: str) -> dict[str, bool]:
    return {f"(packed {color})": True, "(gripper_empty)": True, f"(holding {color})": False}


def test_a_chain_of_scripted_packers_packs_every_cube_at_the_first_try():
    env = gym.make("PACTS/CubePacking-v0")
    order = ["green", "red", "yellow", "blue"]
    policies = {f"pack_{c}": ScriptedPacker(env, c) for c in order}
    effects = {f"pack_{c}": cube_effects(c) for c in order}
    result = run_skill_chain(env, policies, effects, list(policies), seed=5, execute_steps=1,
                             max_steps=300)
    assert result["success"] and result["failed"] is None
    assert result["attempts"] == dict.fromkeys(policies, 1)
    assert env.unwrapped.predicates().tolist() == [False] * 4 + [True] * 5


def test_a_chain_stops_at_a_skill_that_fails_every_retry():
    env = gym.make("PACTS/CubePacking-v0")
    policies = {"pack_red": ScriptedPacker(env, "red"),
                "pack_blue": ScriptedPacker(env, "blue", move=False),
                "pack_green": ScriptedPacker(env, "green")}
    effects = {s: cube_effects(s.split("_")[1]) for s in policies}
    result = run_skill_chain(env, policies, effects, list(policies), seed=5, max_attempts=2,
                             execute_steps=1, max_steps=250)
    assert not result["success"] and result["failed"] == "pack_blue"
    assert result["attempts"] == {"pack_red": 1, "pack_blue": 2}  # green never ran
    with pytest.raises(ValueError, match="home_path"):
        run_skill_chain(gym.make(ENV_ID), {}, {}, [], seed=0)


def test_a_perturbation_mid_skill_is_reported_seen_by_beliefs_that_follow_it_only():
    env = gym.make("PACTS/CubePacking-v0")

    def run(blind: bool, kind: str = "unpack green", silent: bool = False):
        packer = ScriptedPacker(env, "red", blind=blind, silent=silent)
        return [run_skill_episode(env, packer, cube_effects("red"), seed, {"packed": ["green"]},
                                  max_steps=250, execute_steps=1, perturb=(10, kind))
                for seed in (3, 4)]

    seeing, blind = run(blind=False), run(blind=True)
    green = env.unwrapped.predicate_names.index("(packed green)")
    assert all(e.perturbed_at == 10 and e.perturbed_atoms == (green,) for e in seeing + blind)
    # One action per chunk: the next chunk is sampled from the perturbed state, and beliefs
    # that read the oracle agree from the first row after it (latency 0).
    assert [perturbation_seen(e) for e in seeing] == [0, 0]
    assert [perturbation_seen(e) for e in blind] == [None, None]
    assert all(e.success for e in seeing)  # the skill went on and packed red
    summary = perturbation_summary(seeing + blind, "unpack green")
    assert (summary["perturbation_landed"], summary["perturbation_followable"],
            summary["perturbation_seen"]) == (4, 4, 2)
    # Beliefs that said "green is not packed" all along agree after the unpacking, but they
    # did not follow it: not counted as seen.
    silent = run(blind=False, silent=True)
    assert [perturbation_seen(e) for e in silent] == [None, None]
    summary = perturbation_summary(silent, "unpack green")
    assert (summary["perturbation_landed"], summary["perturbation_followable"]) == (2, 0)
    refused = perturbation_summary(run(blind=False, kind="unpack blue"), "unpack blue")
    assert refused["perturbation_landed"] == 0 and "blue" in refused["perturbation_refused"][0]


class BarrierReader:
    """Stands still; its belief in (barrier_open) is the barrier flag of its latest observation
    (the state's last entry), the same for every row of its chunk."""

    skill, n_obs_steps, horizon = "align_t", 2, 8

    def sample(self, history, seed=None):
        actions = np.repeat(history[-1][None, :2], self.horizon, 0)
        beliefs = np.zeros((self.horizon, 5))
        beliefs[:, 0] = history[-1][-1]
        return actions, beliefs


@pytest.mark.parametrize("at, latency", [(6, 2), (8, 0)])
def test_perturbation_latency_counts_the_stale_rows_of_the_chunk_it_lands_in(at, latency):
    # Chunks of 4 executed actions start at steps 0, 4, 8, ... A closing after step 6 leaves
    # rows 7 and 8 from the chunk sampled at step 4; one after step 8 is in the observation
    # the next chunk is sampled from, so it is seen at once.
    env = gym.make(ENV_ID)
    episode = run_skill_episode(env, BarrierReader(), {"(aligned t)": True}, 0,
                                {"barrier_open": True}, max_steps=20, execute_steps=4,
                                perturb=(at, "close_barrier"))
    assert episode.perturbed_at == at and episode.perturbed_atoms == (0,)
    assert perturbation_seen(episode) == latency
