"""The robosuite bridge envs (Panda on OSC_POSE): quiet import, replayable seeds, the oracles on
constructed states, the perturbations, the scripted experts and the recorder."""

import json
import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from pacts_core.cli import main as pacts
from pacts_core.data.lerobot import LeRobotDataset
from sim_bridge.bridge import SimBridge
from sim_bridge.envs.robosuite_tasks import KNOCK_CLEARANCE, free_spot
from sim_bridge.experts.robosuite_tasks import (
    RobosuiteExpert,
    clear_yaw,
    demonstration,
    grasp_yaw,
    grasp_yaws,
)


@pytest.fixture(scope="module")
def stack():
    env = gym.make("PACTS/RobosuiteStack-v0")
    yield env
    env.close()


@pytest.fixture(scope="module")
def pick_place():
    env = gym.make("PACTS/RobosuitePickPlace-v0")
    yield env
    env.close()


def truth(env) -> dict[str, bool]:
    u = env.unwrapped
    return dict(zip(u.predicate_names, u.predicates().tolist(), strict=True))


def test_import_and_make_print_nothing_of_robosuite():
    code = ("import gymnasium as gym, sim_bridge; e = gym.make('PACTS/RobosuiteStack-v0'); "
            "e.reset(seed=0); e.reset(seed=1); print('ok')")
    out = subprocess.run([sys.executable, "-P", "-c", code], capture_output=True, text=True,
                         timeout=300, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert out.returncode == 0, out.stderr
    assert out.stdout == "ok\n"
    assert "robosuite" not in out.stderr.lower(), out.stderr


def test_a_seed_replays_the_start_and_the_rollout(stack):
    actions = np.array([[0.0, 0.05, 0.95, 0.3, 0.0]] * 10 + [[0.05, 0.0, 0.9, -0.2, 1.0]] * 10,
                       dtype=np.float32)

    def rollout(seed):
        obs, _ = stack.reset(seed=seed)
        states = [obs]
        for action in actions:
            states.append(stack.step(action)[0])
        return np.array(states)

    first, again, other = rollout(7), rollout(7), rollout(8)
    np.testing.assert_array_equal(first, again)
    u = stack.unwrapped
    cube_a = slice(u.state_names.index("cube_a_x"), u.state_names.index("cube_a_z") + 1)
    assert np.abs(first[0, cube_a] - other[0, cube_a]).max() > 1e-3  # seeds place the cubes
    # The arm follows the commanded pose: 0.5 s after a 7 cm step it is within 2 cm.
    assert np.linalg.norm(first[-1, :3] - actions[-1, :3]) < 0.02
    assert abs(first[-1, 3] - actions[-1, 3]) < 0.1  # 0.5 s after a 0.5 rad yaw step


def test_wrong_actions_are_refused_with_their_problem(stack):
    stack.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        stack.step(np.array([0.0, 0.0, np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match="shape"):
        stack.step(np.zeros(7))


def test_stack_oracle_on_constructed_states(stack):
    u = stack.unwrapped
    stack.reset(seed=1)
    assert truth(stack) == {"(grasped cube_a)": False, "(grasped cube_b)": False,
                            "(on cube_a cube_b)": False, "(gripper_empty)": True}
    b = u.object_position("cube_b")
    top = b[2] + u.object_half_extents("cube_b")[2] + u.object_half_extents("cube_a")[2]
    u._set_object_pose("cube_a", [b[0], b[1], top + 0.002], 0.3)
    hold = u.hold_action()
    for _ in range(10):
        stack.step(hold)
    assert truth(stack)["(on cube_a cube_b)"]
    u._set_object_pose("cube_a", [b[0] + 0.12, b[1], top], 0.0)  # beside B, falling
    for _ in range(10):
        stack.step(hold)
    assert not truth(stack)["(on cube_a cube_b)"]


def test_stack_expert_grasps_stacks_and_drop_and_knock_undo_it(stack):
    u = stack.unwrapped
    expert = RobosuiteExpert(seed=0)
    obs, _ = stack.reset(seed=2)
    expert.reset(stack)
    seen_grasp = False
    while not expert.done:
        obs, _, _, _, info = stack.step(expert.act(obs))
        state = truth(stack)
        seen_grasp |= state["(grasped cube_a)"]
        if state["(grasped cube_a)"]:
            assert not state["(gripper_empty)"]
            if u.object_position("cube_a")[2] > 0.9:  # carried high: drop it
                ok, message = u.perturb("drop")
                assert ok, message
                break
    assert seen_grasp
    for _ in range(15):
        stack.step(u.hold_action())
    assert truth(stack)["(gripper_empty)"] and not truth(stack)["(grasped cube_a)"]
    assert u.perturb("drop") == (False, "the gripper holds nothing to drop")
    ok, message = u.perturb("knock cube_a")
    assert not ok and "nothing to knock" in message  # lying on the table: not in place
    assert not u.perturb("knock cube_c")[0]
    assert "unknown perturbation" in u.perturb("push everything")[1]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_stack_expert_stacks(stack, seed):
    frames = demonstration(stack, RobosuiteExpert(seed=seed), seed=seed)
    assert frames is not None, f"the Stack expert failed on seed {seed}"
    assert truth(stack)["(on cube_a cube_b)"]
    assert 60 < len(frames["action"]) < 300


def test_pick_place_start_options_and_knock(pick_place):
    u = pick_place.unwrapped
    pick_place.reset(seed=3, options={"in_bin": ["milk", "can"]})
    for _ in range(5):
        pick_place.step(u.hold_action())
    state = truth(pick_place)
    assert [state[f"(in_bin {o})"] for o in u.objects] == [True, False, False, True]
    assert state["(gripper_empty)"] and not any(state[f"(grasped {o})"] for o in u.objects)
    ok, message = u.perturb("knock milk")
    assert ok, message
    for _ in range(5):
        pick_place.step(u.hold_action())
    assert not truth(pick_place)["(in_bin milk)"] and truth(pick_place)["(in_bin can)"]
    assert not u.perturb("knock bread")[0]  # still in the start bin
    with pytest.raises(ValueError, match="unknown objects"):
        pick_place.reset(seed=3, options={"in_bin": ["toast"]})
    with pytest.raises(ValueError, match="unknown reset options"):
        pick_place.reset(seed=3, options={"packed": ["milk"]})


def test_a_knocked_object_lands_where_a_start_could_put_it_and_clear_of_the_arm(pick_place):
    """The knock lands as the arm leaves the target bin for home (compose-eval's timing): the
    new spot keeps 10 cm from home too, inside robosuite's own start bounds for the object."""
    u = pick_place.unwrapped
    pick_place.reset(seed=20, options={"in_bin": ["milk", "cereal"]})
    home = u.home_pose[:2]
    above_target = [*u.suite.bin2_pos[:2], 1.0, u.eef_yaw(), 0.0]
    for _ in range(30):  # the hand over the target bin, where it lets go of an object
        pick_place.step(np.array(above_target, dtype=np.float32))
    assert np.linalg.norm(u.eef_position()[:2] - home) > 0.3
    center, half = np.array(u.suite.bin1_pos[:2]), np.array(u.suite.bin_size[:2]) / 2 - 0.05
    for name in ("milk", "cereal") * 10:
        u._place_start({"in_bin": ["milk", "cereal"]})  # back in its bin: knockable again
        assert u.perturb(f"knock {name}")[0]
        xy = u.object_position(name)[:2]
        radius = u._object_model(name).horizontal_radius
        assert np.all(np.abs(xy - center) <= half - radius + 1e-9), (name, xy)
        assert np.linalg.norm(xy - home) >= KNOCK_CLEARANCE, (name, xy, home)
        others = [u.object_position(o)[:2] for o in u.objects if o != name]
        assert min(np.linalg.norm(xy - p) for p in others) >= KNOCK_CLEARANCE


def test_free_spot_keeps_its_clearance_or_gives_the_furthest_draw():
    rng = np.random.default_rng(0)
    for _ in range(50):
        xy = free_spot(rng, [0.0, 0.0], [1.0, 1.0], [[0.5, 0.5], [0.2, 0.8]], 0.3)
        assert min(np.linalg.norm(xy - p) for p in ([0.5, 0.5], [0.2, 0.8])) >= 0.3
    cramped = free_spot(rng, [0.0, 0.0], [0.1, 0.1], [[0.05, 0.05]], 1.0)  # nothing is free
    assert np.linalg.norm(cramped - 0.05) > 0.06  # near a corner: the best of 200 draws


def test_a_placement_with_objects_inside_each_other_is_drawn_again(pick_place):
    """robosuite's own draw for seed 30003 puts milk into cereal (the first step topples milk):
    the env draws again, deterministically, until no two objects interpenetrate."""
    u = pick_place.unwrapped
    obs, _ = pick_place.reset(seed=30003, options={"in_bin": []})
    assert u.deepest_overlap() <= 0.002
    again, _ = pick_place.reset(seed=30003, options={"in_bin": []})
    np.testing.assert_array_equal(obs, again)
    start = {o: u.object_position(o).copy() for o in u.objects}
    for _ in range(15):
        pick_place.step(u.hold_action())
    for o in u.objects:  # settling moves an object by well under a centimetre
        assert np.linalg.norm(u.object_position(o)[:2] - start[o][:2]) < 0.005, o
        _, qx, qy, _ = u.object_quat(o)
        assert 1 - 2 * (qx * qx + qy * qy) > np.cos(np.radians(10)), f"{o} tilted"  # its z up


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pick_place_expert_puts_the_last_object_away(pick_place, seed):
    """Each seed leaves one object (a different one) for the expert: 3 starts in ~15 s."""
    u = pick_place.unwrapped
    left = u.objects[seed + 1]
    placed = [o for o in u.objects if o != left]
    expert = RobosuiteExpert(seed=seed)
    obs, _ = pick_place.reset(seed=seed, options={"in_bin": placed})
    expert.reset(pick_place)
    assert expert.order == [left] and expert.skill == f"pick_place_{left}"
    steps = 0
    while not expert.done and steps < 600:
        obs, *_ = pick_place.step(expert.act(obs))
        steps += 1
    assert all(truth(pick_place)[f"(in_bin {o})"] for o in u.objects), truth(pick_place)


def test_an_expert_demonstration_can_handle_one_object_among_the_others(pick_place, tmp_path):
    """`handle`: the can alone from a full start bin (the clutter a short object's skill meets
    first in a composed goal); the others stay in the start bin. ~5 s."""
    u = pick_place.unwrapped
    frames = demonstration(pick_place, RobosuiteExpert(seed=3), seed=3, handle=["can"])
    assert frames is not None
    last = dict(zip(u.predicate_names, frames["observation.oracle_predicates"][-1], strict=True))
    assert [o for o in u.objects if last[f"(in_bin {o})"]] == ["can"]
    assert not truth(pick_place)["(grasped can)"] and truth(pick_place)["(gripper_empty)"]
    assert pacts(["record-demos", "--env", "robosuite_pick_place", "--out", str(tmp_path / "d"),
                  "--episodes", "1", "--recorder-arg", "handle=can"]) == 2


def test_grasp_yaw_closes_across_the_short_side():
    # A box long along world y: the fingers must close along x, i.e. yaw +-pi/2.
    yaw = grasp_yaw(np.array([0.015, 0.05, 0.07]), 0.0, current_yaw=1.0)
    assert abs(abs(yaw) - np.pi / 2) < 1e-6 and yaw > 0  # the one nearer the current yaw
    finger_axis = np.array([-np.sin(yaw), np.cos(yaw)])
    assert abs(finger_axis @ [1.0, 0.0]) > 0.999
    assert grasp_yaw(np.array([0.025, 0.025, 0.04]), 0.7, current_yaw=0.2) == 0.2  # round


def test_clear_yaw_turns_the_open_fingers_away_from_a_neighbour():
    # A neighbour 8 cm along +y: fingers along y (yaw 0) would reach within 3 cm of its side.
    round_can = grasp_yaws(np.array([0.025, 0.025, 0.04]), 0.0, max_width=0.05)
    yaw = clear_yaw(np.zeros(2), [(np.array([0.0, 0.08]), 0.03)], 0.05, 0.0, round_can, 0.03)
    tips = 0.05 * np.array([[-np.sin(yaw), np.cos(yaw)], [np.sin(yaw), -np.cos(yaw)]])
    gap = np.linalg.norm(tips - [0.0, 0.08], axis=1).min() - 0.03
    # clear by 2 cm at least (within 1 cm of the 3 cm counted as enough), turned no further
    assert 0.02 <= gap < 0.03 and 0.3 < abs(yaw) < 1.2
    assert clear_yaw(np.zeros(2), [], 0.05, 0.3, [1.0], 0.03) == 0.3
    # Neighbours on both axes at equal distance: all yaws near equal, so the current one stays.
    ring = [(0.2 * np.array([np.cos(a), np.sin(a)]), 0.01) for a in np.linspace(0, 2 * np.pi, 64)]
    assert abs(clear_yaw(np.zeros(2), ring, 0.05, 0.0, round_can, 0.03)) < 0.25


def test_a_box_narrow_both_ways_is_grasped_across_the_side_that_clears_a_neighbour():
    # Bread (4 x 4.8 cm): both sides fit the open fingers; cereal (3 x 10 cm): only the short.
    bread, cereal = np.array([0.02, 0.024, 0.025]), np.array([0.015, 0.05, 0.075])

    def axes(yaws):  # |finger axis . x| of each yaw
        return {round(abs(np.sin(y)), 6) for y in yaws}

    assert axes(grasp_yaws(bread, 0.0, max_width=0.05)) == {0.0, 1.0}
    assert axes(grasp_yaws(cereal, 0.0, max_width=0.05)) == {1.0}
    # A neighbour 6 cm along -x: the short-side grasp (fingers along x) would reach into it.
    short = grasp_yaw(bread, 0.0, current_yaw=0.3)
    assert abs(np.sin(short)) > 0.999
    yaws = grasp_yaws(bread, 0.0, max_width=0.05)
    yaw = clear_yaw(np.zeros(2), [(np.array([-0.06, 0.0]), 0.028)], 0.05, short, yaws, 0.03)
    assert abs(np.sin(yaw)) < 1e-6  # fingers along y instead
    # A neighbour far away: the short side stays, though the long-side yaw is nearer the hand's.
    assert clear_yaw(np.zeros(2), [(np.array([0.3, 0.3]), 0.028)], 0.05, short, yaws, 0.03) == short


def test_the_bridge_holds_and_runs_chunks_on_robosuite():
    bridge = SimBridge("robosuite_stack", seed=4)
    try:
        start = bridge.state.copy()
        for _ in range(5):
            bridge.tick()
        assert np.linalg.norm(bridge.state[:3] - start[:3]) < 0.01  # held in place
        with pytest.raises(ValueError, match=r"\(horizon, 5\)"):
            bridge.apply_chunk(np.zeros((8, 4), np.float32), 4)
        chunk = np.tile([*start[:2], start[2] - 0.05, 0.0, 0.0], (8, 1)).astype(np.float32)
        bridge.apply_chunk(chunk, 8)
        for _ in range(16):
            bridge.tick()
        assert abs(bridge.state[2] - (start[2] - 0.05)) < 0.01
        assert bridge.home()[0]
    finally:
        bridge.close()


def test_record_demos_writes_a_stack_dataset(tmp_path):
    root = tmp_path / "stack_demos"
    assert pacts(["record-demos", "--env", "robosuite_stack", "--out", str(root),
                  "--episodes", "2", "--seed", "5"]) == 0
    ds = LeRobotDataset(root)
    env = gym.make("PACTS/RobosuiteStack-v0")
    u = env.unwrapped
    assert ds.num_episodes == 2 and ds.fps == 20
    assert ds.features["observation.state"]["names"] == u.state_names
    assert ds.features["action"]["names"] == u.action_names
    assert ds.features["observation.oracle_predicates"]["names"] == u.predicate_names
    episode = ds.episode(0)
    obs, _ = env.reset(seed=5)
    np.testing.assert_allclose(episode["observation.state"][0], obs, atol=1e-6)
    last = episode["observation.oracle_predicates"][-1]
    assert last[u.predicate_names.index("(grasped cube_a)")] == 0.0
    env.close()


def test_place_goals_lie_in_their_bins_within_the_arms_reach(pick_place):
    from sim_bridge.envs.robosuite_tasks import PLACE_REACH

    u = pick_place.unwrapped
    pick_place.reset(seed=0)
    model, data = u.suite.sim.model, u.suite.sim.data
    base = data.body_xpos[model.body_name2id("robot0_base")][:2]
    for index, name in enumerate(u.objects):
        goal = u.place_goal(name)
        assert not u.suite.not_in_bin([goal[0], goal[1], goal[2] + 0.05], index), name
        # Within reach, or, for a bin wholly beyond it (the can's), its point nearest the base.
        center = u.bin_center(name)[:2]
        half = np.array(u.suite.bin_size[:2]) / 4.0 - u.object_half_extents(name)[:2].max() - 0.03
        nearest = np.linalg.norm(np.clip(base, center - half, center + half) - base)
        assert np.linalg.norm(goal[:2] - base) <= max(PLACE_REACH, nearest) + 1e-9, name


def test_home_path_ends_where_the_episode_started(pick_place):
    u = pick_place.unwrapped
    pick_place.reset(seed=5)
    start = u.home_pose.copy()
    path = u.home_path()
    assert path.shape[1] == 5 and np.all(path[:, 4] == 0.0)  # the gripper stays open
    np.testing.assert_allclose(path[-1, :4], start, atol=1e-6)


@pytest.mark.parametrize("obj", ["milk", "bread", "cereal", "can"])
def test_the_shipped_pick_place_skills_fit_the_env(pick_place, obj):
    from pacts_core.inference import load_policy

    policy = load_policy(f"models/robosuite_pick_place/pick_place_{obj}", compile=None)
    assert policy.skill == f"pick_place_{obj}"
    assert policy.state_names == list(pick_place.unwrapped.state_names)
    assert policy.predicate_names == list(pick_place.unwrapped.predicate_names)


@pytest.mark.parametrize("obj", ["milk", "bread", "cereal", "can"])
def test_a_shipped_pick_place_skill_reaches_for_its_object(pick_place, obj):
    """From a seeded start the hand closes at least half of its distance to the object within
    48 steps (the expert closes 83-95 % on this seed; half leaves room for a slower approach)."""
    from pacts_core.inference import load_policy

    policy = load_policy(f"models/robosuite_pick_place/pick_place_{obj}", compile=None)
    u = pick_place.unwrapped
    obs, _ = pick_place.reset(seed=10_000)
    history = [obs, obs]
    start = np.linalg.norm(u.object_position(obj) - obs[:3])
    for step in range(0, 48, 8):
        actions, beliefs = policy.sample(np.stack(history[-2:]), seed=step)
        assert np.isfinite(actions).all() and ((beliefs >= 0) & (beliefs <= 1)).all()
        for action in actions[:8]:
            obs, *_ = pick_place.step(action)
            history.append(obs)
    end = np.linalg.norm(u.object_position(obj) - obs[:3])
    assert start > 0.15 and end < 0.5 * start, f"{start:.3f} m -> {end:.3f} m"


def test_eval_skills_chains_run_compose_evals_goals_offline(tmp_path):
    """`scripts/eval_skills.py --chains` on PickPlace: chain k is compose-eval's goal k, in the
    planner's order, from scene first_seed + k; here goal 1, milk alone (~25 s)."""
    out = tmp_path / "chains.json"
    script = ["scripts/eval_skills.py", "--env", "robosuite_pick_place",
              "models/robosuite_pick_place"]
    run = subprocess.run([sys.executable, "-P", *script, "--chains", "1", "--first-seed", "1",
                          "--json", str(out)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    chain = json.loads(out.read_text())["chains"][0]
    assert chain["seed"] == 1 and chain["order"] == ["pick_place_milk"]
    assert list(chain["attempts"]) == ["pick_place_milk"]
    refused = subprocess.run([sys.executable, "-P", *script, "--chains", "1", "--start", "full"],
                             capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "--chains needs" in refused.stderr


def test_an_expert_demonstration_takes_over_from_a_lead_in(pick_place):
    """`lead_in` drives the scene first, unrecorded: the expert's frames start where it left the
    arm (8 cm aside of the start, gripper closed), and it still puts the can away. ~6 s."""
    u = pick_place.unwrapped

    def aside(env, obs):
        target = obs[:3] + np.array([0.0, 0.08, -0.05])
        for _ in range(30):
            obs, _, _, _, info = env.step(np.array([*target, obs[3], 1.0], dtype=np.float32))
        return obs, info

    frames = demonstration(pick_place, RobosuiteExpert(seed=3), seed=3, handle=["can"],
                           lead_in=aside)
    assert frames is not None and u.placed("can")
    pick_place.reset(seed=3)
    home = u.eef_position().copy()
    first = frames["observation.state"][0]
    assert np.linalg.norm(first[:3] - home - [0.0, 0.08, -0.05]) < 0.02
    assert demonstration(pick_place, RobosuiteExpert(seed=3), seed=3, handle=["can"],
                         lead_in=lambda env, obs: None) is None


def test_a_long_footprint_lets_the_hand_slide_along_its_long_side_before_it_drifts():
    sys.path.insert(0, "scripts")
    from record_robosuite_corrections import drifting, footprint_offset

    square, box = np.array([0.02, 0.02, 0.08]), np.array([0.015, 0.05, 0.075])
    offset = np.array([0.03, -0.02, 0.05])
    assert np.isclose(np.linalg.norm(footprint_offset(offset, 0.7, square)),
                      np.linalg.norm(offset))
    # The box's long side along world y: 4 cm off along it is 0.5 cm beyond its slack of 3.5.
    along = footprint_offset(np.array([0.0, -0.04, 0.05]), 0.0, box)
    assert np.allclose(along, [0.0, -0.005, 0.05]) and not drifting(along, 0.025)
    assert drifting(footprint_offset(np.array([0.03, 0.0, 0.05]), 0.0, box), 0.025)
    # Turned a quarter, the same box has its long side along world x.
    assert np.allclose(footprint_offset(np.array([0.04, 0.0, 0.05]), np.pi / 2, box),
                       [0.0, -0.005, 0.05])


def test_corrections_start_where_the_learned_skill_drifts(tmp_path):
    """scripts/record_robosuite_corrections.py with a drift of 1 mm: the expert takes over as
    soon as the shipped can skill's hand is below the approach height (0-16 steps later), so
    the recorded episode starts below it, and ends with the can in its bin. ~30 s."""
    sys.path.insert(0, "scripts")
    from record_robosuite_corrections import APPROACH_HEIGHT, drifting

    assert drifting(np.array([0.03, 0.0, 0.05]), 0.025)
    assert not drifting(np.array([0.03, 0.0, 0.15]), 0.025)
    assert not drifting(np.array([0.01, 0.01, 0.05]), 0.025)
    out = tmp_path / "corrections"
    run = subprocess.run(
        [sys.executable, "-P", "scripts/record_robosuite_corrections.py",
         "models/robosuite_pick_place/pick_place_can", "--out", str(out), "--episodes", "1",
         "--drift", "0.001", "--seed", "5"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    data = LeRobotDataset(out)
    episode = data.episode(0)
    names = data.features["observation.state"]["names"]
    first = dict(zip(names, episode["observation.state"][0], strict=True))
    assert first["eef_z"] - first["can_z"] < APPROACH_HEIGHT
    last = dict(zip(data.features["observation.oracle_predicates"]["names"],
                    episode["observation.oracle_predicates"][-1], strict=True))
    assert last["(in_bin can)"] == 1
