"""How many readings must a belief hold an atom false before the planner drops it? The false
alarms each debounce lets through, against the delay it adds to seeing a real closing.

    .venv/bin/python -P scripts/eval_belief_debounce.py models/push_barrier --seeds 20 \
        --json docs/results/push_barrier_debounce.json

Each PushBarrier skill but open_barrier runs from eval_skills.py's starts (`skill_starts`:
`transit_start_options`, `through_start_options`) with the launch file's
settings (align: 2 executed actions and 8 averaged belief samples per decision; push_through:
8 and 1). The planner reads row 0 of each sample (RosSkillHandle.beliefs); a false alarm at
debounce k is a run of at least k readings in a row that believe false an atom the oracle holds
true at each of them: the planner would drop the atom and replan (belief_scope "effects" lets a
skill report any atom false). Counted per skill and atom, before the skill's effect holds.
The cost: push_through_<b> with the barrier closed --close-at steps in; the readings from the
closing until k in a row believe (barrier_open) false.
"""

import argparse
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
from pacts_core.evaluation.skill_eval import belief_names, run_skill_episode
from pacts_core.inference import load_policy
from sim_bridge.envs.push_barrier import skill_starts
from tqdm import tqdm

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

LAUNCHED = {"align": (2, 8), "push_through": (8, 1)}  # execute_steps, belief_samples
DEBOUNCES = tuple(range(1, 11))
CLOSED_STEPS = 160  # steps a push_through runs on after the closing: far past any debounce


def runs_false_while_true(believed: np.ndarray, truth: np.ndarray) -> list[int]:
    """Lengths of the runs of readings where the belief is false and the oracle true."""
    runs, length = [], 0
    for wrong in ~believed & truth:
        if wrong:
            length += 1
        elif length:
            runs.append(length)
            length = 0
    return runs + ([length] if length else [])


def first_run_end(flags: np.ndarray, k: int) -> int | None:
    """Index of the reading that completes the first k-long run of True, or None."""
    run = 0
    for i, flag in enumerate(flags):
        run = run + 1 if flag else 0
        if run >= k:
            return i
    return None


def readings(episode, execute_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Row 0 of each sample and the oracle at the same step: what the planner reads."""
    return episode.beliefs[::execute_steps] >= 0.5, episode.oracle[::execute_steps].astype(bool)


def until_effect(believed, truth, effect: int) -> tuple[np.ndarray, np.ndarray]:
    """The readings before the oracle first shows the skill's effect (then the planner stops)."""
    done = np.flatnonzero(truth[:, effect])
    end = done[0] if done.size else len(truth)
    return believed[:end], truth[:end]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("models", type=Path, help="folder with one checkpoint folder per skill")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=20_000)
    parser.add_argument("--max-steps", type=int, default=800)
    parser.add_argument("--close-at", type=int, default=40,
                        help="steps into push_through before the barrier closes")
    parser.add_argument("--skills", nargs="*", help="only these skills (default: all four)")
    for kind, (execute, samples) in LAUNCHED.items():
        parser.add_argument(f"--{kind.replace('_', '-')}", type=int, nargs=2,
                            default=(execute, samples), metavar=("EXECUTE", "SAMPLES"),
                            help=f"{kind} skills' execute_steps and belief_samples "
                            f"(default: the launch file's, {execute} {samples})")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    env = gym.make("PACTS/PushBarrier-v0", max_episode_steps=args.max_steps + 1)
    skills = {s: v for s, v in skill_starts().items() if s != "open_barrier"}
    unknown = sorted(set(args.skills or []) - set(skills))
    if unknown:
        parser.error(f"unknown skills {unknown}; known: {sorted(skills)}")
    skills = {s: v for s, v in skills.items() if not args.skills or s in args.skills}
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    report = {"command": " ".join(sys.argv), "debounces": list(DEBOUNCES), "skills": {}}
    for skill, (effects, options) in skills.items():
        execute, samples = getattr(args, skill.rsplit("_", 1)[0])
        policy = load_policy(args.models / skill, compile="trace")
        policy.set_belief_samples(samples)
        names = belief_names(env, policy)
        effect = names.index(next(iter(effects)))
        alarms = {a: [[] for _ in DEBOUNCES] for a in names}  # atom -> per k, per episode
        delays: list[list[int | None]] = [[] for _ in DEBOUNCES]
        for seed in tqdm(seeds, desc=skill):
            episode = run_skill_episode(env, policy, effects, seed, options(seed), args.max_steps,
                                        execute)
            believed, truth = until_effect(*readings(episode, execute), effect)
            for j, atom in enumerate(names):
                runs = runs_false_while_true(believed[:, j], truth[:, j])
                for i, k in enumerate(DEBOUNCES):
                    alarms[atom][i].append(sum(r >= k for r in runs))
            if skill.startswith("push_through"):
                closed = run_skill_episode(env, policy, effects, seed, options(seed),
                                           args.close_at + CLOSED_STEPS, execute,
                                           perturb=(args.close_at, "close_barrier"))
                if closed.perturbed_at is None:
                    continue  # refused: a block in the gap
                believed, _ = readings(closed, execute)
                first = -(-closed.perturbed_at // execute)  # the first reading after the closing
                after = believed[first:, names.index("(barrier_open)")]
                for i, k in enumerate(DEBOUNCES):
                    end = first_run_end(~after, k)
                    delays[i].append(None if end is None else
                                     (first + end) * execute - closed.perturbed_at + 1)
        row = {"execute_steps": execute, "belief_samples": samples, "episodes": len(seeds),
               "false_alarms_per_episode": {
                   a: [round(float(np.mean(c)), 3) for c in per_k] for a, per_k in alarms.items()},
               "episodes_with_a_false_alarm": [
                   int(sum(any(alarms[a][i][e] for a in names) for e in range(len(seeds))))
                   for i in range(len(DEBOUNCES))]}
        if skill.startswith("push_through"):
            row["closing_seen_after_steps_median"] = [
                float(np.median([d for d in per_k if d is not None])) if any(
                    d is not None for d in per_k) else None for per_k in delays]
            row["closing_never_seen"] = [sum(d is None for d in per_k) for per_k in delays]
            row["closings_landed"] = len(delays[0])
        report["skills"][skill] = row
        print(json.dumps({skill: row}), flush=True)
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
