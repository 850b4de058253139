"""The scripted CubePacking expert: success rate, smoothness, any subset and order of cubes."""

import gymnasium as gym
import numpy as np
import pytest

# Importing sim_bridge registers the gymnasium ids.
from sim_bridge.envs import cube_packing_scene as scene
from sim_bridge.experts.cube_packing import CubePackingExpert, CubePackingExpertConfig

COLORS = ["red", "green", "blue", "yellow"]


def rollout(env, seed: int, expert, order=None, packed=None):
    """Reset env and expert, then roll the expert out until it is done or time runs out."""
    obs, info = env.reset(seed=seed, options={"packed": packed} if packed else None)
    expert.reset(env, order=order)
    skills, actions, grippers = [], [], [obs[:3]]
    while True:
        action = expert.act(obs)
        if expert.done:
            break
        skills.append(expert.skill)
        actions.append(action)
        obs, _, _, truncated, info = env.step(action)
        grippers.append(obs[:3])
        if truncated:
            break
    return info, skills, np.array(actions), np.array(grippers)


@pytest.fixture(scope="module")
def env():
    env = gym.make("PACTS/CubePacking-v0")
    yield env
    env.close()


def test_expert_packs_all_cubes_in_20_seeded_episodes_smoothly(env):
    # One episode takes ~0.5 s here, so 20 seeds keep this test near 10 s.
    config = CubePackingExpertConfig()
    successes, lengths = 0, []
    for seed in range(20):
        expert = CubePackingExpert(config=config, seed=seed)
        info, skills, actions, grippers = rollout(env, seed, expert)
        successes += info["success"]
        lengths.append(len(actions))
        # Each cube is one phase, in the expert's order.
        assert list(dict.fromkeys(skills)) == [f"pack_{c}" for c in expert.order]
        steps = np.linalg.norm(np.diff(actions[:, :3], axis=0), axis=1)
        assert steps.max() <= config.max_speed / 20 + 1e-6  # bounded commanded speed
        assert np.abs(np.diff(actions[:, 3])).max() <= config.command_rate + 1e-6
        # The real gripper follows without jumps (weld lag adds a little to the command's 2 cm).
        assert np.linalg.norm(np.diff(grippers, axis=0), axis=1).max() < 0.03
    assert successes / 20 >= 0.98, f"{successes}/20 episodes succeeded"
    # ~60-70 control steps per cube; all four finish well inside the 400-step limit.
    assert 50 * 4 <= np.mean(lengths) <= 75 * 4 and max(lengths) < 330, lengths


def test_expert_packs_a_given_subset_in_the_given_order_from_a_packed_start(env):
    expert = CubePackingExpert(seed=0)
    info, skills, _, _ = rollout(env, 1, expert, order=["yellow", "red"], packed=["green", "blue"])
    assert info["success"]
    assert list(dict.fromkeys(skills)) == ["pack_yellow", "pack_red"]
    assert expert.done and expert.skill is None


def test_expert_alone_packs_one_cube_and_leaves_the_others(env):
    info, skills, _, _ = rollout(env, 5, CubePackingExpert(seed=0), order=["blue"])
    packed = info["predicates"][4:8].tolist()
    assert packed == [False, False, True, False] and info["predicates"][-1]
    assert set(skills) == {"pack_blue"} and 50 <= len(skills) <= 80


def test_expert_retries_a_cube_taken_out_of_its_gripper(env):
    obs, info = env.reset(seed=3)
    expert = CubePackingExpert(seed=0)
    expert.reset(env, order=["red", "green"])
    perturbed = False
    for _ in range(400):
        action = expert.act(obs)
        if expert.done:
            break
        obs, _, _, _, info = env.step(action)
        if info["predicates"][0] and not perturbed:  # (holding red): take it away
            perturbed, _ = env.unwrapped.perturb("unpack red")
    assert perturbed and expert.done
    assert info["predicates"][4:8].tolist() == [True, True, False, False]


def test_default_order_is_a_seeded_permutation_of_the_unpacked_cubes(env):
    env.reset(seed=0, options={"packed": ["red"]})
    orders = []
    for seed in (3, 3, 4):
        expert = CubePackingExpert(seed=seed)
        expert.reset(env)
        orders.append(expert.order)
    assert sorted(orders[0]) == ["blue", "green", "yellow"]
    assert orders[0] == orders[1]
    env.reset(seed=0, options={"packed": COLORS})
    expert = CubePackingExpert(seed=0)
    expert.reset(env)
    assert expert.done and expert.order == []


def test_bad_orders_are_rejected(env):
    env.reset(seed=0)
    expert = CubePackingExpert()
    with pytest.raises(RuntimeError, match="reset"):
        expert.act(np.zeros(24, dtype=np.float32))
    with pytest.raises(ValueError, match="purple"):
        expert.reset(env, order=["red", "purple"])
    with pytest.raises(ValueError, match="repeats"):
        expert.reset(env, order=["red", "red"])


@pytest.mark.parametrize(
    "field, value",
    [
        ("max_speed", 0.0),
        ("release_command", 1.0),
        ("carry_z", 0.01),
        ("execution_noise_xy", -0.01),
        ("execution_noise_corr", 1.0),
        ("execution_drop_prob", 1.5),
        ("execution_drop_prob", -0.1),
        ("execution_drop_steps", 0),
        ("execution_drop_latest", 2.5),
    ],
)
def test_bad_configs_are_rejected_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        CubePackingExpertConfig(**{field: value})


def test_execution_noise_moves_the_executed_target_and_keeps_the_command_smooth():
    env = gym.make("PACTS/CubePacking-v0")
    config = CubePackingExpertConfig(execution_noise_xy=0.01)
    expert = CubePackingExpert(config=config, seed=0)
    obs, _ = env.reset(seed=0)
    expert.reset(env)
    offsets = []
    while not expert.done:
        command = expert.act(obs)
        executed = expert.executed(command)
        offsets.append(executed[:2] - command[:2])
        np.testing.assert_array_equal(executed[2:], command[2:])  # height and gripper untouched
        obs, _, _, truncated, _ = env.step(executed)
        if truncated:
            break
    offsets = np.array(offsets)
    # An AR(1) offset with stationary std 1 cm: over ~250 correlated steps the sample std lands
    # well inside 0.5-1.6 cm, and consecutive offsets differ by ~4 mm (sqrt(1 - 0.9^2) cm), not 1.
    assert 0.005 < offsets.std() < 0.016, offsets.std()
    assert np.abs(np.diff(offsets, axis=0)).max() < 0.025
    env.close()
    # Without noise the executed action is the command itself.
    assert CubePackingExpert(seed=0).executed(command) is command


def test_execution_drop_loses_the_cube_mid_carry_and_the_expert_picks_it_up_again():
    env = gym.make("PACTS/CubePacking-v0")
    config = CubePackingExpertConfig(execution_drop_prob=1.0)  # every carry drops its cube
    expert = CubePackingExpert(config=config, seed=0)
    obs, info = env.reset(seed=0)
    expert.reset(env)
    first = expert.order[0]
    j = env.unwrapped.colors.index(first)
    n = len(env.unwrapped.colors)
    opened, held, packed = [], [info["predicates"][j]], [info["predicates"][n + j]]
    commanded_xy = []
    for _ in range(200):
        command = expert.act(obs)
        executed = expert.executed(command)
        np.testing.assert_array_equal(executed[:3], command[:3])  # only the gripper is disturbed
        opened.append(executed[3] != command[3])
        commanded_xy.append(command[:2])
        obs, _, _, _, info = env.step(executed)
        held.append(info["predicates"][j])
        packed.append(info["predicates"][n + j])
    env.close()
    opened, held, packed = np.array(opened), np.array(held), np.array(packed)
    starts = np.flatnonzero(np.diff(opened.astype(int)) == 1) + 1
    assert len(starts) >= 2, "expected a drop on each of at least two carries"
    assert np.all([opened[s : s + 4].all() and not opened[s + 4] for s in starts])
    # The first cube is held, lost during the first drop (outside the container), then grasped
    # again, and between the two the gripper never went on to the slot: the expert gave up the
    # placement (carrying on to the slot, as without the abort, would come within 0 cm of it).
    lost = np.flatnonzero(held[:-1] & ~held[1:])
    assert len(lost) >= 2 and held[lost[0] + 1 :].any(), lost
    assert not packed[: lost[0] + 10].any(), "the first drop must leave the cube outside"
    regrasp = lost[0] + 1 + int(np.argmax(held[lost[0] + 1 :]))
    slot = np.asarray(scene.SLOT_XY[first])
    gap = np.linalg.norm(np.array(commanded_xy[lost[0] : regrasp]) - slot, axis=1).min()
    assert gap > 0.05, f"the gripper went to within {gap:.3f} m of the slot after the drop"


def test_execution_noise_leaves_the_cube_orders_unchanged():
    env = gym.make("PACTS/CubePacking-v0")
    orders = []
    for config in (CubePackingExpertConfig(), CubePackingExpertConfig(execution_drop_prob=0.5,
                                                                      execution_noise_xy=0.01)):
        expert = CubePackingExpert(config=config, seed=3)
        run = []
        for seed in range(3):
            obs, _ = env.reset(seed=seed)
            expert.reset(env)
            run.append(list(expert.order))
            for _ in range(60):  # some noise draws between the resets
                obs, *_ = env.step(expert.executed(expert.act(obs)))
        orders.append(run)
    env.close()
    assert orders[0] == orders[1]
