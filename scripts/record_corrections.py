"""DAgger-style corrections for a learned PushBarrier push_through or align skill.

From the skill's evaluation starts (push_through_<b>: `transit_start_options`, barrier open, the
other block aligned with probability 1/2; align_<b>: `through_start_options`, the block just
past the gap) the learned skill runs for a random number of steps, unrecorded; then the
scripted expert takes over from wherever the skill left the scene and finishes the skill. Only
the expert's frames are written, as monolithic demonstrations (a LeRobot v3 dataset) that
`pacts segment` cuts like any other: the skill's segments then start from states the learned
skill reaches and the expert never does on its own (a block pushed past its goal, stuck in the
gap), which is what DAgger adds to behaviour cloning. An episode ends the step the skill's
effect holds (the block through, or aligned), or `--after` steps later for `pacts segment
--keep-after`. Attempts where the skill already reached its
effect, or the expert fails, are skipped.

    .venv/bin/python -P scripts/record_corrections.py models/push_barrier/align_t \
        --out runs/corrections --episodes 150 --seed 30000
"""

import argparse
from collections import deque
from pathlib import Path

import numpy as np
import sim_bridge.envs  # noqa: F401  (registers the gymnasium ids)
from pacts_core.inference import load_policy
from sim_bridge.envs.push_barrier import skill_starts
from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES
from sim_bridge.experts.demo_writer import demo_features, write_demos
from sim_bridge.experts.push_barrier import (
    SKILLS,
    TASK,
    PushBarrierExpert,
    demonstration,
)

EPISODE_STEPS = 1400  # the longest lead-in, then twice what the expert needs for both blocks
ATTEMPTS_PER_EPISODE = 5  # many lead-ins succeed alone or leave a scene the expert cannot mend


class LeadIn:
    """Runs the learned skill in receding horizon for a seeded number of steps; in a seeded
    fraction of episodes the barrier closes at a seeded step of it (retried while a block is in
    the gap), which ends the lead-in: the expert then opens it again and finishes, as the
    planner's open_barrier and a restarted skill do after a closing."""

    def __init__(self, policy, effect: str, steps: tuple[int, int], execute_steps: int,
                 close: float = 0.0):
        self.policy = policy
        self.effect = effect
        self.steps = steps
        self.execute_steps = execute_steps
        self.close = close

    def __call__(self, env, obs, seed: int):
        u = env.unwrapped
        rng = np.random.default_rng(seed)
        steps = int(rng.integers(self.steps[0], self.steps[1] + 1))
        close_at = int(rng.integers(1, steps + 1)) if rng.random() < self.close else None
        history = deque([obs] * self.policy.n_obs_steps, maxlen=self.policy.n_obs_steps)
        done = 0
        while done < steps:
            actions, _ = self.policy.sample(np.stack(history), seed=seed * 100_003 + done)
            for action in actions[: min(self.execute_steps, steps - done)]:
                obs, _, _, _, info = env.step(action)
                history.append(obs)
                done += 1
                if info["predicates"][u.predicate_names.index(self.effect)]:
                    return None  # the skill did it alone: nothing to correct
                if close_at is not None and done >= close_at and u.perturb("close_barrier")[0]:
                    return u.observe()
        return obs, info


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("skill", type=Path,
                        help="checkpoint folder of push_through_<b> or align_<b>")
    parser.add_argument("--out", type=Path, required=True, help="new dataset folder")
    parser.add_argument("--episodes", type=int, default=150)
    parser.add_argument("--seed", type=int, default=30_000)
    parser.add_argument("--lead-in", type=int, nargs=2, default=(40, 600), metavar=("MIN", "MAX"),
                        help="steps of the learned skill before the expert takes over")
    parser.add_argument("--execute-steps", type=int, default=8)
    parser.add_argument("--close-in-lead-in", type=float, default=0.0, metavar="FRACTION",
                        help="episodes whose lead-in ends with the barrier closed at a seeded "
                        "step (push_through only)")
    parser.add_argument("--after", type=int, default=0, metavar="STEPS",
                        help="steps the expert goes on past the effect (for `pacts segment "
                        "--keep-after`: the beliefs see the state past it)")
    args = parser.parse_args()
    policy = load_policy(args.skill, compile="trace")
    if policy.skill not in SKILLS[1:]:
        parser.error(f"{args.skill} holds skill {policy.skill!r}; corrections need one of "
                     f"{list(SKILLS[1:])}")
    if not 1 <= args.lead_in[0] <= args.lead_in[1]:
        parser.error(f"--lead-in must be 1 <= MIN <= MAX, got {args.lead_in}")
    if not 0.0 <= args.close_in_lead_in <= 1.0:
        parser.error(f"--close-in-lead-in must be in [0, 1], got {args.close_in_lead_in}")
    if args.after < 0:
        parser.error(f"--after must be >= 0 steps, got {args.after}")
    kind, block = policy.skill.rsplit("_", 1)
    effects, starts = skill_starts()[policy.skill]  # the skill's evaluation starts
    (effect,) = effects
    if args.close_in_lead_in and kind == "align":
        parser.error("--close-in-lead-in is for push_through skills: align needs no gate")
    lead_in = LeadIn(policy, effect, tuple(args.lead_in), args.execute_steps,
                     args.close_in_lead_in)
    order = [block] + [b for b in BLOCK_NAMES if b != block]
    skill_index = {"skill_index": {"dtype": "int64", "shape": [1], "names": list(SKILLS)}}
    write_demos(
        args.out, env_id="PACTS/PushBarrier-v0", name="push_barrier", task=TASK,
        episodes=args.episodes, seed=args.seed, camera=False,
        features=lambda u: demo_features(u, "observation.predicates", False, skill_index),
        episode=lambda env, s: demonstration(
            env, PushBarrierExpert(seed=s), seed=s, order=order,
            reset_options=starts(s),
            lead_in=lambda env, obs: lead_in(env, obs, s),
            until=effect,
            after=args.after,
        ),
        env_kwargs={"max_episode_steps": EPISODE_STEPS},
        attempts_per_episode=ATTEMPTS_PER_EPISODE,
    )
    print(f"corrections: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
