"""Rollouts on PushBarrier with a clairvoyant policy whose beliefs are the true future.

The clairvoyant policy keeps a private copy of the episode, checks that the rollout shows it
the right observations, and returns as beliefs the oracle predicates its own chunk will
produce. Any misalignment in the rollout (belief row h-1 against the oracle after h - 1 or
h + 1 actions, z_{t+1} against the oracle at t) pulls F1 or CrossCons below 1.
"""

import copy

import gymnasium as gym
import numpy as np
import pytest
import sim_bridge.envs  # noqa: F401  (registers the ids; plain `import sim_bridge` from the repo root finds the folder)
from pacts_core.evaluation.config import EnvSpec, EvalConfig
from pacts_core.evaluation.policy import PolicyPair
from pacts_core.evaluation.results import summarize
from pacts_core.evaluation.rollout import chunk_seed, rollout

ENV = EnvSpec(env_id="PACTS/PushBarrier-v0", max_steps=40)
HORIZON = 12  # > execute_steps, so branches reach beyond the executed prefix


class Clairvoyant:
    """Heads for the button (the barrier opens within the episode), then wanders."""

    def __init__(self, seed: int, execute_steps: int, horizon: int = HORIZON):
        self.env = gym.make("PACTS/PushBarrier-v0").unwrapped
        self.obs, _ = self.env.reset(seed=seed)
        self.execute_steps = execute_steps
        self.horizon = horizon
        self.n_obs_steps = 2
        self.predicate_names = list(self.env.predicate_names)
        self.previous = None
        self.rng = np.random.default_rng(seed)
        self.histories = []

    def sample(self, state, seed=None):
        if self.previous is not None:
            for action in self.previous[: self.execute_steps]:
                self.obs = self.env.step(action)[0]
        assert np.array_equal(state[-1], self.obs), "the rollout showed another observation"
        self.histories.append(state.copy())
        button = np.array(self.env.layout.button_center, np.float32)
        if self.env.world.barrier_open:
            actions = self.rng.uniform(150, 240, (self.horizon, 2)).astype(np.float32)
        else:
            actions = np.repeat(button[None], self.horizon, axis=0)
        future = copy.deepcopy(self.env)
        beliefs = np.stack([future.step(a)[4]["predicates"] for a in actions]).astype(float)
        self.previous = actions
        return actions, beliefs


def run(branch: str, seed: int = 3, execute_steps: int = 8, coherence_every: int = 1):
    config = EvalConfig(execute_steps=execute_steps, branch=branch,
                        coherence_every=coherence_every)
    policy = Clairvoyant(seed, execute_steps)
    return rollout(policy, ENV, config, seed), policy


@pytest.mark.parametrize("branch", ["copy", "replay"])
def test_clairvoyant_beliefs_score_perfectly(branch):
    record, _ = run(branch)
    assert len(record.rewards) == 40 and not record.success  # the time limit ends it
    assert record.decision_steps.tolist() == [0, 8, 16, 24, 32]
    barrier = record.oracle[:, 0]
    assert not barrier[0] and barrier[-1]  # (barrier_open) flips inside the episode
    row = summarize([record], threshold=0.5, rates=np.full(5, 0.5))["per_seed"][0]
    assert row["f1"] == 1.0 and row["accuracy"] == 1.0
    assert row["cross_cons"] == [1.0] * HORIZON
    assert max(row["cross_brier"]) == 0.0
    # the constant baseline is wrong wherever an atom is false: strictly below 1
    assert max(row["baselines"]["constant"]["cross_cons"]) < 1.0


def test_a_shifted_pairing_would_be_caught():
    """With a decision point right before (barrier_open) flips, pairing z_{t+1} with the oracle
    at t, or belief row h with the oracle after h actions, would disagree somewhere: this is
    what makes the perfect scores above bite."""
    probe, _ = run("copy")
    flip = int(np.argmax(probe.oracle[:, 0]))  # the first step after which the barrier is open
    assert flip >= 2
    record, _ = run("copy", execute_steps=flip - 1)
    assert flip - 1 in record.decision_steps.tolist()
    row = summarize([record], threshold=0.5, rates=None)["per_seed"][0]
    assert row["f1"] == 1.0 and row["cross_cons"] == [1.0] * HORIZON
    assert not np.array_equal(record.next_beliefs >= 0.5, record.oracle[record.decision_steps])
    beliefs, oracle = record.chunk_beliefs >= 0.5, record.chunk_oracle
    assert not np.array_equal(beliefs[:, 1:], oracle[:, :-1])


def test_copy_and_replay_branches_agree_and_episodes_repeat():
    copied, _ = run("copy")
    replayed, _ = run("replay")
    assert np.array_equal(copied.chunk_oracle, replayed.chunk_oracle)
    again, _ = run("copy")
    assert np.array_equal(copied.rewards, again.rewards)
    assert np.array_equal(copied.chunk_beliefs, again.chunk_beliefs)


def test_coherence_every_and_history_padding():
    record, policy = run("copy", execute_steps=5, coherence_every=3)
    assert record.decision_steps.tolist() == [0, 5, 10, 15, 20, 25, 30, 35]
    assert record.chunk_steps.tolist() == [0, 15, 30]  # decisions 0, 3, 6
    first = policy.histories[0]
    assert np.array_equal(first[0], first[1])  # the history starts padded with the reset state


class NoisyEnv(gym.Env):
    """Ignores its seed: replaying it cannot reach the live state."""

    observation_space = gym.spaces.Box(-10, 10, (1,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (1,), np.float32)
    predicate_names = ["(up)"]

    def __init__(self, obs_type="state"):
        self.rng = np.random.default_rng()
        self.x = np.zeros(1, np.float32)

    def reset(self, *, seed=None, options=None):
        self.x = self.rng.normal(size=1).astype(np.float32)
        return self.x.copy(), {"predicates": self.x > 0}

    def step(self, action):
        self.x = self.x + np.asarray(action, np.float32)
        return self.x.copy(), 0.0, False, False, {"predicates": self.x > 0}


class Still:
    n_obs_steps = 1
    predicate_names = ["(up)"]

    def sample(self, state, seed=None):
        return np.zeros((4, 1), np.float32), np.full((4, 1), 0.5)


def test_replay_refuses_an_env_that_ignores_its_seed():
    gym.register("Test/Noisy-v0", entry_point=NoisyEnv, max_episode_steps=10)
    config = EvalConfig(execute_steps=2, branch="replay")
    with pytest.raises(RuntimeError, match="not deterministic"):
        rollout(Still(), EnvSpec(env_id="Test/Noisy-v0"), config, seed=0)


def test_unknown_predicates_and_short_chunks_are_named():
    class Stranger(Still):
        predicate_names = ["(flying)"]

    spec = EnvSpec(env_id="PACTS/PushBarrier-v0", max_steps=10)
    with pytest.raises(ValueError, match=r"lacks the policy's predicates \['\(flying\)'\]"):
        rollout(Stranger(), spec, EvalConfig(), seed=0)
    short = Clairvoyant(0, execute_steps=8, horizon=4)
    with pytest.raises(ValueError, match="shorter than execute_steps = 8"):
        rollout(short, spec, EvalConfig(execute_steps=8), seed=0)


def test_unregistered_ids_say_how_to_register():
    with pytest.raises(ValueError, match="pass env_module"):
        EnvSpec(env_id="Nowhere/Env-v0").make()
    with pytest.raises(ValueError, match="cannot import env module"):
        EnvSpec(env_id="Nowhere/Env-v0", env_module="no_such_module_here").make()


class Recorder:
    def __init__(self, n_obs, actions, beliefs):
        self.n_obs_steps, self.predicate_names = n_obs, ["(a)"]
        self.actions, self.beliefs, self.seen = actions, beliefs, []

    def sample(self, state, seed=None):
        self.seen.append((state.shape[0], seed))
        return self.actions, self.beliefs


def test_pair_takes_actions_from_one_and_beliefs_from_the_other():
    actor = Recorder(1, np.ones((4, 2)), np.zeros((4, 1)))
    believer = Recorder(3, None, np.full((4, 1), 0.9))
    pair = PolicyPair(actions_from=actor, beliefs_from=believer)
    assert pair.n_obs_steps == 3
    actions, beliefs = pair.sample(np.zeros((3, 5)), seed=7)
    assert actions is actor.actions and beliefs is believer.beliefs
    assert actor.seen == [(1, 7)] and believer.seen == [(3, 7)]  # each gets its own history


def test_chunk_seeds_differ_per_decision_and_episode():
    seeds = {chunk_seed(s, k) for s in range(5) for k in range(50)}
    assert len(seeds) == 250
    assert chunk_seed(3, 4) == chunk_seed(3, 4)
