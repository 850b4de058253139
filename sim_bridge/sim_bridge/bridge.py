"""The robot stand-in without ROS: an environment that always runs at its control rate,
executing the last action chunk and otherwise holding its last command."""

from collections import deque
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

ENV_IDS = {
    "cube_packing": "PACTS/CubePacking-v0",
    "push_barrier": "PACTS/PushBarrier-v0",
    "robosuite_pick_place": "PACTS/RobosuitePickPlace-v0",
    "robosuite_stack": "PACTS/RobosuiteStack-v0",
}


HOME = "(home)"


@dataclass
class BridgeTick:
    """What one control step produced."""

    step: int
    state: np.ndarray
    predicates: np.ndarray
    reward: float
    image: np.ndarray | None


class SimBridge:
    """Owns the environment; `tick()` advances it one control step."""

    def __init__(
        self, env_name: str, seed: int = 0, camera: bool = False, reset_options: dict | None = None
    ):
        if env_name not in ENV_IDS:
            raise ValueError(f"unknown env {env_name!r}; expected one of {sorted(ENV_IDS)}")
        self.env_name, self.seed, self.camera = env_name, seed, camera
        self.reset_options = reset_options
        self.env = gym.make(ENV_IDS[env_name], obs_type="pixels_state" if camera else "state")
        self.unwrapped = self.env.unwrapped
        self.queue: deque[np.ndarray] = deque()
        self.queue_owner = ""  # the skill whose rows are queued, or HOME for the home motion
        self.commanded_steps = 0
        self.episode = 0
        self.reset()

    @property
    def state_names(self) -> list[str]:
        return list(self.unwrapped.state_names)

    @property
    def predicate_names(self) -> list[str]:
        return list(self.unwrapped.predicate_names)

    @property
    def control_hz(self) -> float:
        return float(self.unwrapped.control_hz)

    def reset(self) -> BridgeTick:
        obs, info = self.env.reset(seed=self.seed + self.episode, options=self.reset_options)
        self.episode += 1
        self.steps = 0
        self.queue.clear()
        self._set_obs(obs, info, 0.0)
        self.command = self.unwrapped.hold_action()
        return self.last

    def _set_obs(self, obs, info, reward: float) -> None:
        self.state = np.asarray(obs["state"] if self.camera else obs, dtype=np.float32)
        image = obs["pixels"] if self.camera else None
        self.last = BridgeTick(
            self.steps, self.state, np.asarray(info["predicates"], bool), float(reward), image
        )

    def apply_chunk(self, actions: np.ndarray, execute_steps: int,
                    observed_step: int | None = None, skill: str = "") -> None:
        """Replaces the queue with `execute_steps` rows of a chunk whose row 0 is the command
        for the step after `observed_step` (the observation it was sampled from): the rows of
        steps that ran while the chunk was computed are skipped, so a skill that samples
        ahead (before its previous rows run out) keeps the robot moving without a pause."""
        dim = self.env.action_space.shape[0]
        if actions.ndim != 2 or actions.shape[1] != dim:
            raise ValueError(
                f"action chunk must be (horizon, {dim}) for {self.env_name}, got {actions.shape}"
            )
        if not np.all(np.isfinite(actions)):
            raise ValueError("action chunk contains NaN or infinity")
        if not 1 <= execute_steps <= len(actions):
            raise ValueError(f"execute_steps {execute_steps} is outside [1, {len(actions)}]")
        late = 0 if observed_step is None else min(max(self.steps - observed_step, 0),
                                                   len(actions) - 1)
        self.queue = deque(actions[late:late + execute_steps].astype(np.float32))
        self.queue_owner = skill

    def hold(self) -> bool:
        """Drop a skill's queued rows (not the home motion's): the robot holds its last
        command, where it already is (gripper as it was). True when rows were dropped."""
        if not self.queue or self.queue_owner == HOME:
            return False
        self.queue.clear()
        return True

    def tick(self) -> BridgeTick:
        if self.queue:
            self.command = self.queue.popleft()
            self.commanded_steps += 1  # a step driven by a chunk's row, not a held command
        obs, reward, _, _, info = self.env.step(self.command)
        self.steps += 1
        self._set_obs(obs, info, reward)
        return self.last

    def home(self) -> tuple[bool, str]:
        """Queues the robot's safe-stop motion (cube packing: open, lift, go to the start pose)."""
        if not hasattr(self.unwrapped, "home_path"):
            return False, f"{self.env_name} has no home motion"
        self.queue = deque(self.unwrapped.home_path())
        self.queue_owner = HOME
        return True, f"going home in {len(self.queue)} steps"

    def perturb(self, kind: str) -> tuple[bool, str]:
        ok, message = self.unwrapped.perturb(kind)
        if ok:
            self.last.predicates = np.asarray(self.unwrapped.predicates(), bool)
        return ok, message

    def close(self) -> None:
        self.env.close()
