"""A skill evaluated alone (evaluation.skill_eval), with scripted PushBarrier button pressers
whose beliefs are the true future, the future shifted by one step, or silence."""

import copy

import gymnasium as gym
import numpy as np
import pytest
import sim_bridge.envs  # noqa: F401  (registers the gymnasium ids)
from pacts_core.evaluation.skill_eval import evaluate_skill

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
        if self.beliefs == "late":  # every belief one step behind the truth
            return actions, np.vstack([truth[:1], truth[:-1]])
        return actions, truth


def evaluate(policy, **kwargs):
    return evaluate_skill(ENV_ID, policy, EFFECTS, SEEDS, max_steps=80, execute_steps=4,
                          **kwargs)


def test_a_skill_with_true_beliefs_succeeds_and_scores_perfectly():
    result = evaluate(ButtonPresser())
    assert result["success_rate"] == 1.0 and result["episodes"] == 3
    assert result["belief_macro_f1"] == 1.0 and result["belief_macro_f1_pooled"] == 1.0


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
