"""Joint-sample latency at batch 1 on 2 threads, and training throughput, against the
Diffusion Policy default (UNet [256, 512, 1024], DDPM 100 steps) measured in the same run.

    .venv/bin/python benchmarks/bench_sampling.py [--repeats 30] [--steps 8 16] [--json out.json]

--steps: the sampler step counts to time (the cube-packing skills ship with 16, PushBarrier's
with 8). Training throughput does not depend on them and is measured once per backbone and
objective.
"""

import argparse
import json
import statistics
import time

import numpy as np
import torch
from pacts_core.data.normalize import MinMaxNormalizer
from pacts_core.inference import SkillPolicy
from pacts_core.models.configs import (
    CFMConfig,
    DDPMConfig,
    MlpConfig,
    ObservationConfig,
    PactsConfig,
    TransformerConfig,
    UnetConfig,
)
from pacts_core.models.policies import make_policy

STATE_DIM, ACTION_DIM, PREDICATES = 24, 4, tuple(f"(p{i})" for i in range(9))  # cube packing


def skill_policy(backbone, objective, compile_mode):
    config = PactsConfig(
        horizon=16,
        action_dim=ACTION_DIM,
        predicate_names=PREDICATES,
        observation=ObservationConfig(state_dim=STATE_DIM),
        backbone=backbone,
        objective=objective,
    )
    unit = MinMaxNormalizer(-np.ones(STATE_DIM), np.ones(STATE_DIM))
    action = MinMaxNormalizer(-np.ones(ACTION_DIM), np.ones(ACTION_DIM))
    names = {"skill": "bench", "state_names": [f"s{i}" for i in range(STATE_DIM)]}
    policy = SkillPolicy(make_policy(config), unit, action, names)
    if compile_mode:
        policy.compile(compile_mode)
    return policy, config


def latency_ms(policy, repeats):
    obs = np.zeros((2, STATE_DIM), np.float32)
    for _ in range(3):
        policy.sample(obs)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        policy.sample(obs)
        times.append((time.perf_counter() - start) * 1000)
    return statistics.median(times)


def train_throughput(config, batch_size=256, steps=5):
    policy = make_policy(config)
    optimizer = torch.optim.AdamW(policy.parameters(), lr=1e-4)
    batch = {
        "state": torch.randn(batch_size, 2, STATE_DIM),
        "action": torch.rand(batch_size, 16, ACTION_DIM) * 2 - 1,
        "predicates": torch.randint(0, 2, (batch_size, 16, len(PREDICATES))).float(),
    }
    policy.compute_loss(batch)[0].backward()
    start = time.perf_counter()
    for _ in range(steps):
        loss, _ = policy.compute_loss(batch)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return batch_size * steps / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--steps", type=int, nargs="+",
                        default=[PactsConfig().objective.num_inference_steps, 16])
    parser.add_argument("--json")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    args.steps = list(dict.fromkeys(args.steps))  # each step count once
    deploy = {"unet": UnetConfig(), "transformer": TransformerConfig(), "mlp": MlpConfig()}
    rows = []
    baseline_policy, baseline_config = skill_policy(
        UnetConfig(down_dims=(256, 512, 1024), diffusion_step_embed_dim=256),
        DDPMConfig(num_train_steps=100, num_inference_steps=100, sampler="ddpm"),
        None,
    )
    baseline = latency_ms(baseline_policy, max(3, args.repeats // 10))
    rows.append(
        (
            "Diffusion Policy default: UNet [256,512,1024], DDPM 100 (eager)",
            baseline,
            train_throughput(baseline_config, steps=2),
        )
    )
    for name, backbone in deploy.items():
        for steps in args.steps:
            for objective in (
                DDPMConfig(num_inference_steps=steps),
                CFMConfig(num_inference_steps=steps),
            ):
                for compile_mode in (None, "trace"):
                    policy, config = skill_policy(backbone, objective, compile_mode)
                    mode = compile_mode or "eager"
                    label = f"PACTS {name}, {objective.kind} {steps} steps ({mode})"
                    first = compile_mode is None and steps == args.steps[0]
                    rows.append(
                        (
                            label,
                            latency_ms(policy, args.repeats),
                            train_throughput(config) if first else float("nan"),
                        )
                    )
    print(f"{'config':<70} {'median ms':>10} {'speed-up':>9} {'train samples/s':>16}")
    for label, ms, throughput in rows:
        print(f"{label:<70} {ms:>10.1f} {baseline / ms:>8.0f}x {throughput:>16.0f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(
                [
                    {
                        "config": r[0],
                        "median_ms": r[1],
                        "speedup": baseline / r[1],
                        "train_samples_per_s": r[2],
                    }
                    for r in rows
                ],
                f,
                indent=2,
            )


if __name__ == "__main__":
    main()
