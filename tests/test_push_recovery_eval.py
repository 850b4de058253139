"""scripts/eval_push_recovery.py reads beliefs as the planner does: row 0 of each sample, 2
samples running. Scripted stand-in policies on the real PushBarrier env, since the question is
which rows the chain reads, not what a model believes."""

import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "eval_push_recovery.py"


def script():
    spec = importlib.util.spec_from_file_location("eval_push_recovery", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class Holder:
    """Holds the agent where it is; believes `(barrier_open)` `first` in row 0 and `rest` in
    the chunk's later rows (the env's first atom), counting its samples."""

    skill, n_obs_steps, horizon = "push_through_t", 2, 8

    def __init__(self, first: bool, rest: bool):
        self.first, self.rest, self.samples = first, rest, 0

    def sample(self, history, seed=None):
        self.samples += 1
        beliefs = np.full((self.horizon, 5), float(self.rest))
        beliefs[0, 0] = float(self.first)
        return np.repeat(history[-1][None, :2], self.horizon, 0), beliefs


def chain(transit: Holder, opener: Holder, max_steps: int = 80) -> dict:
    env = gym.make("PACTS/PushBarrier-v0", max_episode_steps=max_steps + 16)
    policies = {"push_through_t": transit, "open_barrier": opener}
    return script().recovery_chain(env, policies, seed=0, close_at=10, max_steps=max_steps)


def test_a_closing_only_later_rows_predict_is_not_a_hand_over():
    transit = Holder(first=True, rest=False)  # row 0 open: the planner keeps it running
    row = chain(transit, Holder(first=True, rest=True))
    assert row["closed"] and row["seen_at"] is None and row["reopened"] == []
    assert transit.samples == 10  # 80 steps, 8 per sample: it ran to the end


def test_row_0_of_two_samples_hands_over_and_back():
    transit = Holder(first=False, rest=True)  # row 0 believes the barrier closed
    opener = Holder(first=True, rest=True)
    row = chain(transit, opener)
    assert row["seen_at"] == 9  # the 2nd sample's first step (samples at steps 1 and 9)
    # open_barrier believes it open at once and hands back after 2 samples, the gate still
    # closed: counted as such; the chain allows 3 recoveries
    assert row["reopened"] == [False, False, False] and opener.samples == 6
