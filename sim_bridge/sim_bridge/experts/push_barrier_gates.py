"""Cheap checks that a PushBarrier expert can be imitated, to run before recording from it.

A policy sees the state, so the teacher's action must be a function of the state: built anew at
every step (a fresh instance reset on the current scene) the expert must still do its task, and
copies of it with other seeds, deciding from one state, must agree. `rollout` runs an expert
either way; `chunk_from` runs a copy for a few steps in its own copy of the scene; `near_goal`
picks the frames where imitation needs precision.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim_bridge.envs.push_barrier import PushBarrierEnv
from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES
from sim_bridge.envs.push_barrier_world import PushBarrierWorld

NEAR_GOAL_COVERAGE = 0.5  # a frame is near the goal above this coverage of the active block,
NEAR_GOAL_DISTANCE = 30.0  # or with the block's centre this close to its goal's (px)
HOLD_STEPS = 2  # an alignment counts once the block stays aligned this many steps running


@dataclass
class Rollout:
    success: bool
    steps: int
    states: np.ndarray  # [T, 11] observation t
    actions: np.ndarray  # [T, 2] the action taken from it
    near_goal: np.ndarray  # [T] bool: the active block near its goal at observation t


def near_goal(env, skill: str | None) -> bool:
    """Whether the block that `skill` aligns is near its goal in the current scene."""
    if skill is None or not skill.startswith("align_"):
        return False
    block, world = skill[-1], env.world
    goal = np.asarray(env.layout.goal_poses[block][:2])
    close = np.linalg.norm(world.block_pose(block)[:2] - goal) <= NEAR_GOAL_DISTANCE
    return bool(close or world.coverage(block) > NEAR_GOAL_COVERAGE)


def rollout(
    env,
    make_expert: Callable[[int], object],
    *,
    seed: int,
    max_steps: int,
    options: dict | None = None,
    order: list[str] | None = None,
    until_aligned: str | None = None,
    fresh: bool = False,
    on_step: Callable | None = None,
) -> Rollout:
    """Reset `env` with `seed` and `options`, run the expert `make_expert(seed)` for at most
    `max_steps`. Success: `until_aligned` aligned HOLD_STEPS steps running, or (None) both
    blocks aligned. `fresh`: a new expert, `make_expert(other seed)`, reset on the current
    scene at every step, so it acts from the current state only. `on_step(env, expert, obs)`
    is called before each action (e.g. to question copies of the expert there)."""
    obs, _ = env.reset(seed=seed, options=options)
    u = env.unwrapped
    expert = make_expert(seed)
    expert.reset(env, order=order)
    states, actions, close, held = [], [], [], 0
    for step in range(max_steps):
        if fresh:
            expert = make_expert(seed * 100_003 + step + 1)
            expert.reset(env, order=order)
        if on_step is not None:
            on_step(u, expert, obs)
        action = expert.act(obs)
        states.append(np.asarray(obs, np.float32))
        actions.append(np.asarray(action, np.float32))
        close.append(near_goal(u, expert.skill))
        obs, _, terminated, truncated, _ = env.step(action)
        if until_aligned is None:
            done = terminated
        else:
            aligned = u.world.coverage(until_aligned) >= u.layout.success_coverage
            held = held + 1 if aligned else 0
            done = held >= HOLD_STEPS
        if done or truncated:
            break
    return Rollout(success=bool(done), steps=step + 1, states=np.array(states),
                   actions=np.array(actions), near_goal=np.array(close))


def chunk_from(scratch: PushBarrierEnv, state, expert, order, steps: int) -> np.ndarray:
    """[steps, 2]: the actions `expert` takes from world state `state` in `scratch`, an env
    given a new world (no contact caches) restored to that state, so the scene it was taken
    from is left as it was and every copy starts alike."""
    scratch.world = PushBarrierWorld(scratch.layout)
    scratch.world.restore(state)
    expert.reset(scratch, order=order)
    obs, _ = scratch.observe()
    actions = []
    for _ in range(steps):
        actions.append(np.asarray(expert.act(obs), float))
        obs, *_ = scratch.step(actions[-1])
    return np.array(actions)


def action_spread(chunks: np.ndarray) -> tuple[float, float]:
    """For the chunks [copies, steps, 2] of copies acting from one state: (median over copies
    of the mean over steps of the distance to the copies' mean, the largest mean distance
    between two copies), in px."""
    chunks = np.asarray(chunks, float)
    to_mean = np.linalg.norm(chunks - chunks.mean(axis=0), axis=-1).mean(axis=1)
    pairwise = np.linalg.norm(chunks[:, None] - chunks[None], axis=-1).mean(axis=-1)
    return float(np.median(to_mean)), float(pairwise.max())


def other_blocks(block: str) -> list[str]:
    return [b for b in BLOCK_NAMES if b != block]
