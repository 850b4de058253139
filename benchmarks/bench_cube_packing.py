"""CubePacking speed: env step, 96 x 96 render and expert throughput, against bare physics.

The baseline, measured in the same run on the same actions, is what the env cannot avoid: the
mocap target and finger controls set, then mujoco.mj_step(nstep=25) (one 20 Hz control step).
Run: .venv/bin/python benchmarks/bench_cube_packing.py [--repeats N]
"""

import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent))  # step_timing, also under python -P

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from sim_bridge.envs import cube_packing_scene as scene  # noqa: E402
from sim_bridge.envs.cube_packing import CubePackingEnv  # noqa: E402
from sim_bridge.experts.cube_packing import CubePackingExpert  # noqa: E402
from step_timing import EXPERT_ROW, best_ms_per_step, parse_repeats, print_rows  # noqa: E402

BASELINE = "bare mj_step x 25 (baseline)"


def expert_actions(seed: int) -> np.ndarray:
    env = gym.make("PACTS/CubePacking-v0")
    obs, _ = env.reset(seed=seed)
    expert = CubePackingExpert(seed=seed)
    expert.reset(env)
    actions = []
    while not expert.done:
        action = expert.act(obs)
        actions.append(action)
        obs, *_ = env.step(action)
    env.close()
    return np.array(actions)


def main() -> None:
    repeats = parse_repeats(__doc__.splitlines()[0])

    actions = expert_actions(seed=0)
    n = len(actions)

    env = CubePackingEnv()
    model, data = env.model, env.data

    def bare_physics():
        env.reset(seed=0)
        for a in actions:
            data.mocap_pos[env._mocap] = a[:3]
            data.ctrl[:] = scene.FINGER_OPEN * (1.0 - a[3])
            mujoco.mj_step(model, data, nstep=scene.SUBSTEPS)

    def env_steps():
        env.reset(seed=0)
        for a in actions:
            env.step(a)

    pixel_env = CubePackingEnv(obs_type="pixels_state")

    def pixel_steps():
        pixel_env.reset(seed=0)
        for a in actions:
            pixel_env.step(a)

    def renders(size):
        return lambda: [env._render(*size) for _ in range(n)]

    def expert_episode():  # the same episode as `actions`: same env seed and expert seed
        obs, _ = env.reset(seed=0)
        expert = CubePackingExpert(seed=0)
        expert.reset(env)
        while True:
            action = expert.act(obs)
            if expert.done:
                break
            obs, *_ = env.step(action)

    env.reset(seed=0)
    renders((96, 96))()  # create the GL contexts before timing
    rows = best_ms_per_step(
        {
            BASELINE: bare_physics,
            "env.step, state obs": env_steps,
            "env.step, pixels_state obs": pixel_steps,
            "render 96 x 96": renders((96, 96)),
            "render 240 x 320 (videos)": renders((240, 320)),
            EXPERT_ROW: expert_episode,
        },
        n,
        repeats,
    )
    gl = os.environ["MUJOCO_GL"]
    print(f"{n} control steps of an expert episode; best of {repeats}; MUJOCO_GL={gl}")
    print_rows(rows, baseline=BASELINE)
    env.close()
    pixel_env.close()


if __name__ == "__main__":
    main()
