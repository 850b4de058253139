"""PushBarrier speed: env step (state and pixel observations), renders and expert throughput,
against bare pymunk physics.

The baseline, measured in the same run on the same episode, is what no env can avoid: pymunk's
`space.step` 10 times per control step (10 Hz control of 100 Hz physics), with the agent moved
along the path it takes in the env (its velocity set once per control step).
Run: .venv/bin/python benchmarks/bench_push_barrier.py [--repeats N]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # step_timing, also under python -P

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from sim_bridge.envs.push_barrier import PushBarrierEnv  # noqa: E402
from sim_bridge.envs.push_barrier_render import render_world  # noqa: E402
from sim_bridge.experts.push_barrier import PushBarrierExpert  # noqa: E402
from step_timing import EXPERT_ROW, best_ms_per_step, parse_repeats, print_rows  # noqa: E402

import sim_bridge  # noqa: E402, F401  (registers the gymnasium ids)

BASELINE = "bare space.step x 10 (baseline)"


def expert_actions(seed: int) -> np.ndarray:
    env = gym.make("PACTS/PushBarrier-v0")
    obs, _ = env.reset(seed=seed)
    expert = PushBarrierExpert(seed=seed)
    expert.reset(env)
    actions = []
    while True:
        action = expert.act(obs)
        actions.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()
    return np.array(actions)


def main() -> None:
    repeats = parse_repeats(__doc__.splitlines()[0])

    actions = expert_actions(seed=0)
    n = len(actions)
    env = PushBarrierEnv()
    lay = env.layout

    # The agent's path in the env, one position per control step, for the bare replay.
    env.reset(seed=0)
    path = [env.world.agent_position]
    for a in actions:
        env.step(a)
        path.append(env.world.agent_position)
    velocities = np.diff(np.array(path), axis=0) / (lay.dt * lay.substeps)

    def bare_physics():  # the same agent path, as one velocity per control step
        env.reset(seed=0)
        space, agent = env.world.space, env.world.agent
        env.world.open_barrier()  # the expert's episode opens it within its first steps
        for v in velocities:
            agent.velocity = (float(v[0]), float(v[1]))
            for _ in range(lay.substeps):
                space.step(lay.dt)

    def world_steps():
        env.reset(seed=0)
        for a in actions:
            env.world.step(a)

    def env_steps():
        env.reset(seed=0)
        for a in actions:
            env.step(a)

    pixel_env = PushBarrierEnv(obs_type="pixels_state")

    def pixel_steps():
        pixel_env.reset(seed=0)
        for a in actions:
            pixel_env.step(a)

    def renders(size):
        return lambda: [render_world(env.world, size) for _ in range(n)]

    def expert_episode():  # the same episode as `actions`: same env seed and expert seed
        obs, _ = env.reset(seed=0)
        expert = PushBarrierExpert(seed=0)
        expert.reset(env)
        for _ in range(n):
            obs, *_ = env.step(expert.act(obs))

    rows = best_ms_per_step(
        {
            BASELINE: bare_physics,
            "world.step (PD agent, button)": world_steps,
            "env.step, state obs": env_steps,
            "env.step, pixels_state obs": pixel_steps,
            "render 96 x 96": renders(96),
            "render 512 x 512 (videos)": renders(512),
            EXPERT_ROW: expert_episode,
        },
        n,
        repeats,
    )
    print(f"{n} control steps of an expert episode; best of {repeats}")
    print_rows(rows, baseline=BASELINE)


if __name__ == "__main__":
    main()
