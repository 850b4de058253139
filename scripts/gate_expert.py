"""Can a policy imitate the PushBarrier expert? Three cheap gates, run before recording from it.

fresh: built anew at every step (a fresh instance, another seed, reset on the current scene),
  the expert aligns the block from `through` starts (coverage >= 0.95 two steps running within
  400 steps) and finishes the whole task from the default start (both aligned within 800
  steps); the same with one persistent instance beside it. Starts whose goal another block
  obstructs are skipped and listed.
spread: 16 copies with other seeds act from the same state, each for 8 steps in its own copy of
  the scene, at the frames of expert rollouts near the goal (the active block's coverage > 0.5
  or its centre within 30 px of the goal's); per frame the median over copies of their mean
  distance to the copies' mean action (over the 8 steps, and for the first action alone).
regressor: a small deterministic MLP on 2 frames of observation.state predicts the expert's
  next action (as an offset from the agent; also its next 8 actions, as a chunked policy
  does), trained on the frames of expert episodes from `through` starts and scored on the
  near-goal frames of held-out ones.
closed_loop: per block, that regressor (next action, on 1 frame and on 2, of the width and fit
  steps asked for) is run in closed loop from held-out `through` starts, deciding every step, as
  a learned skill would be; reported: aligned, best coverage, and the episodes that end stalled
  (the agent moved < 1 px in its last STALL_STEPS steps: the regressor sits where it averages
  two of the expert's choices to 0).

Each run replaces the entries of the gates it ran for its expert in the JSON (closed_loop: the
rows of the same block, frames, width and fit steps, so runs of other sizes stay beside them),
and rewrites the Markdown report from it.

    .venv/bin/python -P scripts/gate_expert.py --expert feedback
    .venv/bin/python -P scripts/gate_expert.py --expert queued --through-starts 10 \
        --scenes 5 --spread-episodes 6 --train-episodes 200
    .venv/bin/python -P scripts/gate_expert.py --gates closed_loop --closed-loop-frames 1 \
        --regressor-width 512 --regressor-steps 60000 --closed-loop-starts 40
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
from sim_bridge.envs.push_barrier import PushBarrierEnv, through_start_options
from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES
from sim_bridge.experts.push_barrier import PushBarrierExpert, scene_order
from sim_bridge.experts.push_barrier_gates import (
    HOLD_STEPS,
    action_spread,
    chunk_from,
    near_goal,
    other_blocks,
    rollout,
)
from sim_bridge.experts.push_barrier_queued import QueuedPushBarrierExpert
from tqdm import tqdm

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

EXPERTS = {"feedback": PushBarrierExpert, "queued": QueuedPushBarrierExpert}
ALIGN_STEPS, TASK_STEPS = 400, 800
COPIES = 16
CHUNK = 8  # actions a chunked policy executes per sample (Diffusion Policy's n_action_steps)
TARGETS = {"fresh": 0.95, "spread": 3.0, "regressor": 5.0}  # success rate; px; px
STALL_STEPS = 50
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
    env, scratch = make_env(), PushBarrierEnv()
    chunk, first = [], []

    def question(u, expert, obs):
        if not near_goal(u, expert.skill):  # the skill it named last step: the active block
            return
        state = u.world.snapshot()
        chunks = np.array([
            chunk_from(scratch, state, expert_cls(seed=len(chunk) * COPIES + k + 1),
                       expert.order, CHUNK) for k in range(COPIES)])
        chunk.append(action_spread(chunks))
        first.append(action_spread(chunks[:, :1]))

    episodes = list(through_episodes(args.spread_seed, args.spread_episodes))
    for seed, block, options in tqdm(episodes, desc="spread"):
        rollout(env, lambda s: expert_cls(seed=s), seed=seed, max_steps=ALIGN_STEPS,
                options=options, order=[block, *other_blocks(block)], until_aligned=block,
                on_step=question)
    chunk, first = np.array(chunk), np.array(first)
    return {"episodes": len(episodes), "frames": len(chunk), "copies": COPIES, "chunk": CHUNK,
            "median_to_mean_px": float(np.median(chunk[:, 0])),
            "mean_to_mean_px": float(np.mean(chunk[:, 0])),
            "median_max_pairwise_px": float(np.median(chunk[:, 1])),
            "first_action_median_to_mean_px": float(np.median(first[:, 0])),
            "first_action_mean_to_mean_px": float(np.mean(first[:, 0]))}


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
    result = {"train_attempts": args.train_episodes, "test_attempts": args.test_episodes,
              "train_episodes": len(train), "test_episodes": len(test)}
    for horizon, suffix in ((1, ""), (CHUNK, f"_next_{CHUNK}")):
        x_train, y_train, _ = two_frames(train, horizon)
        x_test, y_test, near = two_frames(test, horizon)
        model = fit_mlp(x_train, y_train, args.regressor_steps)
        with torch.no_grad():
            error = step_errors(model(torch.from_numpy(x_test)).numpy(), y_test)
            train_error = step_errors(model(torch.from_numpy(x_train)).numpy(), y_train)
        result |= {"train_frames": len(x_train), "test_near_goal_frames": int(near.sum()),
                   f"held_out_near_goal_mean_px{suffix}": float(error[near].mean()),
                   f"held_out_near_goal_median_px{suffix}": float(np.median(error[near])),
                   f"held_out_all_mean_px{suffix}": float(error.mean()),
                   f"train_mean_px{suffix}": float(train_error.mean())}
    return result


def gate_closed_loop(expert_cls, args) -> dict:
    env = make_env()
    result = {}
    for block in BLOCK_NAMES:
        order = [block, *other_blocks(block)]
        train = []
        for k in tqdm(range(args.train_episodes // 2), desc=f"closed loop {block}, data"):
            seed = args.train_seed + k
            run = rollout(env, lambda s: expert_cls(seed=s), seed=seed, max_steps=ALIGN_STEPS,
                          options=through_start_options(block, seed), order=order,
                          until_aligned=block)
            if run.success:
                train.append(run)
        x, y, _ = two_frames(train, 1)
        for frames in args.closed_loop_frames:
            start = time.perf_counter()
            inputs = x if frames == 2 else np.ascontiguousarray(x[:, x.shape[1] // 2:])
            model = fit_mlp(inputs, y, args.regressor_steps, args.regressor_width)
            runs = [closed_loop(env, model, block, seed, frames) for seed in
                    range(args.test_seed, args.test_seed + args.closed_loop_starts)]
            key = f"{block}_{frames}_frames_w{args.regressor_width}_s{args.regressor_steps}"
            result[key] = {
                "block": block, "frames": frames, "width": args.regressor_width,
                "fit_steps": args.regressor_steps, "seconds": time.perf_counter() - start,
                "train_episodes": len(train), "starts": len(runs),
                "aligned": sum(r["aligned"] for r in runs),
                "stalled": sum(r["stalled"] for r in runs),
                "best_coverage_median": float(np.median([r["best"] for r in runs])),
                "best_coverage_mean": float(np.mean([r["best"] for r in runs]))}
    return result


def closed_loop(env, model, block: str, seed: int, frames: int) -> dict:
    """The regressor deciding every step from a `through` start, at most ALIGN_STEPS steps."""
    obs, _ = env.reset(seed=seed, options=through_start_options(block, seed))
    u, previous, held, best, agent = env.unwrapped, obs, 0, 0.0, []
    for _ in range(ALIGN_STEPS):
        x = np.hstack([previous, obs]) if frames == 2 else obs
        with torch.no_grad():
            offset = model(torch.from_numpy(x[None].astype(np.float32))).numpy()[0]
        previous = obs
        obs, *_ = env.step((obs[:2] + offset).astype(np.float32))
        agent.append(obs[:2])
        coverage = u.world.coverage(block)
        best, held = max(best, coverage), held + 1 if coverage >= u.layout.success_coverage else 0
        if held >= HOLD_STEPS:
            break
    recent = np.array(agent[-STALL_STEPS:])
    stalled = held < HOLD_STEPS and np.linalg.norm(recent - recent[-1], axis=1).max() < 1.0
    return {"aligned": held >= HOLD_STEPS, "best": best, "stalled": bool(stalled)}


def merge_rows(previous: dict | None, rows: dict, command: str) -> dict:
    """The closed_loop entry: `rows` (each marked with `command`) replace the previous rows of
    the same key (block, frames, width, fit steps); rows of other sizes stay."""
    kept = (previous or {}).get("rows", {})
    return {"rows": kept | {key: row | {"command": command} for key, row in rows.items()}}


def step_errors(predicted: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Per frame, the mean over the predicted steps of the distance in px."""
    diff = (predicted - target).reshape(len(target), -1, 2)
    return np.linalg.norm(diff, axis=-1).mean(axis=1)


def two_frames(runs, horizon: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inputs [state t-1, state t] (the first frame doubled); targets actions t .. t+horizon-1
    (the last repeated past the end) less agent t, flattened."""
    xs, ys, near = [], [], []
    for run in runs:
        previous = np.vstack([run.states[:1], run.states[:-1]])
        xs.append(np.hstack([previous, run.states]))
        later = np.minimum(np.arange(len(run.actions))[:, None] + np.arange(horizon),
                           len(run.actions) - 1)
        ys.append((run.actions[later] - run.states[:, None, :2]).reshape(len(later), -1))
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


GATES = {"fresh": gate_fresh, "spread": gate_spread, "regressor": gate_regressor,
         "closed_loop": gate_closed_loop}


def write_report(results: dict, out: Path) -> None:
    commands = dict.fromkeys(command for entry in results.values() for g in entry.values()
                             for command in ([r["command"] for r in g["rows"].values()]
                                             if "rows" in g else [g["command"]]))
    lines = ["# PushBarrier expert: imitability gates", "",
             "Produced by (each run replaces the gates it ran for its expert):", ""]
    lines += [f"    {command}" for command in commands]
    lines += ["", f"Targets: built anew at every step >= {TARGETS['fresh']:.0%} for each of "
              f"align T, align L and the whole task; spread <= {TARGETS['spread']:g} px "
              f"(median over frames of the median over copies of their mean distance to the "
              f"copies' mean action over {CHUNK} steps); regressor <= "
              f"{TARGETS['regressor']:g} px (mean error of the next action on held-out "
              f"near-goal frames). Times are on the shared 2-core CPU machine.", ""]
    for name, entry in results.items():
        lines += [f"## {name} expert ({EXPERTS[name].__module__}.{EXPERTS[name].__name__})", ""]
        fresh = entry.get("fresh")
        if fresh:
            lines += [f"Built anew at every step ({fresh['seconds']:.0f} s):", "",
                      "| run | built anew at every step | one persistent instance |",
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
            lines += [f"Spread ({spread['seconds']:.0f} s) of {spread['copies']} copies, each "
                      f"acting {spread['chunk']} steps in its own copy of the scene, over "
                      f"{spread['frames']} near-goal frames of {spread['episodes']} episodes: "
                      f"median {spread['median_to_mean_px']:.2f} px (mean "
                      f"{spread['mean_to_mean_px']:.2f}) from the copies' mean, largest "
                      f"pairwise {spread['median_max_pairwise_px']:.2f} px (median over "
                      f"frames); the first action alone: median "
                      f"{spread['first_action_median_to_mean_px']:.2f} px (mean "
                      f"{spread['first_action_mean_to_mean_px']:.2f}).", ""]
        reg = entry.get("regressor")
        if reg:
            lines += [f"Regressor on 2 frames ({reg['seconds']:.0f} s), "
                      f"{reg['train_episodes']} training episodes of {reg['train_attempts']} "
                      f"attempted (the others did not align within {ALIGN_STEPS} steps; "
                      f"{reg['train_frames']} frames), {reg['test_episodes']} held out of "
                      f"{reg['test_attempts']} ({reg['test_near_goal_frames']} near-goal "
                      "frames), errors in px:", "",
                      "| predicting | held-out near goal, mean | median | all held-out frames "
                      "| training frames |", "|---|---|---|---|---|"]
            for label, suffix in (("the next action", ""),
                                  (f"the next {CHUNK} actions (mean per step)",
                                   f"_next_{CHUNK}")):
                lines.append(
                    f"| {label} | {reg['held_out_near_goal_mean_px' + suffix]:.2f} | "
                    f"{reg['held_out_near_goal_median_px' + suffix]:.2f} | "
                    f"{reg['held_out_all_mean_px' + suffix]:.2f} | "
                    f"{reg['train_mean_px' + suffix]:.2f} |")
            lines.append("")
        loop = entry.get("closed_loop")
        if loop:
            lines += ["The next-action regressor in closed loop (not a "
                      "target of the issue, a check of what the gates above predict), from "
                      f"held-out `through` starts, deciding every step, {ALIGN_STEPS} steps:", "",
                      "| block, input | MLP width | fit steps | trained on | aligned | stalled "
                      "| best coverage, median | mean | time |",
                      "|---|---|---|---|---|---|---|---|---|"]
            for row in loop["rows"].values():
                lines.append(f"| {row['block'].upper()}, {row['frames']} frame(s) | "
                             f"{row['width']} | {row['fit_steps']} | {row['train_episodes']} "
                             f"episodes | {row['aligned']}/{row['starts']} | {row['stalled']} | "
                             f"{row['best_coverage_median']:.2f} | "
                             f"{row['best_coverage_mean']:.2f} | {seconds(row)} |")
            lines.append("")
    out.with_suffix(".md").write_text("\n".join(lines))


def seconds(row: dict) -> str:
    """A closed-loop row's time; rows from before the time was kept per row have none."""
    return f"{row['seconds']:.0f} s" if "seconds" in row else "-"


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
    parser.add_argument("--closed-loop-starts", type=int, default=20, help="per block")
    parser.add_argument("--closed-loop-frames", type=int, nargs="+", choices=(1, 2),
                        default=[1, 2], help="observation frames the closed-loop regressor sees")
    parser.add_argument("--regressor-width", type=int, default=256, help="hidden units per layer")
    parser.add_argument("--out", type=Path, default=OUT, help="report path without suffix")
    args = parser.parse_args()
    torch.set_num_threads(1)
    path = args.out.with_suffix(".json")
    results = json.loads(path.read_text()) if path.exists() else {}
    command = shlex.join([".venv/bin/python", "-P", *sys.argv])
    entry = results.setdefault(args.expert, {})
    for gate in args.gates:
        start = time.perf_counter()
        result = GATES[gate](EXPERTS[args.expert], args)
        if gate == "closed_loop":
            result = merge_rows(entry.get(gate), result, command)
        entry[gate] = result | {"command": command, "seconds": time.perf_counter() - start}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2) + "\n")
    write_report(results, args.out)
    print(args.out.with_suffix(".md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
