"""Scripted OSC_POSE expert for the robosuite tasks: for each object, turn the fingers across
its short side above it, descend, close, check the grasp (back up and retry on a miss), lift,
carry to the goal, lower, open, rise.

The commanded pose moves along straight segments under a speed and acceleration limit and the
yaw under a rate limit, so demonstrations have no jumps a learned policy would have to imitate.
"""

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim_bridge.envs.robosuite_tasks import YAW_LIMIT
from sim_bridge.experts.demo_writer import (
    GripperRamp,
    demo_features,
    expert_episode,
    write_demos,
)

PREDICATE_KEY = "observation.oracle_predicates"


@dataclass
class RobosuiteExpertConfig:
    max_speed: float = 0.3  # m/s of the commanded end-effector position
    max_accel: float = 2.0  # m/s^2
    yaw_rate: float = 2.0  # rad/s of the commanded yaw
    travel_clearance: float = 0.22  # m above the support: the empty hand clears every object
    carry_clearance: float = 0.2  # m between a carried object's bottom and the support
    place_clearance: float = 0.015  # m above the goal surface where an object is let go
    grasp_below_top: float = 0.03  # m: tall objects are grasped this far below their top
    min_grasp_height: float = 0.02  # m: the pads stay this far above the support
    command_rate: float = 0.25  # gripper command change per control step
    settle_steps: int = 4  # steps held after the gripper command reaches its target
    position_tolerance: float = 0.006  # m between the hand and a waypoint to end a move
    yaw_tolerance: float = 0.05  # rad between the hand's yaw and its target before descending
    move_timeout_steps: int = 20  # steps a move may wait for the hand after the command arrives
    finger_still: float = 2e-4  # m per step: the fingers have stopped closing
    finger_timeout_steps: int = 20  # steps to wait at most for the fingers to stop
    max_attempts: int = 3  # grasp retries per object
    order: str = "tallest_first"  # "tallest_first" or "random": the order objects are handled in
    clear_neighbours: bool = False  # grasp at the yaw whose open fingers stay farthest from others
    finger_reach: float = 0.05  # m from the grasp centre to an open fingertip, along the fingers
    finger_clearance: float = 0.03  # m from every neighbour: open fingertips clear enough
    max_grasp_width: float = 0.05  # m: a side narrower than this may be grasped across (open: 8 cm)

    def __post_init__(self):
        for key in ("max_speed", "max_accel", "yaw_rate", "command_rate", "position_tolerance",
                    "yaw_tolerance", "max_attempts", "travel_clearance", "carry_clearance",
                    "finger_reach", "finger_clearance", "max_grasp_width"):
            if getattr(self, key) <= 0:
                raise ValueError(f"{key} must be positive, got {getattr(self, key)}")
        if self.settle_steps < 0 or self.move_timeout_steps < 0:
            raise ValueError("settle_steps and move_timeout_steps must be >= 0")
        if self.order not in ("tallest_first", "random"):
            raise ValueError(f"order must be 'tallest_first' or 'random', got {self.order!r}")


def closing_yaws(axis: float) -> list[float]:
    """The hand yaws within the limit whose fingers close along the world direction `axis`."""
    # The fingers close along the hand's x axis, (-sin yaw, cos yaw) in the world.
    yaw = np.arctan2(-np.cos(axis), np.sin(axis))
    return [c for c in (yaw + k * np.pi for k in (-2, -1, 0, 1, 2)) if abs(c) <= YAW_LIMIT - 0.1]


def any_yaw_grips(half_extents: np.ndarray) -> bool:
    """A round or square footprint: the fingers close across it at any yaw."""
    return abs(half_extents[0] - half_extents[1]) < 0.002


def footprint_sides(half_extents: np.ndarray, object_yaw: float) -> list[tuple[float, float]]:
    """(half width, world direction across it) of the footprint's two sides, the short first."""
    return sorted([(float(half_extents[0]), object_yaw),
                   (float(half_extents[1]), object_yaw + np.pi / 2)])


def grasp_yaw(half_extents: np.ndarray, object_yaw: float, current_yaw: float) -> float:
    """The hand yaw that closes the fingers across the object's short horizontal side, of the
    two equivalent ones (a grasp repeats every pi) the one nearest `current_yaw`; a round or
    square footprint keeps `current_yaw`."""
    if any_yaw_grips(half_extents):
        return float(current_yaw)
    (_, short), _ = footprint_sides(half_extents, object_yaw)
    return float(min(closing_yaws(short), key=lambda c: abs(c - current_yaw)))


def grasp_yaws(half_extents: np.ndarray, object_yaw: float, max_width: float,
               steps: int = 16) -> list[float]:
    """Every hand yaw the fingers can grasp the object at: `steps` across the yaw range for a
    round or square footprint, else those closing across its short side and, where it is
    narrower than `max_width`, its long side."""
    if any_yaw_grips(half_extents):
        return list(np.linspace(-YAW_LIMIT + 0.1, YAW_LIMIT - 0.1, steps))
    (_, short), (long_half, long) = footprint_sides(half_extents, object_yaw)
    axes = [short, long] if 2 * long_half < max_width else [short]
    return [y for a in axes for y in closing_yaws(a)]


def clear_yaw(center: np.ndarray, neighbours: list[tuple[np.ndarray, float]], reach: float,
              preferred_yaw: float, yaws: list[float], enough: float) -> float:
    """Of `preferred_yaw` and the hand yaws `yaws`, the one whose open fingertips (`reach`
    either side of `center`, along (-sin yaw, cos yaw)) keep farthest from the neighbours'
    footprints ((xy, radius) each), a clearance of `enough` counting as any larger one; within
    1 cm of the best, the nearest to `preferred_yaw` (which wins a tie)."""
    candidates = [float(preferred_yaw), *yaws]

    def clearance(yaw: float) -> float:
        axis = np.array([-np.sin(yaw), np.cos(yaw)])
        tips = [center + reach * axis, center - reach * axis]
        return min([enough] + [float(np.linalg.norm(t - xy)) - r for t in tips
                               for xy, r in neighbours])

    scores = np.array([clearance(y) for y in candidates])
    near_best = [y for y, s in zip(candidates, scores, strict=True) if s >= scores.max() - 0.01]
    return float(min(near_best, key=lambda y: abs(y - preferred_yaw)))


class RobosuiteExpert(GripperRamp):
    """Handles the env's objects one after another; `skill` names the one being handled
    (`pick_place_<object>` for PickPlace, `stack` for Stack)."""

    def __init__(self, *, config: RobosuiteExpertConfig | None = None, seed: int | None = None):
        self.config = config or RobosuiteExpertConfig()
        self.rng = np.random.default_rng(seed)
        self.skill: str | None = None
        self.done = True
        self._script: Iterator[np.ndarray] | None = None

    def reset(self, env, order: list[str] | None = None) -> None:
        """Plan to handle `order` (default: every object not yet in place) in `env`."""
        self.env = env.unwrapped
        pending = self.env.pending_objects()
        if order is None:
            order = list(pending)
            if self.config.order == "random":
                order = [order[i] for i in self.rng.permutation(len(order))]
            else:
                order.sort(key=lambda o: -self._top(o))
        unknown = [o for o in order if o not in pending]
        if unknown:
            raise ValueError(f"objects not to be handled in order: {unknown}; pending: {pending}")
        self.order = list(order)
        hold = self.env.hold_action().astype(np.float64)
        self._target, self._yaw, self._command = hold[:3], float(hold[3]), 0.0
        self._speed = 0.0
        self.skill = self.env.skill_of(self.order[0]) if self.order else None
        self.done = not self.order
        self._script = self._run()

    def act(self, obs) -> np.ndarray:
        if self._script is None:
            raise RuntimeError("call reset(env) before act(obs)")
        if not self.done:
            try:
                return next(self._script)
            except StopIteration:
                self.done = True
                self.skill = None
        return self._action()

    # ---- geometry ------------------------------------------------------------------------

    def _top(self, name: str) -> float:
        return float(self.env.object_position(name)[2] + self.env.object_half_extents(name)[2])

    def _bottom(self, name: str) -> float:
        return float(self.env.object_position(name)[2] - self.env.object_half_extents(name)[2])

    def _grasp_height(self, name: str) -> float:
        """End-effector z of the grasp: the object's centre, or near the top of a tall one."""
        cfg = self.config
        center = self.env.object_position(name)[2]
        return float(max(center, self._top(name) - cfg.grasp_below_top,
                         self._bottom(name) + cfg.min_grasp_height))

    def _neighbours(self, name: str) -> list[tuple[np.ndarray, float]]:
        """(xy, footprint radius) of every other object still in the start bin."""
        env = self.env
        return [(env.object_position(o)[:2], float(np.linalg.norm(env.object_half_extents(o)[:2])))
                for o in env.pending_objects() if o != name]

    def _action(self) -> np.ndarray:
        return np.array([*self._target, self._yaw, self._command], dtype=np.float32)

    # ---- the script ----------------------------------------------------------------------

    def _run(self) -> Iterator[np.ndarray]:
        cfg, env = self.config, self.env
        travel_z = env.surface_z + cfg.travel_clearance
        for name in self.order:
            self.skill = env.skill_of(name)
            for _ in range(cfg.max_attempts):
                yield from self._pick(name, travel_z)
                if not env.grasped(name):
                    yield from self._ramp_command(0.0)
                    yield from self._move(lambda: self._with_z(self._target, travel_z))
                    continue
                yield from self._place(name, travel_z)
                if env.placed(name):
                    break
            yield from self._move(lambda: self._with_z(self._target, travel_z))

    def _pick(self, name: str, travel_z: float) -> Iterator[np.ndarray]:
        cfg, env = self.config, self.env
        yield from self._ramp_command(0.0)
        yield from self._move(lambda: self._with_z(self._target, travel_z))
        extents = env.object_half_extents(name)
        footprint_yaw = env.object_footprint_yaw(name)
        yaw = grasp_yaw(extents, footprint_yaw, self._yaw)
        if cfg.clear_neighbours:
            # the default grasp unless another clears the neighbours by 1 cm more
            yaw = clear_yaw(env.object_position(name)[:2], self._neighbours(name),
                            cfg.finger_reach, yaw,
                            grasp_yaws(extents, footprint_yaw, cfg.max_grasp_width),
                            enough=cfg.finger_clearance)
        yield from self._move(lambda: self._with_z(env.object_position(name), travel_z), yaw=yaw)
        grasp_z = self._grasp_height(name)
        yield from self._move(lambda: self._with_z(env.object_position(name), grasp_z), yaw=yaw)
        yield from self._ramp_command(1.0)
        yield from self._wait_fingers()
        hang = env.eef_position()[2] - self._bottom(name)
        carry_z = env.surface_z + cfg.carry_clearance + hang
        self._carry = (hang, carry_z)
        lift_xy = env.eef_position()[:2].copy()
        yield from self._move(lambda: np.array([*lift_xy, carry_z]),
                              until=lambda: not env.grasped(name))

    def _place(self, name: str, travel_z: float) -> Iterator[np.ndarray]:
        cfg, env = self.config, self.env
        hang, carry_z = self._carry
        # Aim the object, not the hand, at the goal: the grasp may sit a little off centre.
        offset = env.object_position(name)[:2] - env.eef_position()[:2]
        goal = env.place_goal(name)
        goal_xy = goal[:2] - offset
        yield from self._move(lambda: np.array([*goal_xy, carry_z]),
                              until=lambda: not env.grasped(name))
        if not env.grasped(name):
            return
        yield from self._move(lambda: np.array([*goal_xy, goal[2] + cfg.place_clearance + hang]))
        yield from self._ramp_command(0.0)
        yield from self._move(lambda: np.array([*goal_xy, travel_z]))

    def _with_z(self, point: np.ndarray, z: float) -> np.ndarray:
        return np.array([point[0], point[1], z])

    def _move(self, waypoint: Callable[[], np.ndarray], yaw: float | None = None,
              until: Callable[[], bool] | None = None) -> Iterator[np.ndarray]:
        """Drive the commanded position to `waypoint()` (re-read each step) with a speed profile
        and the yaw to `yaw`, until the hand is there, or until `until()` turns true."""
        cfg, env = self.config, self.env
        dt = 1.0 / env.control_hz
        yaw = self._yaw if yaw is None else yaw
        self._speed = 0.0
        waited = 0
        while until is None or not until():
            goal = waypoint()
            delta = goal - self._target
            dist = float(np.linalg.norm(delta))
            turn = yaw - self._yaw
            if dist < 1e-4 and abs(turn) < 1e-9:
                there = np.linalg.norm(env.eef_position() - goal) < cfg.position_tolerance
                turned = abs(env.eef_yaw() - yaw) < cfg.yaw_tolerance
                if (there and turned) or waited >= cfg.move_timeout_steps:
                    return
                waited += 1
            if dist >= 1e-6:
                # Accelerate up to max_speed, and brake so as to arrive with zero speed.
                speed = min(cfg.max_speed, self._speed + cfg.max_accel * dt,
                            np.sqrt(2 * cfg.max_accel * dist))
                step = min(speed * dt, dist)
                self._target = self._target + delta * (step / dist)
                self._speed = step / dt
            self._yaw += float(np.clip(turn, -cfg.yaw_rate * dt, cfg.yaw_rate * dt))
            yield self._action()

    def _wait_fingers(self) -> Iterator[np.ndarray]:
        """Holds still until the fingers stop moving (they close slower than the command)."""
        cfg, env = self.config, self.env
        previous = env.finger_opening()
        for _ in range(cfg.finger_timeout_steps):
            yield self._action()
            opening = env.finger_opening()
            if abs(opening - previous) < cfg.finger_still:
                return
            previous = opening


def demonstration(env, expert: RobosuiteExpert, *, seed: int, options: dict | None = None,
                  handle: list[str] | None = None,
                  lead_in: Callable | None = None) -> dict[str, np.ndarray] | None:
    """One expert episode as LeRobot columns, or None when it does not finish the task; with
    `handle`, the expert moves only those objects, in that order, and the episode counts when
    they are all in place (the others stay where the start put them). `lead_in`: as in
    expert_episode, the expert takes over from where it leaves the scene."""
    return expert_episode(
        env, expert, seed=seed, predicate_key=PREDICATE_KEY, options=options, lead_in=lead_in,
        plan={"order": list(handle)} if handle else None,
        succeeded=(lambda info: all(env.unwrapped.placed(o) for o in handle)) if handle else None,
    )


def _record(env_id: str, name: str, task: str):
    def record(out, episodes: int, seed: int, camera: bool, *, expert: dict | None = None,
               env_kwargs: dict | None = None, handle: list[str] | None = None) -> Path:
        if handle is not None and (isinstance(handle, str) or not handle):
            raise ValueError(f"handle must be a non-empty list of objects, got {handle!r}")
        policy = RobosuiteExpert(seed=seed, config=RobosuiteExpertConfig(**(expert or {})))
        return write_demos(
            out, env_id=env_id, name=name, task=task, episodes=episodes, seed=seed,
            camera=camera, features=lambda u: demo_features(u, PREDICATE_KEY, camera),
            episode=lambda env, s: demonstration(env, policy, seed=s, handle=handle),
            env_kwargs=env_kwargs,
        )

    record.__doc__ = (
        f"Write `episodes` successful {task!r} demonstrations of {env_id} as a LeRobot v3 "
        "dataset at `out` (attempt k: seed `seed + k`; failures skipped). `expert` holds "
        "RobosuiteExpertConfig fields; `env_kwargs` go to gym.make; `handle`: only these "
        "objects are moved, in this order (e.g. one short object among tall ones)."
    )
    return record


record_robosuite_pick_place = _record("PACTS/RobosuitePickPlace-v0", "robosuite_pick_place",
                                      "put each object into its bin")
record_robosuite_stack = _record("PACTS/RobosuiteStack-v0", "robosuite_stack",
                                 "stack cube a on cube b")
