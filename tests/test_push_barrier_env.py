"""PushBarrier env: API, determinism, barrier physics, the predicate oracle on constructed
states, reward, perturbations, skill-start resets and input checks."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from sim_bridge.envs.push_barrier import PushBarrierEnv
from sim_bridge.envs.push_barrier_layout import ARM, SPAN, make_block_shapes

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

PREDICATES = ["(barrier_open)", "(through t)", "(through l)", "(aligned t)", "(aligned l)"]
T_AREA = SPAN * ARM + (SPAN - ARM) * ARM  # bar + stem


def holds(env: PushBarrierEnv, atom: str) -> bool:
    return bool(env.predicates()[env.predicate_names.index(atom)])


def park_blocks_far_from_goals(env: PushBarrierEnv) -> None:
    env.world.set_block_pose("t", (124.0, 120.0, 0.0))
    env.world.set_block_pose("l", (124.0, 400.0, 0.0))


@pytest.fixture
def env():
    env = PushBarrierEnv()
    env.reset(seed=0)
    return env


def test_registered_env_names_spaces_and_checker():
    env = gym.make("PACTS/PushBarrier-v0")
    obs, info = env.reset(seed=0)
    u = env.unwrapped
    assert env.spec.max_episode_steps == 1000
    assert u.control_hz == pytest.approx(10.0)
    assert u.predicate_names == PREDICATES
    assert u.action_names == ["target_x", "target_y"]
    assert u.state_names == [
        "agent_x", "agent_y", "t_x", "t_y", "t_sin", "t_cos",
        "l_x", "l_y", "l_sin", "l_cos", "barrier_open",
    ]  # fmt: skip
    assert obs.dtype == np.float32 and obs.shape == (11,) and env.observation_space.contains(obs)
    assert info["predicates"].dtype == bool and not info["predicates"].any()
    check_env(PushBarrierEnv(), skip_render_check=True)
    check_env(PushBarrierEnv(obs_type="pixels_state"), skip_render_check=True)


def test_pixel_observations_and_rendering():
    env = PushBarrierEnv(obs_type="pixels_state", render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    assert obs["state"].dtype == np.float32 and obs["state"].shape == (11,)
    assert obs["pixels"].dtype == np.uint8 and obs["pixels"].shape == (96, 96, 3)
    frame = env.render()
    assert frame.shape == (512, 512, 3) and frame.dtype == np.uint8
    gate = tuple(frame[256, 256])  # the middle of the gap
    env.world.open_barrier()
    assert gate == (178, 34, 34) and tuple(env.render()[256, 256]) == (255, 255, 255)
    # the agent (blue) is drawn where the state says it is, also in the 96 x 96 image
    ax, ay = obs["state"][:2] * 96 / 512
    r, g, b = obs["pixels"][int(ay), int(ax)].astype(int)
    assert b > 180 and r < 120


def test_same_seed_same_trajectory_and_seeds_differ():
    rng = np.random.default_rng(3)
    sweep = np.linspace([40.0, 130.0], [240.0, 130.0], 30) + rng.normal(0, 3, (30, 2))  # hits the T
    actions = np.concatenate([sweep, rng.uniform(0, 512, (30, 2))]).astype(np.float32)

    def rollout(env, seed):
        obs, _ = env.reset(seed=seed)
        states, rewards = [obs], []
        for a in actions:
            obs, reward, *_ = env.step(a)
            states.append(obs)
            rewards.append(reward)
        return np.stack(states), np.array(rewards)

    env_a, env_b = PushBarrierEnv(), PushBarrierEnv()
    states_a, rewards_a = rollout(env_a, 11)
    states_b, rewards_b = rollout(env_b, 11)
    again, _ = rollout(env_a, 11)  # the same env, reset again
    np.testing.assert_array_equal(states_a, states_b)
    np.testing.assert_array_equal(rewards_a, rewards_b)
    np.testing.assert_array_equal(states_a, again)
    # the random actions did push a block, so equality is not trivial
    assert np.abs(states_a[-1, 2:10] - states_a[0, 2:10]).max() > 1.0
    other, _ = rollout(env_b, 12)
    assert not np.array_equal(other[0], states_a[0])


def test_start_noise_is_moderate():
    env = PushBarrierEnv()
    lay = env.layout
    for seed in range(10):
        obs, _ = env.reset(seed=seed)
        for name, offset in (("t", 2), ("l", 6)):
            x, y, angle = lay.start_poses[name]
            assert abs(obs[offset] - x) <= lay.start_noise_xy
            assert abs(obs[offset + 1] - y) <= lay.start_noise_xy
            got = np.arctan2(obs[offset + 2], obs[offset + 3])
            assert abs(got - angle) <= lay.start_noise_angle + 1e-6


def push_t_toward_gap(env: PushBarrierEnv, steps: int = 40) -> None:
    """Push the T, sitting left of the gap, straight right at its centre of gravity."""
    env.world.set_block_pose("t", (180.0, 240.0, 0.0))
    env.world.set_agent((110.0, 240.0))
    for k in range(steps):
        env.step(np.array([110.0 + 8.0 * (k + 1), 240.0], np.float32))


def test_closed_gate_stops_blocks_and_open_gap_lets_them_through(env):
    push_t_toward_gap(env)
    xs = env.world.block_vertices("t")[:, 0]
    assert xs.max() < env.layout.barrier_x[0] + 2.0  # pymunk lets contacts overlap ~1 px
    assert not holds(env, "(through t)")
    env.reset(seed=0)
    env.world.open_barrier()
    push_t_toward_gap(env)
    assert holds(env, "(through t)")


def test_touching_the_button_opens_the_barrier(env):
    cx, cy = env.layout.button_center
    edge = cx + env.layout.button_half  # the pad's right edge
    radius = env.layout.agent_radius
    for gap, opens in ((radius + 1.0, False), (radius - 1.0, True)):
        env.reset(seed=0)
        env.world.set_agent((edge + gap, cy))  # the disc clears the pad by 1 px / overlaps 1 px
        obs, *_ = env.step(np.array([edge + gap, cy], np.float32))  # stay put
        assert holds(env, "(barrier_open)") is opens and obs[-1] == float(opens)
    for _ in range(20):  # driving onto the pad from the start opens it too
        obs, *_ = env.step(np.array([cx, cy], np.float32))
    env.step(np.array([200.0, 256.0], np.float32))  # leaving the button keeps it open
    assert holds(env, "(barrier_open)")


def test_oracle_and_reward_on_constructed_states(env):
    park_blocks_far_from_goals(env)
    assert not env.predicates().any() and env.reward() == 0.0
    gx, gy, ga = env.layout.goal_poses["t"]
    env.world.set_block_pose("t", (gx, gy, ga))
    assert env.coverages()["t"] == pytest.approx(1.0)
    assert holds(env, "(through t)") and holds(env, "(aligned t)")
    assert env.reward() == pytest.approx(0.5)  # one of two blocks aligned
    # A sideways shift by d < ARM uncovers the goal along the T's left-facing edges
    # (bar end + stem side = SPAN in all): coverage = 1 - SPAN * d / area.
    for shift, aligned in ((1.0, True), (3.0, False)):
        env.world.set_block_pose("t", (gx + shift, gy, ga))
        expected = 1.0 - SPAN * shift / T_AREA
        assert env.coverages()["t"] == pytest.approx(expected, abs=1e-9)
        assert holds(env, "(aligned t)") is aligned
        assert env.reward() == pytest.approx(min(expected / 0.95, 1.0) / 2)
    lx, ly, la = env.layout.goal_poses["l"]
    env.world.set_block_pose("t", (gx, gy, ga))
    env.world.set_block_pose("l", (lx, ly, la + 0.3))  # rotated: through, not aligned
    assert holds(env, "(through l)") and not holds(env, "(aligned l)")
    env.world.set_block_pose("l", (lx, ly, la))
    _, reward, terminated, _, info = env.step(env.world.agent_position.astype(np.float32))
    assert reward == 1.0 and terminated and info["success"]
    assert info["predicates"][1:].all()


def test_hard_pushes_cannot_squeeze_blocks_through_the_closed_gate(env):
    """An agent driven at full speed through a block into the barrier (the target 400 px past
    it) is stopped once the block sinks MAX_PENETRATION into the wall."""
    rng = np.random.default_rng(1)
    deepest = 0.0
    for trial in range(6):
        env.reset(seed=trial)
        name = ("t", "l")[trial % 2]
        c = env.world.block_pose(name)[:2]
        aim = np.array([256.0, rng.uniform(60.0, 452.0)])
        u = (aim - c) / np.linalg.norm(aim - c)
        for _ in range(10):
            env.step((c - 80.0 * u).astype(np.float32))  # behind the block
        for _ in range(30):
            env.step(np.clip(c + 400.0 * u, 0.0, 512.0).astype(np.float32))
            deepest = max(deepest, env.world.block_vertices(name)[:, 0].max() - 248.0)
        assert not holds(env, f"(through {name})") and not holds(env, "(barrier_open)")
    # 2 px allowed, plus up to 1 px that the solver's own overlap adds within a substep
    assert 0.0 < deepest < 3.0


def test_through_means_wholly_past_the_barrier(env):
    right_face = env.layout.barrier_x[1]
    for x, through in ((right_face + 48.0 + 0.5, True), (right_face + 40.0, False), (200.0, False)):
        env.world.set_block_pose("t", (x, 256.0, 0.0))  # T extends 48 px either side at angle 0
        assert holds(env, "(through t)") is through, x


def test_block_shapes_have_equal_area_and_centred_outlines():
    shapes = make_block_shapes()
    for shape in shapes.values():
        assert shape.area == pytest.approx(T_AREA)
        x, y = shape.outline[:, 0], shape.outline[:, 1]
        cross = x * np.roll(y, -1) - np.roll(x, -1) * y
        centroid = [((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]
        np.testing.assert_allclose(np.array(centroid) / (3 * cross.sum()), 0.0, atol=1e-9)


def test_close_barrier_perturbation(env):
    assert env.perturb("close_barrier") == (False, "the barrier is already closed")
    env.world.open_barrier()
    env.world.set_block_pose("l", (256.0, 256.0, 0.0))  # in the gap
    ok, message = env.perturb("close_barrier")
    assert not ok and "'l'" in message and holds(env, "(barrier_open)")
    park_blocks_far_from_goals(env)
    assert env.perturb("close_barrier") == (True, "barrier closed")
    assert not holds(env, "(barrier_open)")
    push_t_toward_gap(env)  # the gate is back in place
    assert not holds(env, "(through t)")


def test_nudge_undoes_alignment_and_keeps_the_side(env):
    for name in ("t", "l"):
        env.reset(seed=5, options={"aligned": ["t", "l"]})
        before = env.world.block_pose(name)
        ok, message = env.perturb(f"nudge {name}")
        assert ok, message
        moved = np.hypot(*(env.world.block_pose(name)[:2] - before[:2]))
        assert 25.0 <= moved <= 45.0
        assert not holds(env, f"(aligned {name})") and holds(env, f"(through {name})")
    env.reset(seed=5)
    start = env.world.block_pose("t")
    assert env.perturb("nudge t")[0] and not holds(env, "(through t)")
    assert not np.allclose(env.world.block_pose("t"), start)


def test_unknown_perturbations_are_refused_without_raising(env):
    for kind in ("nudge x", "nudge", "open_barrier", "", "unpack red", 3, None):
        ok, message = env.perturb(kind)
        assert not ok and message


def test_nudge_is_deterministic_per_seed():
    poses = []
    for _ in range(2):
        env = PushBarrierEnv()
        env.reset(seed=9, options={"aligned": ["t"]})
        env.perturb("nudge t")
        poses.append(env.world.block_pose("t"))
    np.testing.assert_array_equal(poses[0], poses[1])


@pytest.mark.parametrize(
    "options, expected",
    [
        ({"barrier_open": True}, [1, 0, 0, 0, 0]),
        ({"aligned": ["t"]}, [1, 1, 0, 1, 0]),
        ({"aligned": ["l"], "barrier_open": False}, [0, 0, 1, 0, 1]),
        ({"through": ["l"]}, [1, 0, 1, 0, 0]),
        ({"through": ["t", "l"]}, [1, 1, 1, 0, 0]),
        ({"aligned": ["t"], "through": ["l"]}, [1, 1, 1, 1, 0]),
    ],
)
def test_reset_options_start_where_a_skill_applies(options, expected):
    env = PushBarrierEnv()
    for seed in range(3):
        obs, info = env.reset(seed=seed, options=options)
        np.testing.assert_array_equal(info["predicates"], np.array(expected, dtype=bool))
        assert obs[-1] == float(expected[0])  # the state's barrier flag agrees


@pytest.mark.parametrize(
    "options, words",
    [
        ({"bogus": 1}, "bogus"),
        ({"aligned": "t"}, "aligned"),
        ({"aligned": 3}, "aligned"),
        ({"aligned": ["x"]}, "'x'"),
        ({"through": [1]}, "through"),
        ({"barrier_open": "yes"}, "barrier_open"),
        ([("aligned", ["t"])], "dict"),
    ],
)
def test_bad_reset_options_name_the_problem(options, words):
    with pytest.raises(ValueError, match=words):
        PushBarrierEnv().reset(seed=0, options=options)


def test_bad_actions_and_constructor_arguments(env):
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 1.0], np.float32))
    env.step(np.array([-1e4, 1e4], np.float32))  # clipped into the workspace, not an error
    assert 0.0 <= env.world.agent_position[0] <= 512.0
    with pytest.raises(ValueError, match="obs_type"):
        PushBarrierEnv(obs_type="pixels")
    with pytest.raises(ValueError, match="render_mode"):
        PushBarrierEnv(render_mode="human")


def test_rewards_stay_in_unit_interval_under_random_actions():
    env = PushBarrierEnv()
    env.reset(seed=4, options={"through": ["t"]})
    rng = np.random.default_rng(0)
    for _ in range(100):
        _, reward, *_ = env.step(rng.uniform(0, 512, 2).astype(np.float32))
        assert 0.0 <= reward <= 1.0


def test_transit_start_options_are_seeded_and_name_a_bad_block():
    from sim_bridge.envs.push_barrier import transit_start_options

    starts = [transit_start_options("t", seed) for seed in range(40)]
    assert starts == [transit_start_options("t", seed) for seed in range(40)]
    assert all(s["barrier_open"] and s["aligned"] in ([], ["l"]) for s in starts)
    assert 5 < sum(s["aligned"] == ["l"] for s in starts) < 35  # about half of 40
    assert transit_start_options("l", 3)["aligned"] in ([], ["t"])
    with pytest.raises(ValueError, match="unknown block 'x'"):
        transit_start_options("x", 0)


def test_through_start_options_place_the_block_past_the_gap():
    from sim_bridge.envs.push_barrier import through_start_options

    env = PushBarrierEnv()
    others = set()
    for seed in range(12):
        options = through_start_options("t", seed)
        assert options == through_start_options("t", seed)  # seeded
        _, info = env.reset(seed=seed, options=options)
        predicates = dict(zip(env.predicate_names, info["predicates"], strict=True))
        assert predicates["(barrier_open)"] and predicates["(through t)"]
        assert not predicates["(aligned t)"]
        others.add((bool(predicates["(through l)"]), bool(predicates["(aligned l)"])))
    assert others == {(False, False), (True, False), (True, True)}  # the L: all three states
    with pytest.raises(ValueError, match="unknown block 'x'"):
        through_start_options("x", 0)


def test_through_starts_keep_the_other_block_off_the_goal():
    """Placed through, a block keeps GOAL_CLEARANCE px from the other block's goal (without
    that, 18 of 80 starts put it within 20 px: the agent could not get round to align)."""
    from sim_bridge.envs.push_barrier import GOAL_CLEARANCE, through_start_options

    env = PushBarrierEnv()
    gaps = []
    for block, other in (("t", "l"), ("l", "t")):
        for seed in range(20_000, 20_040):
            env.reset(seed=seed, options=through_start_options(block, seed))
            assert env.goal_obstruction(block) is None
            if env.world.through(other) and env.coverages()[other] < 0.95:  # placed through
                gaps.append(env.world.block_polygon(other).distance(env.world.goal_polygons[block]))
    assert len(gaps) > 15 and min(gaps) >= GOAL_CLEARANCE
    env.reset(seed=0, options={"through": ["t"], "aligned": ["l"]})
    env.world.set_block_pose("l", env.layout.goal_poses["t"])  # the L on the T's goal
    assert "'l' lies 0 px from the goal of 't'" in env.goal_obstruction("t")
