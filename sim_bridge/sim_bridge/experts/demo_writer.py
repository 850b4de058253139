"""What both experts' recorders share: the LeRobot feature spec and the attempt loop that
keeps the successful episodes."""

from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
from pacts_core.data.lerobot import LeRobotWriter
from tqdm import tqdm

CAMERA_KEY = "observation.images.camera"
MAX_ATTEMPTS_PER_EPISODE = 2  # give up when this many attempts per wanted episode fail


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
