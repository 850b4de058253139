"""Can a policy imitate the PushBarrier expert? Three cheap gates, run before recording from it.

fresh: built anew at every step (a fresh instance, another seed, reset on the current scene),
  the expert aligns the block from `through` starts (coverage >= 0.95 two steps running within
  400 steps) and finishes the whole task from the default start (both aligned within 800
  steps); the same with one persistent instance beside it. Starts whose goal another block
  obstructs are skipped and listed.
spread: 16 copies with other seeds decide from the same state, at the frames of expert rollouts
  near the goal (the active block's coverage > 0.5 or its centre within 30 px of the goal's);
  per frame the median distance of the copies' actions to their mean, and their largest
  pairwise distance.
regressor: a small deterministic MLP on 2 frames of observation.state predicts the expert's
  action (as an offset from the agent), trained on the frames of some expert episodes from
  `through` starts and scored on the near-goal frames of held-out ones.

Each run replaces its expert's entry in the JSON and rewrites the Markdown report from it.

    .venv/bin/python -P scripts/gate_expert.py --expert feedback
    .venv/bin/python -P scripts/gate_expert.py --expert queued --through-starts 10 \
        --scenes 5 --spread-episodes 6 --train-episodes 60 --test-episodes 20
"""

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from sim_bridge.envs.push_barrier import through_start_options
from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES
from sim_bridge.experts.push_barrier import PushBarrierExpert, scene_order
from sim_bridge.experts.push_barrier_gates import action_spread, near_goal, other_blocks, rollout
from sim_bridge.experts.push_barrier_queued import QueuedPushBarrierExpert
from tqdm import tqdm

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

EXPERTS = {"feedback": PushBarrierExpert, "queued": QueuedPushBarrierExpert}
ALIGN_STEPS, TASK_STEPS = 400, 800
COPIES = 16
TARGETS = {"fresh": 0.95, "spread": 3.0, "regressor": 5.0}  # success rate; px; px
OUT = Path("docs/results/push_barrier_expert_gates")


def make_env():
    return gym.make("PACTS/PushBarrier-v0", max_episode_steps=10 * TASK_STEPS)


def through_episodes(first_seed: int, count: int):
    """(seed, block, reset options) of `count` alignment starts, the blocks alternating."""
    for k in range(count):
        seed, block = first_seed + k, BLOCK_NAMES[k % len(BLOCK_NAMES)]
        yield seed, block, through_start_options(block, seed)


def gate_fresh(expert_cls, args) -> dict:
    env = make_env()
    make = lambda seed: expert_cls(seed=seed)  # noqa: E731
    result = {"skipped": [], "align": {}, "task": {}}
    starts = [(seed, block) for block in BLOCK_NAMES
              for seed in range(args.through_seed, args.through_seed + args.through_starts)]
    for mode in ("fresh", "persistent"):
        runs = {b: [] for b in BLOCK_NAMES}
        for seed, block in tqdm(starts, desc=f"align, {mode}"):
            options = through_start_options(block, seed)
            env.reset(seed=seed, options=options)
            reason = env.unwrapped.goal_obstruction(block)
            if reason is not None:
                if mode == "fresh":
                    result["skipped"].append({"block": block, "seed": seed, "why": reason})
                continue
            run = rollout(env, make, seed=seed, max_steps=ALIGN_STEPS, options=options,
                          order=[block, *other_blocks(block)], until_aligned=block,
                          fresh=mode == "fresh")
            runs[block].append((seed, run.success, run.steps))
        result["align"][mode] = {b: summary(r) for b, r in runs.items()}
        task = []
        for seed in tqdm(range(args.scene_seed, args.scene_seed + args.scenes),
                         desc=f"task, {mode}"):
            run = rollout(env, make, seed=seed, max_steps=TASK_STEPS, order=scene_order(seed),
                          fresh=mode == "fresh")
            task.append((seed, run.success, run.steps))
        result["task"][mode] = summary(task)
    return result


def summary(runs: list[tuple[int, bool, int]]) -> dict:
    steps = [s for _, ok, s in runs if ok]
    return {"starts": len(runs), "successes": sum(ok for _, ok, _ in runs),
            "rate": sum(ok for _, ok, _ in runs) / max(len(runs), 1),
            "median_steps": float(np.median(steps)) if steps else None,
            "max_steps": max(steps) if steps else None,
            "failed_seeds": [seed for seed, ok, _ in runs if not ok]}


def gate_spread(expert_cls, args) -> dict:
    env = make_env()
    to_mean, pairwise = [], []

    def question(u, expert, obs):
        if not near_goal(u, expert.skill):  # the skill it named last step: the active block
            return
        actions = []
        for k in range(COPIES):
            copy = expert_cls(seed=len(to_mean) * COPIES + k + 1)
            copy.reset(env, order=expert.order)
            actions.append(copy.act(obs))
        median, largest = action_spread(np.array(actions))
        to_mean.append(median)
        pairwise.append(largest)

    episodes = list(through_episodes(args.spread_seed, args.spread_episodes))
    for seed, block, options in tqdm(episodes, desc="spread"):
        rollout(env, lambda s: expert_cls(seed=s), seed=seed, max_steps=ALIGN_STEPS,
                options=options, order=[block, *other_blocks(block)], until_aligned=block,
                on_step=question)
    return {"episodes": len(episodes), "frames": len(to_mean), "copies": COPIES,
            "median_to_mean_px": float(np.median(to_mean)),
            "mean_to_mean_px": float(np.mean(to_mean)),
            "median_max_pairwise_px": float(np.median(pairwise))}


def gate_regressor(expert_cls, args) -> dict:
    env = make_env()

    def episodes(first_seed, count, desc):
        runs = []
        for seed, block, options in tqdm(list(through_episodes(first_seed, count)), desc=desc):
            run = rollout(env, lambda s: expert_cls(seed=s), seed=seed, max_steps=ALIGN_STEPS,
                          options=options, order=[block, *other_blocks(block)],
                          until_aligned=block)
            if run.success:  # only demonstrations are recorded
                runs.append(run)
        return runs

    train = episodes(args.train_seed, args.train_episodes, "regressor data, train")
    test = episodes(args.test_seed, args.test_episodes, "regressor data, held out")
    x_train, y_train, _ = two_frames(train)
    x_test, y_test, near = two_frames(test)
    model = fit_mlp(x_train, y_train, args.regressor_steps)
    with torch.no_grad():
        predicted = model(torch.from_numpy(x_test)).numpy()
    error = np.linalg.norm(predicted - y_test, axis=1)
    with torch.no_grad():
        train_error = np.linalg.norm(model(torch.from_numpy(x_train)).numpy() - y_train, axis=1)
    return {"train_episodes": len(train), "test_episodes": len(test),
            "train_frames": len(x_train), "test_near_goal_frames": int(near.sum()),
            "held_out_near_goal_mean_px": float(error[near].mean()),
            "held_out_near_goal_median_px": float(np.median(error[near])),
            "held_out_all_mean_px": float(error.mean()),
            "train_mean_px": float(train_error.mean())}


def two_frames(runs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inputs [state t-1, state t] (the first frame doubled), targets action t - agent t."""
    xs, ys, near = [], [], []
    for run in runs:
        previous = np.vstack([run.states[:1], run.states[:-1]])
        xs.append(np.hstack([previous, run.states]))
        ys.append(run.actions - run.states[:, :2])
        near.append(run.near_goal)
    return (np.vstack(xs).astype(np.float32), np.vstack(ys).astype(np.float32),
            np.concatenate(near))


class Regressor(torch.nn.Module):
    """An MLP with the inputs and outputs standardised on the training set."""

    def __init__(self, x: np.ndarray, y: np.ndarray, width: int = 256):
        super().__init__()
        for name, value in (("x_mean", x.mean(0)), ("x_std", x.std(0) + 1e-6),
                            ("y_mean", y.mean(0)), ("y_std", y.std(0) + 1e-6)):
            self.register_buffer(name, torch.from_numpy(value))
        self.net = torch.nn.Sequential(
            torch.nn.Linear(x.shape[1], width), torch.nn.SiLU(),
            torch.nn.Linear(width, width), torch.nn.SiLU(),
            torch.nn.Linear(width, width), torch.nn.SiLU(),
            torch.nn.Linear(width, y.shape[1]))

    def forward(self, x):
        return self.net((x - self.x_mean) / self.x_std) * self.y_std + self.y_mean


def fit_mlp(x: np.ndarray, y: np.ndarray, steps: int, width: int = 256) -> Regressor:
    torch.manual_seed(0)
    model = Regressor(x, y, width)
    optimiser = torch.optim.AdamW(model.parameters(), lr=1e-3, weight_decay=1e-4)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, steps)
    x_t, y_t = torch.from_numpy(x), torch.from_numpy(y)
    generator = torch.Generator().manual_seed(0)
    for _ in tqdm(range(steps), desc="regressor fit"):
        batch = torch.randint(len(x_t), (256,), generator=generator)
        loss = torch.nn.functional.smooth_l1_loss(model(x_t[batch]), y_t[batch])
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        schedule.step()
    return model.eval()


GATES = {"fresh": gate_fresh, "spread": gate_spread, "regressor": gate_regressor}


def write_report(results: dict, out: Path) -> None:
    lines = ["# PushBarrier expert: imitability gates", "",
             "Produced by (one run per expert, each replacing that expert's entry):", ""]
    lines += [f"    {entry['command']}" for entry in results.values()]
    lines += ["", f"Targets: built anew at every step >= {TARGETS['fresh']:.0%} for each of "
              f"align T, align L and the whole task; spread <= {TARGETS['spread']:g} px "
              f"(median over frames of the median distance to the copies' mean); regressor "
              f"<= {TARGETS['regressor']:g} px (mean error on held-out near-goal frames).", ""]
    for name, entry in results.items():
        lines += [f"## {name} expert ({EXPERTS[name].__module__}.{EXPERTS[name].__name__})", "",
                  f"{entry['seconds']:.0f} s on {entry['machine']}.", ""]
        fresh = entry.get("fresh")
        if fresh:
            lines += ["| run | built anew at every step | one persistent instance |",
                      "|---|---|---|"]
            rows = [(f"align {b.upper()}, `through` starts, {ALIGN_STEPS} steps",
                     fresh["align"]["fresh"][b], fresh["align"]["persistent"][b])
                    for b in BLOCK_NAMES]
            rows.append((f"whole task, default start, {TASK_STEPS} steps",
                         fresh["task"]["fresh"], fresh["task"]["persistent"]))
            lines += [f"| {label} | {cell(a)} | {cell(b)} |" for label, a, b in rows]
            skipped = fresh["skipped"]
            lines += ["", "Skipped starts: " + ("; ".join(
                f"{s['block']} seed {s['seed']} ({s['why']})" for s in skipped) or "none"), ""]
        spread = entry.get("spread")
        if spread:
            lines += [f"Spread of {spread['copies']} copies over {spread['frames']} near-goal "
                      f"frames of {spread['episodes']} episodes: median distance to their mean "
                      f"{spread['median_to_mean_px']:.2f} px (median over frames; mean "
                      f"{spread['mean_to_mean_px']:.2f}), largest pairwise distance "
                      f"{spread['median_max_pairwise_px']:.2f} px (median over frames).", ""]
        reg = entry.get("regressor")
        if reg:
            lines += [f"Regressor on 2 frames, {reg['train_episodes']} training episodes "
                      f"({reg['train_frames']} frames), {reg['test_episodes']} held-out "
                      f"({reg['test_near_goal_frames']} near-goal frames): held-out near-goal "
                      f"error mean {reg['held_out_near_goal_mean_px']:.2f} px, median "
                      f"{reg['held_out_near_goal_median_px']:.2f} px; all held-out frames "
                      f"{reg['held_out_all_mean_px']:.2f} px; training frames "
                      f"{reg['train_mean_px']:.2f} px (means).", ""]
    out.with_suffix(".md").write_text("\n".join(lines))


def cell(row: dict) -> str:
    text = f"{row['successes']}/{row['starts']} ({row['rate']:.0%})"
    if row["median_steps"] is not None:
        text += f", median {row['median_steps']:.0f} steps, max {row['max_steps']}"
    if row["failed_seeds"]:
        text += f"; failed seeds {row['failed_seeds']}"
    return text


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--expert", choices=sorted(EXPERTS), default="feedback")
    parser.add_argument("--gates", nargs="+", choices=sorted(GATES), default=list(GATES))
    parser.add_argument("--through-seed", type=int, default=20_000)
    parser.add_argument("--through-starts", type=int, default=40, help="per block")
    parser.add_argument("--scene-seed", type=int, default=20_000)
    parser.add_argument("--scenes", type=int, default=40)
    parser.add_argument("--spread-seed", type=int, default=21_000)
    parser.add_argument("--spread-episodes", type=int, default=10)
    parser.add_argument("--train-seed", type=int, default=22_000)
    parser.add_argument("--train-episodes", type=int, default=600)
    parser.add_argument("--test-seed", type=int, default=23_000)
    parser.add_argument("--test-episodes", type=int, default=40)
    parser.add_argument("--regressor-steps", type=int, default=40_000)
    parser.add_argument("--out", type=Path, default=OUT, help="report path without suffix")
    args = parser.parse_args()
    torch.set_num_threads(1)
    path = args.out.with_suffix(".json")
    results = json.loads(path.read_text()) if path.exists() else {}
    start = time.perf_counter()
    entry = {"command": shlex.join([".venv/bin/python", "-P", *sys.argv]),
             "machine": "the shared 2-core CPU machine"}
    for gate in args.gates:
        entry[gate] = GATES[gate](EXPERTS[args.expert], args)
    entry["seconds"] = time.perf_counter() - start
    results[args.expert] = entry
    args.out.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2) + "\n")
    write_report(results, args.out)
    print(args.out.with_suffix(".md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
