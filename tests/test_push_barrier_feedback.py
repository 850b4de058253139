"""The state-feedback PushBarrier expert can be imitated: built anew at every step it still
aligns, copies with other seeds act alike from one state, its action depends on the state and
nothing else, and its task rules follow the scene (button, pending blocks)."""

import gymnasium as gym
import numpy as np
import pytest
import shapely
from sim_bridge.envs.push_barrier import PushBarrierEnv, through_start_options
from sim_bridge.experts.push_barrier import PushBarrierExpert, PushBarrierExpertConfig
from sim_bridge.experts.push_barrier_feedback import PushAlignerConfig, PushProfile
from sim_bridge.experts.push_barrier_gates import action_spread, chunk_from, other_blocks, rollout
from sim_bridge.experts.push_barrier_queued import QueuedPushBarrierExpert

import sim_bridge  # noqa: F401  (registers the gymnasium ids)


@pytest.fixture
def env():
    return gym.make("PACTS/PushBarrier-v0", max_episode_steps=2000)


@pytest.mark.parametrize(("block", "seed"), [("t", 20_000), ("l", 20_001)])
def test_built_anew_at_every_step_it_aligns_from_a_through_start(env, block, seed):
    run = rollout(env, lambda s: PushBarrierExpert(seed=s), seed=seed, max_steps=400,
                  options=through_start_options(block, seed), order=[block, *other_blocks(block)],
                  until_aligned=block, fresh=True)
    assert run.success and run.steps < 300  # measured: 208 (T), 61 (L)
    lead = PushBarrierExpertConfig().farthest_target
    offsets = np.linalg.norm(run.actions - run.states[:, :2], axis=1)
    assert offsets.max() <= lead + 1.0  # the target stays a bounded distance from the agent


def test_copies_with_other_seeds_act_alike_from_one_state(env):
    disagreements = []

    def question(u, expert, obs):
        actions = []
        for seed in (1, 2, 3):
            copy = PushBarrierExpert(seed=seed)
            copy.reset(env, order=expert.order)
            actions.append(copy.act(obs))
        disagreements.append(max(np.abs(a - actions[0]).max() for a in actions))

    run = rollout(env, lambda s: PushBarrierExpert(seed=s), seed=20_002, max_steps=60,
                  options=through_start_options("t", 20_002), order=["t", "l"],
                  until_aligned="t", on_step=question)
    assert len(disagreements) == run.steps and max(disagreements) == 0.0
    # The same check on the queued expert fails: its copies draw other pushes.
    env.reset(seed=20_002, options=through_start_options("t", 20_002))
    queued = []
    for seed in (1, 2):
        copy = QueuedPushBarrierExpert(seed=seed)
        copy.reset(env, order=["t", "l"])
        queued.append(np.array([copy.act(None) for _ in range(30)]))  # past its first plan
    assert not np.array_equal(queued[0], queued[1])


def test_copies_acting_a_chunk_in_their_own_scene_agree_and_leave_the_scene_alone(env):
    rollout(env, lambda s: PushBarrierExpert(seed=s), seed=20_003, max_steps=30,
            options=through_start_options("l", 20_003), order=["l", "t"], until_aligned="l")
    u, scratch = env.unwrapped, PushBarrierEnv()
    state = u.world.snapshot()
    chunks = np.array([chunk_from(scratch, state, PushBarrierExpert(seed=k), ["l", "t"], 8)
                       for k in (1, 2)])
    assert u.world.snapshot() == state  # the scene the copies started from is untouched
    assert action_spread(chunks) == (0.0, 0.0)
    assert np.linalg.norm(np.diff(chunks[0], axis=0), axis=1).max() > 1.0  # it moved
    queued = np.array([chunk_from(scratch, state, QueuedPushBarrierExpert(seed=k),
                                  ["l", "t"], 8) for k in (1, 2)])
    assert action_spread(queued)[1] > 0.0  # the queued expert's copies part


def test_action_spread_is_the_median_copys_mean_distance_to_the_mean():
    chunks = np.zeros((3, 2, 2))
    chunks[1, :, 0] = 3.0  # copies at x = 0, 3, 6: mean 3, distances 3, 0, 3
    chunks[2, :, 0] = 6.0
    assert action_spread(chunks) == (3.0, 6.0)


def test_the_action_depends_on_the_world_state_alone(env):
    """Restored to a state seen earlier (contact caches and the expert's past gone), a new
    expert takes the action the old one took there."""
    env.reset(seed=5)
    u = env.unwrapped
    expert = PushBarrierExpert()
    expert.reset(env)
    seen = []
    for step in range(240):
        obs, _ = u.observe()
        if step % 40 == 3:  # the first while it heads for the button
            seen.append((u.world.snapshot(), expert.act(obs), expert.skill))
        env.step(expert.act(obs))
    assert {skill for *_, skill in seen} >= {"open_barrier", "align_t"}
    for state, action, skill in seen:
        u.world.restore(state)
        fresh = PushBarrierExpert(seed=99)
        fresh.reset(env)
        np.testing.assert_array_equal(fresh.act(u.observe()[0]), action)
        assert fresh.skill == skill


def test_the_task_rules_follow_the_scene(env):
    u = env.unwrapped
    expert = PushBarrierExpert()
    env.reset(seed=0, options={"aligned": ["t"], "through": ["l"], "barrier_open": False})
    expert.reset(env)
    expert.act(None)
    assert expert.skill == "align_l"  # the L is through already: the closed barrier is no matter
    env.reset(seed=0, options={"aligned": ["t"], "barrier_open": False})
    expert.reset(env)
    expert.act(None)
    assert expert.skill == "open_barrier" and not expert.done  # the L still has to pass
    env.reset(seed=0, options={"aligned": ["t", "l"]})
    expert.reset(env)
    np.testing.assert_array_equal(expert.act(None), u.hold_action())
    assert expert.done
    assert u.perturb("nudge t")[0]
    expert.act(None)
    assert expert.skill == "align_t" and not expert.done  # knocked off its goal: pending again
    # A barrier closed behind the first block (the T through, the L not) waits for the T.
    env.reset(seed=0, options={"through": ["t"], "barrier_open": False})
    expert.reset(env, order=["t", "l"])
    expert.act(None)
    assert expert.skill == "align_t"
    expert.reset(env, order=["l", "t"])
    expert.act(None)
    assert expert.skill == "open_barrier"  # the L first: it has to pass


def test_a_block_through_is_kept_clear_of_the_far_face(env):
    """Pushes that would carry a corner of a through block back over the barrier's far face
    count as pressing into an obstacle (they would undo `(through b)`); a block in front of
    the open gap may pass it."""
    u = env.unwrapped
    env.reset(seed=20_000, options=through_start_options("t", 20_000))
    expert = PushBarrierExpert()
    expert.reset(env, order=["t", "l"])
    aligner, world, lay = expert.aligner, u.world, u.layout
    assert world.through("t")
    gap_middle = (lay.barrier_x[1] - 1.0, sum(lay.gap_y) / 2)
    static = aligner._blocking(world, "t")[0]
    assert static.contains(shapely.Point(gap_middle))  # behind the far face: an obstacle
    env.reset(seed=20_000, options={"barrier_open": True})
    expert.reset(env, order=["t", "l"])  # a reset builds a new world
    assert not u.world.through("t")
    assert not expert.aligner._blocking(u.world, "t")[0].contains(shapely.Point(gap_middle))


def test_configs_are_validated():
    with pytest.raises(ValueError, match="contact_spacing"):
        PushAlignerConfig(contact_spacing=0.0)
    with pytest.raises(ValueError, match="standoff"):
        PushAlignerConfig(standoff=-1.0)
    with pytest.raises(ValueError, match="lead"):
        PushProfile(lead=0.0, reach=10.0, travel_lead=10.0)
    with pytest.raises(ValueError, match="press_depth"):
        PushBarrierExpertConfig(press_depth=0.0)
    config = PushBarrierExpertConfig.from_dict({"aligner": {"standoff": 3.0},
                                                "fine_push": {"lead": 8.0, "reach": 20.0,
                                                              "travel_lead": 12.0}})
    assert config.aligner.standoff == 3.0 and config.fine_push == PushProfile(8.0, 20.0, 12.0)
    with pytest.raises(ValueError, match="travel_lead"):
        PushBarrierExpertConfig.from_dict(
            {"coarse_push": {"lead": 30.0, "reach": 60.0, "travel_lead": -1.0}})
