"""What both experts' recorders share: the LeRobot feature spec and the attempt loop that
keeps the successful episodes."""

from collections.abc import Callable, Iterator
from pathlib import Path

import gymnasium as gym
import numpy as np
from pacts_core.data.lerobot import LeRobotWriter
from tqdm import tqdm

CAMERA_KEY = "observation.images.camera"
MAX_ATTEMPTS_PER_EPISODE = 2  # give up when this many attempts per wanted episode fail


def ramp(start: float, goal: float, rate: float) -> list[float]:
    """The values a command takes from `start` to `goal` changing at most `rate` per step."""
    values, value = [], start
    while value != goal:
        change = goal - value
        value = goal if abs(change) <= rate else value + float(np.sign(change)) * rate
        values.append(value)
    return values


class GripperRamp:
    """An expert's gripper command ramp: `_command` moves to a value at `config.command_rate`
    per step, then holds `config.settle_steps` steps; `_action()` gives each step's action."""

    def _ramp_command(self, value: float) -> Iterator[np.ndarray]:
        if self._command == value:
            return
        for command in ramp(self._command, value, self.config.command_rate):
            self._command = command
            yield self._action()
        for _ in range(self.config.settle_steps):
            yield self._action()


def expert_episode(env, expert, *, seed: int, predicate_key: str, options: dict | None = None,
                   executed: Callable[[np.ndarray], np.ndarray] | None = None,
                   plan: dict | None = None,
                   succeeded: Callable[[dict], bool] | None = None,
                   lead_in: Callable | None = None,
                   ) -> dict[str, np.ndarray] | None:
    """One expert episode as LeRobot columns [T, ...] (frame t: observation t and the expert's
    action from it; the env executes `executed(action)`, default the action itself), or None
    when it does not succeed within the time limit. `plan`: keyword arguments of the expert's
    reset; `succeeded(info)` judges the last step (default: the env's `success`).
    `lead_in(env, obs)` drives the env first, unrecorded, and returns the (obs, info) the expert
    takes over from, or None to drop the episode (DAgger-style corrections)."""
    obs, info = env.reset(seed=seed, options=options)
    if lead_in is not None:
        handed_over = lead_in(env, obs)
        if handed_over is None:
            return None
        obs, info = handed_over
    expert.reset(env, **(plan or {}))
    columns: dict[str, list] = {"observation.state": [], "action": [], predicate_key: []}
    pixels = isinstance(obs, dict)
    if pixels:
        columns[CAMERA_KEY] = []
    while True:
        action = expert.act(obs)
        if expert.done:
            break
        columns["observation.state"].append(obs["state"] if pixels else obs)
        columns["action"].append(action)
        columns[predicate_key].append(info["predicates"])
        if pixels:
            columns[CAMERA_KEY].append(obs["pixels"])
        obs, _, _, truncated, info = env.step(action if executed is None else executed(action))
        if truncated:
            return None
    if not (info["success"] if succeeded is None else succeeded(info)) or not columns["action"]:
        return None
    return {key: np.stack(values) for key, values in columns.items()}


def demo_features(u, predicate_key: str, camera: bool, extra: dict | None = None) -> dict:
    """State, action, the oracle's predicates under `predicate_key`, `extra`, and the camera."""
    features = {
        "observation.state": {
            "dtype": "float32",
            "shape": [len(u.state_names)],
            "names": u.state_names,
        },
        "action": {"dtype": "float32", "shape": [len(u.action_names)], "names": u.action_names},
        predicate_key: {
            "dtype": "float32",
            "shape": [len(u.predicate_names)],
            "names": u.predicate_names,
        },
        **(extra or {}),
    }
    if camera:
        size = u.camera_size
        features[CAMERA_KEY] = {
            "dtype": "video",
            "shape": [size, size, 3],
            "names": ["height", "width", "channels"],
        }
    return features


def write_demos(
    out,
    *,
    env_id: str,
    name: str,
    task: str,
    episodes: int,
    seed: int,
    camera: bool,
    features: Callable[[object], dict],
    episode: Callable[[gym.Env, int], dict[str, np.ndarray] | None],
    env_kwargs: dict | None = None,
    attempts_per_episode: int = MAX_ATTEMPTS_PER_EPISODE,
) -> Path:
    """Attempt k runs `episode(env, seed + k)`; its frames are written unless it returns None.

    features: the feature spec, from the unwrapped env.
    env_kwargs: passed to gym.make (e.g. a wider start distribution).
    attempts_per_episode: give up once this many attempts per wanted episode have failed.
    """
    if int(episodes) != episodes or episodes < 1:
        raise ValueError(f"episodes must be a positive integer, got {episodes}")
    out = Path(out)
    if out.exists():
        raise FileExistsError(f"dataset folder {out} already exists; pick a new folder")
    env = gym.make(env_id, obs_type="pixels_state" if camera else "state", **(env_kwargs or {}))
    u = env.unwrapped
    attempts = 0
    try:
        writer = LeRobotWriter(out, fps=round(u.control_hz), robot_type=name, features=features(u))
        with writer, tqdm(total=episodes, desc=f"{name} demos", unit="episode") as bar:
            while writer.num_episodes < episodes:
                if attempts >= attempts_per_episode * episodes:
                    raise RuntimeError(
                        f"only {writer.num_episodes} of {attempts} expert episodes succeeded"
                    )
                frames = episode(env, seed + attempts)
                attempts += 1
                if frames is None:
                    tqdm.write(f"{name}: the expert failed with seed {seed + attempts - 1}")
                    continue
                writer.add_frames(frames, task=task)
                writer.save_episode()
                bar.update()
    finally:
        env.close()
    return out
