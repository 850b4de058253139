"""Cost of the coherence branches in a PushBarrier rollout, against a rollout without them.

A scripted policy (random targets, constant beliefs: no model, so only env and branching
cost) runs one 400-step episode per mode, in this process:
    none    branch once per episode only (coherence_every larger than the decision count)
    copy    deep-copy the env at every decision point, run the 16-step chunk in the copy
    replay  re-simulate from the seed at every decision point, then run the chunk
Prints seconds per episode and the ratio to `none`.

    .venv/bin/python benchmarks/bench_push_barrier_eval.py
"""

import time

import numpy as np
import sim_bridge.envs  # noqa: F401  (registers the ids)
from pacts_core.evaluation.config import EnvSpec, EvalConfig
from pacts_core.evaluation.rollout import rollout

STEPS = 400
HORIZON = 16


class RandomTargets:
    n_obs_steps = 2
    predicate_names = ["(barrier_open)", "(through t)", "(through l)", "(aligned t)",
                       "(aligned l)"]

    def __init__(self):
        self.rng = np.random.default_rng(0)

    def sample(self, state, seed=None):
        actions = self.rng.uniform(60, 240, (HORIZON, 2)).astype(np.float32)
        return actions, np.full((HORIZON, 5), 0.5)


def seconds(branch: str, every: int, repeats: int = 2) -> float:
    env = EnvSpec(env_id="PACTS/PushBarrier-v0", max_steps=STEPS)
    config = EvalConfig(branch=branch, coherence_every=every)
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        rollout(RandomTargets(), env, config, seed=0)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    base = seconds("copy", every=10_000)
    print(f"{'mode':8s} {'s/episode':>10s} {'x none':>8s}   ({STEPS} steps, H = {HORIZON})")
    print(f"{'none':8s} {base:10.3f} {1.0:8.2f}")
    for branch in ("copy", "replay"):
        s = seconds(branch, every=1)
        print(f"{branch:8s} {s:10.3f} {s / base:8.2f}")


if __name__ == "__main__":
    main()
