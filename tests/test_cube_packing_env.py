"""CubePacking env: API, determinism, the predicate oracle on constructed states, perturbations."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

# Importing sim_bridge registers the gymnasium ids.
from sim_bridge.envs import cube_packing_scene as scene
from sim_bridge.envs.cube_packing import START_NOISE_XY, CubePackingEnv

COLORS = ["red", "green", "blue", "yellow"]
PREDICATES = (
    [f"(holding {c})" for c in COLORS] + [f"(packed {c})" for c in COLORS] + ["(gripper_empty)"]
)


def holds(env, atom: str) -> bool:
    return bool(env.predicates()[env.predicate_names.index(atom)])


def set_cube(env: CubePackingEnv, color: str, xyz) -> None:
    qadr = env._cube_qadr[color]
    env.data.qpos[qadr : qadr + 7] = [*xyz, 1, 0, 0, 0]
    env.data.qvel[env._cube_dadr[color] : env._cube_dadr[color] + 6] = 0
    mujoco.mj_forward(env.model, env.data)


def grip_cube(env: CubePackingEnv, color: str, xyz) -> None:
    """Put `color` at xyz and close the gripper on it (pads pressed 0.5 mm into the faces)."""
    env.data.mocap_pos[env._mocap] = xyz
    env.data.qpos[env._gripper_qadr : env._gripper_qadr + 7] = [*xyz, 1, 0, 0, 0]
    env.data.qpos[env._finger_qadr] = scene.CUBE_HALF - 0.0005
    env.data.ctrl[:] = 0.0
    set_cube(env, color, xyz)


@pytest.fixture
def env():
    env = CubePackingEnv()
    env.reset(seed=0)
    yield env
    env.close()


def test_registered_env_names_and_spaces():
    env = gym.make("PACTS/CubePacking-v0")
    obs, info = env.reset(seed=0)
    u = env.unwrapped
    assert env.spec.max_episode_steps == 400
    assert u.control_hz == pytest.approx(20.0)
    assert u.predicate_names == PREDICATES
    assert u.action_names == ["target_x", "target_y", "target_z", "gripper_command"]
    assert len(u.state_names) == obs.shape[0] == 24
    assert u.state_names[:4] == ["gripper_x", "gripper_y", "gripper_z", "finger_opening"]
    assert u.state_names[4:9] == ["red_x", "red_y", "red_z", "red_yaw_sin", "red_yaw_cos"]
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert info["predicates"].dtype == bool and info["predicates"].shape == (9,)
    env.close()


# Absolute targets and an unbounded state are deliberate, so the checker's advice is filtered.
@pytest.mark.filterwarnings("ignore:.*(symmetric and normalized|infinity):UserWarning")
def test_gymnasium_env_checker_passes():
    env = CubePackingEnv()
    check_env(env, skip_render_check=True)
    env.close()


def test_bad_constructor_and_reset_arguments_are_named():
    with pytest.raises(ValueError, match="obs_type"):
        CubePackingEnv(obs_type="pixels")
    with pytest.raises(ValueError, match="render_mode"):
        CubePackingEnv(render_mode="human")
    env = CubePackingEnv()
    with pytest.raises(ValueError, match="purple"):
        env.reset(seed=0, options={"packed": ["purple"]})
    with pytest.raises(ValueError, match="string"):
        env.reset(seed=0, options={"packed": "red"})
    with pytest.raises(ValueError, match="stacked"):
        env.reset(seed=0, options={"stacked": ["red"]})


def test_same_seed_same_trajectory_and_other_seed_differs():
    actions = np.random.default_rng(7).uniform(
        CubePackingEnv().action_space.low, CubePackingEnv().action_space.high, size=(30, 4)
    )

    def rollout(seed: int) -> np.ndarray:
        env = CubePackingEnv()
        states = [env.reset(seed=seed)[0]]
        for a in actions:
            states.append(env.step(a.astype(np.float32))[0])
        return np.array(states)

    first, second = rollout(3), rollout(3)
    np.testing.assert_array_equal(first, second)
    assert not np.allclose(first[0], rollout(4)[0])


def test_start_noise_stays_in_the_start_regions():
    env = CubePackingEnv()
    for seed in range(10):
        env.reset(seed=seed)
        for c in COLORS:
            xy = env.data.xpos[env._cube_body[c]][:2]
            assert np.all(np.abs(xy - scene.START_XY[c]) <= START_NOISE_XY + 1e-9)
        assert env.predicates().tolist() == [False] * 8 + [True]


def test_a_wider_start_noise_spreads_the_cubes_further_and_too_wide_is_refused():
    narrow, wide = CubePackingEnv(), CubePackingEnv(start_noise_xy=0.03)
    offsets = {"narrow": [], "wide": []}
    for seed in range(20):
        for name, env in (("narrow", narrow), ("wide", wide)):
            env.reset(seed=seed)
            for c in COLORS:
                offsets[name].append(np.abs(env.data.xpos[env._cube_body[c]][:2]
                                            - scene.START_XY[c]).max())
    assert max(offsets["narrow"]) <= START_NOISE_XY + 1e-9
    # 160 uniform draws in +-3 cm: the widest lies beyond +-1.5 cm unless all are inside.
    assert START_NOISE_XY < max(offsets["wide"]) <= 0.03 + 1e-9
    with pytest.raises(ValueError, match="start_noise_xy"):
        CubePackingEnv(start_noise_xy=0.05)
    with pytest.raises(ValueError, match="start_noise_xy"):
        CubePackingEnv(start_noise_xy=-0.01)


def test_cube_in_container_is_packed_only_below_rim_and_untouched(env):
    slot = scene.SLOT_XY["red"]
    set_cube(env, "red", (*slot, scene.CUBE_HALF))
    assert holds(env, "(packed red)")
    assert not any(holds(env, f"(packed {c})") for c in COLORS[1:])
    set_cube(env, "red", (*slot, scene.CONTAINER_RIM_Z + 0.02))
    assert not holds(env, "(packed red)")
    set_cube(env, "red", (*scene.START_XY["red"], scene.CUBE_HALF))
    assert not holds(env, "(packed red)")
    # Gripped in the container on its floor: touched, so not packed; resting, so not held.
    grip_cube(env, "red", (*slot, scene.CUBE_HALF))
    assert not holds(env, "(packed red)")
    assert not holds(env, "(holding red)") and holds(env, "(gripper_empty)")


def test_lifted_cube_between_both_pads_is_held_and_stays_held(env):
    grip_cube(env, "green", (0.0, 0.0, 0.08))
    assert holds(env, "(holding green)")
    assert not holds(env, "(gripper_empty)")
    assert not any(holds(env, f"(holding {c})") for c in ("red", "blue", "yellow"))
    for _ in range(10):  # 0.5 s of physics: the grip must carry the cube against gravity
        _, _, _, _, info = env.step(np.array([0.0, 0.0, 0.08, 1.0], dtype=np.float32))
    assert info["predicates"][COLORS.index("green")]
    assert env.data.xpos[env._cube_body["green"]][2] == pytest.approx(0.08, abs=0.005)
    for _ in range(10):  # opening drops it
        _, _, _, _, info = env.step(np.array([0.0, 0.0, 0.08, 0.0], dtype=np.float32))
    assert not info["predicates"][COLORS.index("green")] and info["predicates"][-1]


def test_packed_reset_reward_and_termination():
    env = CubePackingEnv()
    obs, info = env.reset(seed=1, options={"packed": ["red", "yellow"]})
    assert info["predicates"].tolist() == [False] * 4 + [True, False, False, True, True]
    hover = np.array([*scene.GRIPPER_START, 0.0], dtype=np.float32)
    _, reward, terminated, _, info = env.step(hover)
    assert reward == 0.5 and not terminated and not info["success"]
    env.reset(seed=1, options={"packed": COLORS})
    _, reward, terminated, _, info = env.step(hover)
    assert reward == 1.0 and terminated and info["success"]


def test_unpack_moves_a_packed_cube_back_to_its_start_region():
    env = CubePackingEnv()
    env.reset(seed=2, options={"packed": ["blue"]})
    assert holds(env, "(packed blue)")
    ok, message = env.perturb("unpack blue")
    assert ok, message
    assert not holds(env, "(packed blue)")
    xy = env.data.xpos[env._cube_body["blue"]][:2]
    assert np.all(np.abs(xy - scene.START_XY["blue"]) <= START_NOISE_XY + 1e-9)
    for _ in range(5):  # the moved cube rests on the table, not in something
        env.step(np.array([*scene.GRIPPER_START, 0.0], dtype=np.float32))
    assert env.data.xpos[env._cube_body["blue"]][2] == pytest.approx(scene.CUBE_HALF, abs=1e-3)
    ok, message = env.perturb("unpack blue")
    assert not ok and "neither packed nor held" in message


def test_unpack_takes_a_held_cube_out_of_the_gripper(env):
    grip_cube(env, "yellow", (0.0, 0.0, 0.08))
    assert holds(env, "(holding yellow)")
    ok, message = env.perturb("unpack yellow")
    assert ok, message
    assert not holds(env, "(holding yellow)") and holds(env, "(gripper_empty)")


@pytest.mark.parametrize(
    "kind, words",
    [
        ("unpack purple", "unknown colour"),
        ("explode", "unknown perturbation"),
        ("", "unknown perturbation"),
        ("unpack red now", "unknown perturbation"),
        (None, "must be a string"),
    ],
)
def test_bad_perturbations_return_false_with_a_reason(env, kind, words):
    ok, message = env.perturb(kind)
    assert not ok and words in message


def test_camera_observation_and_render():
    env = CubePackingEnv(obs_type="pixels_state", render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert obs["pixels"].shape == (96, 96, 3) and obs["pixels"].dtype == np.uint8
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # a rendered scene, not a blank image
    for _ in range(10):  # move the gripper across the image
        moved, *_ = env.step(np.array([-0.2, 0.15, 0.06, 0.0], dtype=np.float32))
    changed = np.abs(moved["pixels"].astype(int) - obs["pixels"].astype(int)).max(axis=2) > 30
    assert changed.sum() > 20
    env.close()


def test_home_path_lets_go_and_returns_the_arm_to_its_start_pose(env):
    from sim_bridge.bridge import SimBridge

    grip_cube(env, "green", (0.05, -0.05, 0.08))
    path = env.home_path()
    assert np.all(path[:, 3] == 0.0)  # the gripper opens first and stays open
    for action in path:
        _, _, _, _, info = env.step(action)
    assert info["predicates"][-1] and not info["predicates"][COLORS.index("green")]
    # 1 cm: the weld lags its target by a few mm at the end of a move.
    assert np.allclose(env.data.xpos[env._gripper_body], scene.GRIPPER_START, atol=0.01)
    bridge = SimBridge("push_barrier")
    ok, message = bridge.home()
    bridge.close()
    assert not ok and "push_barrier has no home motion" in message


def test_bridge_lines_a_late_chunk_up_with_the_observation_it_was_sampled_from():
    from sim_bridge.bridge import SimBridge

    bridge = SimBridge("push_barrier")
    try:
        chunk = np.stack([np.full(2, 100.0 + i, np.float32) for i in range(16)])
        observed = bridge.steps
        for _ in range(3):  # the sampler took three control steps
            bridge.tick()
        bridge.apply_chunk(chunk, execute_steps=8, observed_step=observed)
        queued = [row[0] for row in bridge.queue]
        assert queued == [103.0 + i for i in range(8)]  # rows of steps already run: skipped
        bridge.apply_chunk(chunk, execute_steps=8)  # unknown observation: taken from row 0
        assert bridge.queue[0][0] == 100.0 and len(bridge.queue) == 8
        bridge.apply_chunk(chunk, execute_steps=8, observed_step=observed - 100)
        assert [row[0] for row in bridge.queue] == [115.0]  # very late: the last row only
        with pytest.raises(ValueError, match=r"execute_steps 17 is outside \[1, 16\]"):
            bridge.apply_chunk(chunk, execute_steps=17)
    finally:
        bridge.close()
