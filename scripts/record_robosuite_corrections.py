"""DAgger-style corrections for a learned robosuite pick_place skill.

From the skill's evaluation starts (the object in the start bin, each other object in its own
bin with probability 1/2, or all four in the start bin as a composed goal starts) the learned
skill runs, unrecorded, until its hand drifts: below the object's grasp approach and more than
`--drift` off it in the plane for 3 steps in a row, or no grasp after `--stall` steps. A seeded
0-16 steps later the scripted expert takes over from wherever the skill left the scene and
moves that object alone into its bin. Only the expert's frames are written (a LeRobot v3
dataset that `pacts segment` cuts like any other). Attempts where the skill grasps the object
before it drifts are skipped: only the states the skill goes wrong from are corrected, so the
corrections do not contradict the demonstrations where the skill is on course.

    MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python -P scripts/record_robosuite_corrections.py \
        models/robosuite_pick_place/pick_place_can --out runs/corrections_can --episodes 150
"""

import argparse
from collections import deque
from pathlib import Path

import numpy as np
import sim_bridge.envs  # noqa: F401  (registers the gymnasium ids)
from pacts_core.inference import load_policy
from sim_bridge.envs.robosuite_tasks import PickPlaceEnv
from sim_bridge.experts.demo_writer import demo_features, write_demos
from sim_bridge.experts.robosuite_tasks import (
    PREDICATE_KEY,
    RobosuiteExpert,
    RobosuiteExpertConfig,
    demonstration,
)

OBJECTS = PickPlaceEnv.objects
DRIFT_STEPS = 3  # steps in a row off the object before the hand counts as drifting
APPROACH_HEIGHT = 0.12  # m above the object's centre: below it the hand should be over it
ATTEMPTS_PER_EPISODE = 40  # most lead-ins grasp without drifting and are skipped


def start_options(name: str, seed: int) -> dict:
    """Half the starts as a composed goal meets them (all in the start bin), half as
    eval_skills.py's (each other object already in its bin with probability 1/2)."""
    rng = np.random.default_rng(seed)
    if rng.random() < 0.5:
        return {"in_bin": []}
    return {"in_bin": [o for o in OBJECTS if o != name and rng.random() < 0.5]}


def drifting(offset: np.ndarray, drift: float) -> bool:
    """The hand is low enough to be grasping yet off the object in the plane."""
    return bool(offset[2] < APPROACH_HEIGHT and np.linalg.norm(offset[:2]) > drift)


def footprint_offset(offset: np.ndarray, footprint_yaw: float, half_extents: np.ndarray
                     ) -> np.ndarray:
    """The hand's offset in the footprint's frame with the slack of a long footprint taken
    out: along each axis, how far it lies beyond the span a grasp across the short side may
    slide over (half extent minus the shorter one). Its length is unchanged for a square."""
    c, s = np.cos(footprint_yaw), np.sin(footprint_yaw)
    local = np.array([c * offset[0] + s * offset[1], -s * offset[0] + c * offset[1]])
    slack = half_extents[:2] - half_extents[:2].min()
    return np.array([*(np.sign(local) * np.maximum(np.abs(local) - slack, 0.0)), offset[2]])


class LeadIn:
    """Runs the learned skill in receding horizon until its hand drifts off the object."""

    def __init__(self, policy, name: str, drift: float, stall: int, execute_steps: int,
                 footprint: bool = False):
        self.policy, self.name = policy, name
        self.drift, self.stall, self.execute_steps = drift, stall, execute_steps
        self.footprint = footprint

    def __call__(self, env, obs, seed: int):
        u = env.unwrapped
        extra = int(np.random.default_rng(seed).integers(0, 17))
        history = deque([obs] * self.policy.n_obs_steps, maxlen=self.policy.n_obs_steps)
        steps = off = 0
        hand_over_at = None
        while True:
            actions, _ = self.policy.sample(np.stack(history), seed=seed * 100_003 + steps)
            for action in actions[: self.execute_steps]:
                obs, _, _, _, info = env.step(action)
                history.append(obs)
                steps += 1
                if u.grasped(self.name) or u.placed(self.name):
                    return None  # on course: nothing to correct
                offset = u.eef_position() - u.object_position(self.name)
                if self.footprint:
                    offset = footprint_offset(offset, u.object_footprint_yaw(self.name),
                                              u.object_half_extents(self.name))
                off = off + 1 if drifting(offset, self.drift) else 0
                if hand_over_at is None and (off >= DRIFT_STEPS or steps >= self.stall):
                    hand_over_at = steps + extra
                if hand_over_at is not None and steps >= hand_over_at:
                    return obs, info


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("skill", type=Path, help="checkpoint folder of a pick_place_<o> skill")
    parser.add_argument("--out", type=Path, required=True, help="new dataset folder")
    parser.add_argument("--episodes", type=int, default=150)
    parser.add_argument("--seed", type=int, default=110_000)
    parser.add_argument("--drift", type=float, default=0.025,
                        help="m off the object in the plane, below the approach, that counts")
    parser.add_argument("--footprint", action="store_true",
                        help="measure the drift beyond the slack of a long footprint (a box "
                        "grasped across its short side may be held off-centre along its long one)")
    parser.add_argument("--stall", type=int, default=150,
                        help="steps without a grasp after which the expert takes over anyway")
    parser.add_argument("--execute-steps", type=int, default=8)
    args = parser.parse_args()
    policy = load_policy(args.skill, compile="trace")
    name = policy.skill.removeprefix("pick_place_")
    if name not in OBJECTS or not policy.skill.startswith("pick_place_"):
        parser.error(f"{args.skill} holds skill {policy.skill!r}; corrections need one of "
                     f"{[f'pick_place_{o}' for o in OBJECTS]}")
    if args.drift <= 0 or args.stall < 1:
        parser.error("--drift must be positive and --stall at least 1")
    lead_in = LeadIn(policy, name, args.drift, args.stall, args.execute_steps,
                     footprint=args.footprint)
    expert = RobosuiteExpert(seed=args.seed, config=RobosuiteExpertConfig())
    write_demos(
        args.out, env_id="PACTS/RobosuitePickPlace-v0", name="robosuite_pick_place",
        task="put each object into its bin", episodes=args.episodes, seed=args.seed,
        camera=False, features=lambda u: demo_features(u, PREDICATE_KEY, False),
        episode=lambda env, s: demonstration(
            env, expert, seed=s, options=start_options(name, s), handle=[name],
            lead_in=lambda env, obs: lead_in(env, obs, s)),
        attempts_per_episode=ATTEMPTS_PER_EPISODE,
    )
    print(f"corrections: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
