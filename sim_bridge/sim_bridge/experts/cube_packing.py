"""Scripted waypoint expert for CubePacking: above, descend, close, lift, carry, lower, open, up.

Motion is smooth: the commanded gripper position moves along straight segments under a speed
and acceleration limit, and the gripper command ramps at a bounded rate, so the demonstrations
have no jumps a learned policy would have to imitate.
"""

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim_bridge.envs import cube_packing_scene as scene
from sim_bridge.experts.demo_writer import (
    GripperRamp,
    demo_features,
    expert_episode,
    write_demos,
)

TASK = "pack all cubes"


@dataclass
class CubePackingExpertConfig:
    max_speed: float = 0.4  # m/s of the commanded gripper position
    max_accel: float = 3.0  # m/s^2
    hover_z: float = 0.10  # empty gripper travels with the pads above cubes and rim
    grasp_z: float = 0.022  # pads centred on the cube, 4 mm above the table
    carry_z: float = 0.095  # a held cube's bottom clears the 5 cm rim by 2.5 cm
    place_z: float = 0.026  # the cube is let go 6 mm above the table
    release_command: float = 0.35  # a 5.2 cm gap lets go and keeps the fingers off the walls
    command_rate: float = 0.25  # gripper command change per control step
    settle_steps: int = 2  # steps held after the gripper command reaches its target
    position_tolerance: float = 0.004  # m between the gripper and a waypoint to end a move
    move_timeout_steps: int = 10  # steps a move may wait for the gripper after the command arrives
    max_attempts: int = 3  # grasp or placement retries per cube
    execution_noise_xy: float = 0.0  # m: std of a smooth offset added to the executed xy target
    execution_noise_corr: float = 0.9  # per-step correlation of that offset (AR(1) process)
    execution_drop_prob: float = 0.0  # chance per carry that the executed gripper opens mid-way
    execution_drop_steps: int = 4  # steps the executed gripper stays open in such a drop
    execution_drop_latest: int = 8  # a drop starts 1 to this many steps into the carry

    def __post_init__(self):
        positive = {
            "max_speed": self.max_speed,
            "max_accel": self.max_accel,
            "command_rate": self.command_rate,
            "position_tolerance": self.position_tolerance,
            "max_attempts": self.max_attempts,
        }
        for key, value in positive.items():
            if value <= 0:
                raise ValueError(f"{key} must be positive, got {value}")
        if not 0.0 <= self.release_command < 1.0:
            raise ValueError(f"release_command must lie in [0, 1), got {self.release_command}")
        if not (0 < self.grasp_z < self.carry_z and 0 < self.place_z < self.carry_z):
            raise ValueError(
                f"need 0 < grasp_z, place_z < carry_z; got grasp_z={self.grasp_z}, "
                f"place_z={self.place_z}, carry_z={self.carry_z}"
            )
        if self.hover_z <= self.grasp_z:
            raise ValueError(f"hover_z {self.hover_z} must lie above grasp_z {self.grasp_z}")
        if self.settle_steps < 0 or self.move_timeout_steps < 0:
            raise ValueError("settle_steps and move_timeout_steps must be >= 0")
        if self.execution_noise_xy < 0:
            raise ValueError(f"execution_noise_xy must be >= 0, got {self.execution_noise_xy}")
        if not 0.0 <= self.execution_drop_prob <= 1.0:
            raise ValueError(
                f"execution_drop_prob must lie in [0, 1], got {self.execution_drop_prob}"
            )
        for key in ("execution_drop_steps", "execution_drop_latest"):
            value = getattr(self, key)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{key} must be an integer >= 1, got {value!r}")
        if not 0.0 <= self.execution_noise_corr < 1.0:
            raise ValueError(
                f"execution_noise_corr must lie in [0, 1), got {self.execution_noise_corr}"
            )


class CubePackingExpert(GripperRamp):
    """Packs cubes one after another; `skill` is "pack_<color>" while that cube is handled."""

    def __init__(self, *, config: CubePackingExpertConfig | None = None, seed: int | None = None):
        self.config = config or CubePackingExpertConfig()
        self.rng = np.random.default_rng(seed)
        # Its own stream, so execution noise leaves the cube orders drawn from `rng` as they were.
        self.noise_rng = np.random.default_rng(None if seed is None else [seed, 1])
        self.skill: str | None = None
        self.done = True
        self._script: Iterator[np.ndarray] | None = None
        self._offset = np.zeros(2)
        self._steps = 0
        self._drop = range(0)

    def reset(self, env, order: list[str] | None = None) -> None:
        """Plan to pack `order` (default: the unpacked cubes in random order) in `env`."""
        self.env = env.unwrapped
        colors = self.env.colors
        n = len(colors)
        packed = self.env.predicates()[n : 2 * n]
        if order is None:
            order = [c for c, p in zip(colors, packed, strict=True) if not p]
            order = [order[i] for i in self.rng.permutation(len(order))]
        unknown = [c for c in order if c not in colors]
        if unknown:
            raise ValueError(f"unknown colours in order: {unknown}; known: {colors}")
        if len(set(order)) != len(order):
            raise ValueError(f"order repeats a colour: {order}")
        self.order = list(order)
        self._index = {name: i for i, name in enumerate(self.env.state_names)}
        self._state: np.ndarray | None = None
        self._target: np.ndarray | None = None
        self._command = 0.0
        self._speed = 0.0
        self._offset = np.zeros(2)
        self._steps = 0
        self._drop = range(0)
        self.skill = f"pack_{self.order[0]}" if self.order else None
        self.done = not self.order
        self._script = self._run()

    def act(self, obs) -> np.ndarray:
        if self._script is None:
            raise RuntimeError("call reset(env) before act(obs)")
        self._state = np.asarray(obs["state"] if isinstance(obs, dict) else obs, dtype=np.float64)
        if self._target is None:
            self._target = self._gripper().copy()
        if not self.done:
            try:
                return next(self._script)
            except StopIteration:
                self.done = True
                self.skill = None
        return self._action()

    def executed(self, action: np.ndarray) -> np.ndarray:
        """The action to execute: `action` with the current execution noise on it.

        DART-style: the demonstration records `action` (the expert's command) but the robot
        follows the disturbed one, so the data also covers states off the expert's path,
        labelled with the command that corrects them: an xy offset gives off-centre grasps and
        cubes packed off-slot; a drop (the gripper opened mid-carry) gives a cube lying where
        no clean demonstration leaves one, which the expert then picks up again. Call it once
        per env step: the drop window counts its calls.
        """
        cfg = self.config
        self._steps += 1
        dropping = self._steps in self._drop
        if cfg.execution_noise_xy == 0.0 and not dropping:
            return action
        out = np.array(action, dtype=np.float32)
        if cfg.execution_noise_xy > 0.0:
            rho = cfg.execution_noise_corr
            scale = cfg.execution_noise_xy * np.sqrt(1 - rho**2)
            self._offset = rho * self._offset + self.noise_rng.normal(0.0, scale, size=2)
            out[:2] += self._offset
        if dropping:
            out[3] = 0.0
        return out

    # ---- reading the state ---------------------------------------------------------------

    def _gripper(self) -> np.ndarray:
        i = self._index["gripper_x"]
        return self._state[i : i + 3]

    def _holding(self, color: str) -> bool:
        return bool(self.env.predicates()[self.env.colors.index(color)])

    def _cube(self, color: str) -> np.ndarray:
        i = self._index[f"{color}_x"]
        return self._state[i : i + 3]

    def _action(self) -> np.ndarray:
        return np.array([*self._target, self._command], dtype=np.float32)

    # ---- the script ----------------------------------------------------------------------

    def _run(self) -> Iterator[np.ndarray]:
        cfg = self.config
        n = len(self.env.colors)
        for color in self.order:
            self.skill = f"pack_{color}"
            j = self.env.colors.index(color)
            for _ in range(cfg.max_attempts):
                yield from self._pick(color)
                if not self.env.predicates()[j]:
                    yield from self._ramp_command(0.0)
                    yield from self._move(lambda: self._with_z(self._gripper(), cfg.hover_z))
                    continue
                yield from self._place(color)
                if self.env.predicates()[n + j]:
                    break

    def _pick(self, color: str) -> Iterator[np.ndarray]:
        cfg = self.config
        yield from self._ramp_command(0.0)
        yield from self._move(lambda: self._with_z(self._cube(color), cfg.hover_z))
        yield from self._move(lambda: self._with_z(self._cube(color), cfg.grasp_z))
        yield from self._ramp_command(1.0)
        lift_xy = self._gripper()[:2].copy()
        yield from self._move(lambda: np.array([*lift_xy, cfg.carry_z]))

    def _place(self, color: str) -> Iterator[np.ndarray]:
        cfg = self.config
        # Aim the cube, not the gripper, at the slot: the grasp may sit a little off centre.
        offset = self._cube(color)[:2] - self._gripper()[:2]
        goal_xy = np.asarray(scene.SLOT_XY[color]) - offset
        if self.noise_rng.random() < cfg.execution_drop_prob:
            start = self._steps + 1 + int(self.noise_rng.integers(cfg.execution_drop_latest))
            self._drop = range(start, start + cfg.execution_drop_steps)
        # A cube lost on the way ends the placement; the caller picks it up again.
        yield from self._move(lambda: np.array([*goal_xy, cfg.carry_z]),
                              until=lambda: not self._holding(color))
        if self._steps < self._drop.start:  # the carry ended first: no drop this time
            self._drop = range(0)
        if not self._holding(color):
            return
        yield from self._move(lambda: np.array([*goal_xy, cfg.place_z]))
        yield from self._ramp_command(cfg.release_command)
        yield from self._move(lambda: np.array([*goal_xy, cfg.hover_z]))

    def _with_z(self, point: np.ndarray, z: float) -> np.ndarray:
        return np.array([point[0], point[1], z])

    def _move(
        self, waypoint: Callable[[], np.ndarray], until: Callable[[], bool] | None = None
    ) -> Iterator[np.ndarray]:
        """Drive the commanded position to `waypoint()` (re-read each step) with a speed profile,
        or until `until()` turns true."""
        cfg = self.config
        dt = 1.0 / self.env.control_hz
        self._speed = 0.0
        waited = 0
        while until is None or not until():
            goal = waypoint()
            delta = goal - self._target
            dist = float(np.linalg.norm(delta))
            if dist < 1e-6:  # a cube resting against a wall can creep ~1e-8 m a step
                # Judged against the executed target, so execution noise does not stall a move.
                executed = goal + np.array([*self._offset, 0.0])
                close = np.linalg.norm(self._gripper() - executed) < cfg.position_tolerance
                if close or waited >= cfg.move_timeout_steps:
                    return
                waited += 1
            else:
                # Accelerate up to max_speed, and brake so as to arrive with zero speed.
                speed = min(
                    cfg.max_speed,
                    self._speed + cfg.max_accel * dt,
                    np.sqrt(2 * cfg.max_accel * dist),
                )
                step = min(speed * dt, dist)
                self._target = self._target + delta * (step / dist)
                self._speed = step / dt
            yield self._action()


def record_cube_packing(
    out,
    episodes: int,
    seed: int,
    camera: bool,
    *,
    expert: dict | None = None,
    env_kwargs: dict | None = None,
) -> Path:
    """Write `episodes` successful monolithic demonstrations (all four cubes, random order) as a
    LeRobot v3 dataset at `out`. Attempt k resets the env with seed `seed + k`; failures are
    skipped. Features: state, action, the oracle's per-step predicates, and the 96 x 96 camera
    as video when `camera`. `expert` holds CubePackingExpertConfig fields (e.g.
    `execution_noise_xy`); `env_kwargs` go to gym.make (e.g. `start_noise_xy`)."""
    expert = CubePackingExpert(seed=seed, config=CubePackingExpertConfig(**(expert or {})))
    return write_demos(
        out, env_id="PACTS/CubePacking-v0", name="cube_packing", task=TASK, episodes=episodes,
        seed=seed, camera=camera,
        features=lambda u: demo_features(u, "observation.oracle_predicates", camera),
        episode=lambda env, s: demonstration(env, expert, seed=s), env_kwargs=env_kwargs,
    )


def demonstration(env, expert: CubePackingExpert, *, seed: int) -> dict[str, np.ndarray] | None:
    """One expert episode as LeRobot columns [T, ...] (frame t: observation t and the expert's
    action from it; the env executes `expert.executed(action)`), or None when it does not pack
    every cube within the time limit."""
    return expert_episode(env, expert, seed=seed, predicate_key="observation.oracle_predicates",
                          executed=expert.executed)
