"""robosuite bridge speed: one 20 Hz control step of the PACTS envs, against robosuite itself.

Rows, measured in the same run on the same expert actions (seed 0), best of --repeats:
- physics: mujoco.mj_step for the step's 25 substeps, torques held (what no controller avoids);
- robosuite: robosuite's own env.step on the same 7-d OSC_POSE commands (the baseline);
- PACTS env, state: our gymnasium step (5-d action -> OSC command, state and oracle);
- PACTS env, camera: the same with the 84 x 84 agentview frame rendered every step.
Run: .venv/bin/python -P benchmarks/bench_robosuite.py [--repeats N] [--steps N]
writes docs/results/robosuite_bench.md.
"""

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402
from sim_bridge.envs.robosuite_tasks import gripper_rotation  # noqa: E402
from sim_bridge.experts.robosuite_tasks import RobosuiteExpert  # noqa: E402

import sim_bridge  # noqa: E402, F401  (registers the gymnasium ids)

TASKS = {"Stack": "PACTS/RobosuiteStack-v0", "PickPlace": "PACTS/RobosuitePickPlace-v0"}


def expert_actions(env_id: str, steps: int) -> np.ndarray:
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    expert = RobosuiteExpert(seed=0)
    expert.reset(env)
    actions = []
    while not expert.done and len(actions) < steps:
        actions.append(expert.act(obs))
        obs, *_ = env.step(actions[-1])
    env.close()
    return np.array(actions)


def robosuite_commands(actions: np.ndarray) -> np.ndarray:
    """The 7-d commands the PACTS env sends robosuite for these actions."""
    return np.array([np.concatenate([a[:3], Rotation.from_matrix(gripper_rotation(a[3]))
                                     .as_rotvec(), [2.0 * a[4] - 1.0]]) for a in actions])


def best_ms_per_step(runs: dict, steps: int, repeats: int) -> dict[str, float]:
    """Best of `repeats` for each row (env.reset untimed), interleaved so that load on the
    shared machine hits all rows alike."""
    best = dict.fromkeys(runs, np.inf)
    for _ in range(repeats):
        for label, (reset, run) in runs.items():
            reset()
            start = time.perf_counter()
            run()
            best[label] = min(best[label], time.perf_counter() - start)
    return {label: seconds / steps * 1e3 for label, seconds in best.items()}


def bench_task(env_id: str, steps: int, repeats: int) -> dict[str, float]:
    actions = expert_actions(env_id, steps)
    commands = robosuite_commands(actions)
    env = gym.make(env_id).unwrapped
    camera_env = gym.make(env_id, obs_type="pixels_state").unwrapped
    suite = env.suite
    substeps = int(suite.control_timestep / suite.model_timestep)

    def physics():
        model, data = suite.sim.model._model, suite.sim.data._data
        for _ in actions:
            mujoco.mj_step(model, data, nstep=substeps)

    def robosuite_steps():
        for c in commands:
            suite.step(c)

    def pacts_steps(e):
        def run():
            for a in actions:
                e.step(a)
        return run

    def reset(e):
        return lambda: e.reset(seed=0)

    rows = best_ms_per_step({"physics": (reset(env), physics),
                             "robosuite": (reset(env), robosuite_steps),
                             "PACTS env, state": (reset(env), pacts_steps(env)),
                             "PACTS env, camera 84 x 84": (reset(camera_env),
                                                           pacts_steps(camera_env))},
                            len(actions), repeats)
    env.close()
    camera_env.close()
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats of each row")
    parser.add_argument("--steps", type=int, default=200, help="control steps per repeat")
    parser.add_argument("--out", type=Path, default=Path("docs/results/robosuite_bench.md"))
    args = parser.parse_args()
    lines = ["# robosuite bridge: time per 20 Hz control step",
             "", f"`.venv/bin/python -P benchmarks/bench_robosuite.py --repeats {args.repeats} "
             f"--steps {args.steps}`: the scripted expert's first {args.steps} actions (seed 0), "
             f"best of {args.repeats}, one thread, CPU rendering (EGL, Mesa).", "",
             "| task | row | ms per step | ratio to robosuite |", "|---|---|---|---|"]
    for task, env_id in TASKS.items():
        rows = bench_task(env_id, args.steps, args.repeats)
        for label, ms in rows.items():
            lines.append(f"| {task} | {label} | {ms:.1f} | {ms / rows['robosuite']:.2f} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
