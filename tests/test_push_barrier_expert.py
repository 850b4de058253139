"""PushBarrier scripted expert: success over 20 seeds within the episode limit, bounded
motion, skill labels that follow the predicates, single-skill starts, argument checks; and the
earlier queued expert, kept for comparison."""

import gymnasium as gym
import numpy as np
import pytest
from sim_bridge.experts.push_barrier import PushBarrierExpert, PushBarrierExpertConfig, scene_order
from sim_bridge.experts.push_barrier_planner import PushPlannerConfig
from sim_bridge.experts.push_barrier_queued import (
    QueuedPushBarrierExpert,
    QueuedPushBarrierExpertConfig,
)

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

SEEDS = range(20)


def rollout(env, expert, seed, options=None, order=None):
    """Run the expert to success or the time limit; return per-step records."""
    obs, info = env.reset(seed=seed, options=options)
    expert.reset(env, order=order)
    u = env.unwrapped
    rec = {"action": [], "agent": [u.world.agent_position.copy()], "skill": [], "pred": []}
    while True:
        action = expert.act(obs)
        rec["action"].append(action)
        rec["skill"].append(expert.skill)
        rec["pred"].append(info["predicates"])
        obs, _, terminated, truncated, info = env.step(action)
        rec["agent"].append(u.world.agent_position.copy())
        if terminated or truncated:
            rec["success"] = info["success"]
            return {k: (np.array(v) if k != "success" else v) for k, v in rec.items()}


@pytest.fixture(scope="module")
def episodes():
    env = gym.make("PACTS/PushBarrier-v0")  # the registered limit: 1000 control steps
    runs = []
    for seed in SEEDS:
        order = scene_order(seed)  # as the recorder draws it
        run = rollout(env, PushBarrierExpert(seed=seed), seed, order=order)
        runs.append(run | {"order": order})
    env.close()
    return runs


@pytest.mark.slow
def test_expert_reaches_max_reward_in_at_least_95_percent_of_20_seeds(episodes):
    successes = sum(run["success"] for run in episodes)
    assert successes >= 19, f"{successes}/20 seeds aligned both blocks within 1000 steps"
    lengths = [len(run["action"]) for run in episodes if run["success"]]
    assert max(lengths) < 720 and np.median(lengths) < 600  # measured: median 546, max 640
    orders = {tuple(run["order"]) for run in episodes}
    assert orders == {("t", "l"), ("l", "t")}  # both orders were demonstrated


@pytest.mark.slow
def test_expert_motion_is_bounded(episodes):
    lead = PushBarrierExpertConfig().farthest_target
    speed = gym.make("PACTS/PushBarrier-v0").unwrapped.layout.agent_max_speed / 10.0
    for run in episodes:
        # The target lies at most a travel lead from the agent, so it never runs far ahead.
        offset = np.linalg.norm(run["action"] - run["agent"][:-1], axis=1)
        assert offset.max() <= lead + 1.0  # + 1: a path may pass the agent 1 px off
        step = np.linalg.norm(np.diff(run["action"], axis=0), axis=1)
        assert np.median(step) < 12.0 and step.max() < 2 * lead + speed
        agent_step = np.linalg.norm(np.diff(run["agent"], axis=0), axis=1)
        assert agent_step.max() <= speed + 1e-6  # the env's speed cap, per control step


@pytest.mark.slow
def test_skill_labels_follow_the_predicates(episodes):
    """open_barrier until the barrier opens; then, for the first block in `order` not yet
    aligned, push_through until it is through and align until it is aligned."""
    through, aligned = {"t": 1, "l": 2}, {"t": 3, "l": 4}
    for run in episodes:
        skills, pred = run["skill"], run["pred"]
        opened = int(np.argmax(pred[:, 0]))  # first frame that observes (barrier_open)
        assert set(skills[:opened]) == {"open_barrier"}
        for k in range(opened, len(skills)):
            block = next(b for b in run["order"] if not pred[k, aligned[b]])
            kind = "align" if pred[k, through[block]] else "push_through"
            assert skills[k] == f"{kind}_{block}", k
        first, second = run["order"]
        shown = list(dict.fromkeys(skills))  # each skill in the order it first acted
        assert shown == ["open_barrier", f"push_through_{first}", f"align_{first}",
                         f"push_through_{second}", f"align_{second}"]


def test_expert_runs_a_single_skill_from_a_reset_option():
    env = gym.make("PACTS/PushBarrier-v0")
    run = rollout(env, PushBarrierExpert(seed=1), seed=1, options={"aligned": ["t"]})
    assert run["success"] and list(dict.fromkeys(run["skill"])) == ["push_through_l", "align_l"]
    run = rollout(
        env, PushBarrierExpert(seed=2), seed=2, options={"through": ["l"]}, order=["l", "t"]
    )
    assert run["success"] and run["skill"][0] == "align_l"


def test_expert_rejects_bad_orders_and_configs():
    env = gym.make("PACTS/PushBarrier-v0")
    env.reset(seed=0)
    for expert in (PushBarrierExpert(seed=0), QueuedPushBarrierExpert(seed=0)):
        with pytest.raises(ValueError, match="order"):
            expert.reset(env, order=["t", "t"])
        with pytest.raises(ValueError, match="order"):
            expert.reset(env, order=["t", "x"])
    with pytest.raises(RuntimeError, match="reset"):
        PushBarrierExpert().act(None)
    with pytest.raises(ValueError, match="corridor_angle"):
        PushBarrierExpertConfig(corridor_angle=0.0)
    with pytest.raises(ValueError, match="finish_coverage"):
        QueuedPushBarrierExpertConfig(finish_coverage=1.5)
    with pytest.raises(ValueError, match="finalists"):
        PushPlannerConfig(candidates=2, finalists=3)


def test_queued_expert_skips_a_push_whose_block_moves_before_the_agent_does():
    # Seed 2130 once raised IndexError: a scouted push touched a block that was still
    # settling at zero reach, leaving an empty target list. Now that candidate is dropped.
    env = gym.make("PACTS/PushBarrier-v0")
    record = rollout(env, QueuedPushBarrierExpert(seed=2130), 2130)
    assert record["success"]


def test_fixed_candidates_give_one_push_per_state_whatever_the_seed():
    from sim_bridge.experts.push_barrier_planner import PushPlanner

    env = gym.make("PACTS/PushBarrier-v0")
    env.reset(seed=4, options={"barrier_open": True})
    u = env.unwrapped
    goal, start = u.layout.goal_poses["t"], u.world.agent_position.copy()

    def first_targets(seed, fixed):
        config = PushPlannerConfig(fixed_candidates=fixed)
        plan = PushPlanner(u.layout, config, seed=seed).plan(u.world, "t", goal, start)
        return np.array(plan.targets)

    same = [first_targets(seed, fixed=True) for seed in (1, 2)]
    assert same[0].shape == same[1].shape
    np.testing.assert_array_equal(same[0], same[1])
    drawn = [first_targets(seed, fixed=False) for seed in (1, 2)]  # the check can fail
    assert drawn[0].shape != drawn[1].shape or not np.array_equal(drawn[0], drawn[1])
