"""One learned skill, alone, from start states where it applies: success and belief quality.

The skill runs in receding horizon (sample a chunk, execute a prefix, re-observe) until the
oracle shows its PDDL effects for `hold` consecutive steps (or, stopping on beliefs, its
beliefs do in `hold` samples running), or `max_steps` pass.
"""

from collections import deque
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from pacts_core.evaluation.metrics import mean_se, predicate_scores
from pacts_core.evaluation.rollout import predicate_columns


@dataclass
class SkillEpisode:
    success: bool
    steps: int
    beliefs: np.ndarray
    """[N, J] next-step beliefs (row 0) at every executed step, in the skill's atom order."""
    oracle: np.ndarray
    """[N, J] oracle predicates after that step, in the same order (the env's for a skill
    without beliefs)."""
    perturbed_at: int | None = None
    """Rows before this index precede the perturbation; None when none landed."""
    perturbed_atoms: tuple[int, ...] = ()
    """Columns of `oracle` the perturbation flipped."""
    perturb_message: str = ""
    """What the env answered to the perturbation."""
    best_coverage: dict[str, float] | None = None
    """Per block, the highest goal coverage any step reached, where the env reports one."""
    believed_done: bool = False
    """The skill's own beliefs ended it (`stop_on_beliefs`)."""


def samples_against_expert(policy, states: np.ndarray, actions: np.ndarray, t: int,
                           samples: int = 16, compared: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """The action-error proxy's protocol at frame t of a demonstration: `samples` chunks drawn
    (seed t) from the observation history ending at t, their first `compared` actions
    [samples, compared, A], and the expert's next `compared` actions [compared, A]."""
    history = states[t - policy.n_obs_steps + 1: t + 1]
    sampled, _ = policy.sample(np.repeat(history[None], samples, axis=0), seed=int(t))
    return sampled[:, :compared], actions[t: t + compared]


def action_errors(policy, dataset, episodes: int, frame_groups, error,
                  samples: int = 16, compared: int = 8) -> dict:
    """The action-error proxy over a per-skill dataset, on `episodes` episodes drawn at random
    (seed 0). `frame_groups(frames, usable)` picks, from an episode's frames that have a full
    observation history behind and `compared` actions ahead (`usable`, their indices), the
    frames to compare as (t, group) pairs; `error(sampled, expert)` gives each one's row.
    Returns {group: [row, ...]} for the groups that got a frame."""
    chosen = np.random.default_rng(0).choice(
        dataset.num_episodes, min(episodes, dataset.num_episodes), replace=False)
    rows = {}
    for episode in chosen:
        frames = dataset.episode(int(episode))
        states, actions = frames["observation.state"], frames["action"]
        usable = np.arange(policy.n_obs_steps - 1, len(states) - compared)
        for t, group in frame_groups(frames, usable):
            sampled, expert = samples_against_expert(policy, states, actions, t, samples, compared)
            rows.setdefault(group, []).append(error(sampled, expert))
    return rows


def effect_targets(env: gym.Env, effects: dict[str, bool]) -> list[tuple[int, bool]]:
    """(index into the env's predicate vector, wanted value) for each effect atom."""
    return effect_targets_of(list(env.unwrapped.predicate_names), effects)


def effect_targets_of(names: list[str], effects: dict[str, bool]) -> list[tuple[int, bool]]:
    missing = [atom for atom in effects if atom not in names]
    if missing:
        raise ValueError(f"effects {missing} are not among the atoms {names}")
    return [(names.index(atom), value) for atom, value in effects.items()]


def belief_names(env: gym.Env, policy) -> list[str]:
    """The atoms an episode's beliefs and oracle rows are about: the skill's (it may model a
    subset), or the env's for a skill without beliefs."""
    return list(getattr(policy, "predicate_names", None) or env.unwrapped.predicate_names)


def effects_hold(values, targets: list[tuple[int, bool]]) -> bool:
    return all(values[i] == v for i, v in targets)


def run_skill_episode(
    env: gym.Env,
    policy,
    effects: dict[str, bool],
    seed: int,
    reset_options: dict | None = None,
    max_steps: int = 200,
    execute_steps: int = 8,
    hold: int = 2,
    perturb: tuple[int, str] | None = None,
    stop_on_beliefs: bool = False,
    threshold: float = 0.5,
) -> SkillEpisode:
    """With `stop_on_beliefs`, as the planner ends a step: the skill stops when its beliefs
    (>= `threshold`) show the effects, the arm goes home (the env's `home_path`, when it has
    one) and the oracle then judges success; a skill that believes a step early still lets go
    in place."""
    obs, _ = env.reset(seed=seed, options=reset_options)
    episode = run_skill_from(
        env, obs, policy, effects, seed, max_steps, execute_steps, hold,
        stop_on_beliefs=stop_on_beliefs, perturb=perturb, threshold=threshold,
    )
    if not (stop_on_beliefs and hasattr(env.unwrapped, "home_path")):
        return episode
    if episode.believed_done:
        targets = effect_targets_of(belief_names(env, policy), effects)
        episode.success = effects_hold(go_home(env)[1]["predicates"], targets)
    return episode


def go_home(env: gym.Env):
    """Runs the env's `home_path` (the planner's move after every step); the last (obs, info)."""
    for action in env.unwrapped.home_path():
        obs, _, _, _, info = env.step(action)
    return obs, info


def run_skill_from(
    env: gym.Env,
    obs,
    policy,
    effects: dict[str, bool],
    seed: int,
    max_steps: int = 200,
    execute_steps: int = 8,
    hold: int = 2,
    stop_on_beliefs: bool = False,
    perturb: tuple[int, str] | None = None,
    threshold: float = 0.5,
) -> SkillEpisode:
    """Runs the skill from the env's current state (`obs`), without a reset. It ends when the
    oracle shows the effects for `hold` steps, or with `stop_on_beliefs` when the skill's own
    beliefs (>= `threshold`, the planner's) do in `hold` samples running, as the planner's
    executor ends a step (it debounces row 0 of each sample, RosSkillHandle.beliefs);
    `success` is the oracle's. `perturb` = (step, kind): after that many steps the env's
    perturbation `kind` is applied (wherever that falls in the executed chunk) and the skill
    goes on from the changed state."""
    targets = effect_targets(env, effects)
    names = belief_names(env, policy)
    columns = predicate_columns(names, list(env.unwrapped.predicate_names))
    believed_targets = effect_targets_of(names, effects) if stop_on_beliefs else []
    history = deque([obs] * policy.n_obs_steps, maxlen=policy.n_obs_steps)
    beliefs, oracle = [], []
    held = steps = 0
    landed: dict = {}
    best: dict[str, float] = {}
    while steps < max_steps:
        actions, chunk_beliefs = policy.sample(np.stack(history), seed=seed * 100_003 + steps)
        if stop_on_beliefs and chunk_beliefs is None:
            raise ValueError(f"{policy.skill}: stopping on beliefs needs a skill with beliefs")
        for k in range(min(execute_steps, len(actions))):
            obs, _, _, _, info = env.step(actions[k])
            history.append(obs)
            steps += 1
            # Row k of the chunk is the belief about the state after executing action k.
            if chunk_beliefs is not None:  # an action-only skill has none
                beliefs.append(chunk_beliefs[k])
            oracle.append(np.asarray(info["predicates"])[columns])
            for block, value in info.get("coverage", {}).items():
                best[block] = max(best.get(block, 0.0), float(value))
            if perturb is not None and steps == perturb[0]:
                landed = _apply_perturbation(env, perturb[1], info["predicates"], len(oracle),
                                             columns)
                if "perturbed_at" in landed:
                    obs, info = env.unwrapped.observe()
                    history[-1] = obs
            if not stop_on_beliefs:
                held = held + 1 if effects_hold(info["predicates"], targets) else 0
            elif k == 0:  # one reading per sample, its row 0: what the planner debounces
                believed = chunk_beliefs[0] >= threshold
                held = held + 1 if effects_hold(believed, believed_targets) else 0
            if held >= hold:
                success = effects_hold(info["predicates"], targets)
                return SkillEpisode(success, steps, np.array(beliefs), np.array(oracle),
                                    best_coverage=best or None, believed_done=stop_on_beliefs,
                                    **landed)
            if steps >= max_steps:
                break
    return SkillEpisode(False, steps, np.array(beliefs), np.array(oracle),
                        best_coverage=best or None, **landed)


def _apply_perturbation(
    env: gym.Env, kind: str, before: np.ndarray, row: int, columns: np.ndarray
) -> dict:
    """Applies `kind`; SkillEpisode fields saying where it landed and what it flipped (among
    the oracle `columns` the episode records), or only the env's answer when it refused."""
    ok, message = env.unwrapped.perturb(kind)
    if not ok:
        return {"perturb_message": message}
    changed = np.asarray(env.unwrapped.predicates()) != before
    flipped = np.flatnonzero(changed[columns])
    return {"perturbed_at": row, "perturbed_atoms": tuple(int(i) for i in flipped),
            "perturb_message": message}


def perturbation_seen(episode: SkillEpisode, hold: int = 2) -> int | None:
    """Steps from the perturbation until the skill's beliefs (>= 0.5) agree with the oracle on
    every flipped atom for `hold` steps in a row (the latency), or None if they never do or
    already held the new values just before it (then they did not follow a change)."""
    if not perturbation_followable(episode):
        return None
    run = 0
    for i, ok in enumerate(_agreement(episode)[episode.perturbed_at:]):
        run = run + 1 if ok else 0
        if run >= hold:
            return i - hold + 1
    return None


def _agreement(episode: SkillEpisode) -> np.ndarray:
    """[N] whether the beliefs (>= 0.5) match the oracle on every atom the perturbation flipped."""
    atoms = list(episode.perturbed_atoms)
    return ((episode.beliefs[:, atoms] >= 0.5) == episode.oracle[:, atoms]).all(axis=1)


def evaluate_skill(
    env_id: str,
    policy,
    effects: dict[str, bool],
    seeds: list[int],
    options_for_seed=None,
    **episode_kwargs,
) -> dict:
    env = gym.make(env_id)
    names = belief_names(env, policy)
    episodes = []
    for seed in tqdm(seeds, desc=f"eval {policy.skill}", leave=False):
        options = options_for_seed(seed) if options_for_seed is not None else None
        episodes.append(run_skill_episode(env, policy, effects, seed, options, **episode_kwargs))
    env.close()
    result = {
        "skill": policy.skill,
        "episodes": len(episodes),
        "success_rate": float(np.mean([e.success for e in episodes])),
        "mean_steps_success": float(np.mean([e.steps for e in episodes if e.success] or [np.nan])),
    }
    if all(e.beliefs.size for e in episodes):
        result |= belief_summary(episodes, names, effects)
    if all(e.best_coverage for e in episodes):
        result["best_coverage"] = best_coverage_summary(episodes)
    perturb = episode_kwargs.get("perturb")
    if perturb is not None:
        result.update(perturbation_summary(episodes, perturb[1]))
    return result


def belief_summary(episodes: list[SkillEpisode], names: list[str], effects: dict) -> dict:
    """How well the beliefs tracked the oracle, and how late they showed the effects."""
    # Per episode, then mean +- SE: the convention of the rollout harness (results.py). The
    # pooled score is kept beside it: there one false alarm about an atom that never holds
    # in any episode sets that atom's F1, and 1/J of the macro, to 0.
    per_episode = [predicate_scores(e.beliefs, e.oracle.astype(bool)) for e in episodes]
    f1_mean, f1_se = mean_se([s.f1 for s in per_episode])
    pooled = predicate_scores(np.concatenate([e.beliefs for e in episodes]),
                              np.concatenate([e.oracle for e in episodes]).astype(bool))
    result = {
        "belief_macro_f1": f1_mean,
        "belief_macro_f1_se": f1_se,
        "belief_macro_f1_pooled": pooled.f1,
        "belief_accuracy": pooled.accuracy,
        "f1_per_predicate_pooled": dict(zip(names, pooled.f1_per_predicate, strict=True)),
    }
    targets = effect_targets_of(names, effects)
    lags = [effect_lag(e, targets) for e in episodes if e.success]
    seen = [lag for lag in lags if lag is not None]
    result["effect_lag_steps"] = lags
    result["effect_lag_steps_median"] = float(np.median(seen)) if seen else None
    return result


def best_coverage_summary(episodes: list[SkillEpisode]) -> dict:
    """Per block, the mean +- SE over episodes of the best coverage reached, and each
    episode's: how close a skill that rarely aligns gets (PushBarrier's near-miss measure)."""
    summary = {}
    for block in episodes[0].best_coverage:
        values = [e.best_coverage[block] for e in episodes]
        mean, se = mean_se(values)
        summary[block] = {"mean": mean, "se": se, "per_episode": [round(v, 4) for v in values]}
    return summary


def effect_lag(episode: SkillEpisode, targets: list[tuple[int, bool]]) -> int | None:
    """Steps from when the oracle shows the effects for good (to the episode's end) to when the
    beliefs (>= 0.5) do, negative when they believed it early; None if they do not show them
    at the end. How late a planner reading the beliefs learns that a step is done."""
    oracle = [effects_hold(row, targets) for row in episode.oracle]
    believed = [effects_hold(row >= 0.5, targets) for row in episode.beliefs]
    if not oracle or not (oracle[-1] and believed[-1]):
        return None
    return _final_run_start(believed) - _final_run_start(oracle)


def _final_run_start(flags: list[bool]) -> int:
    start = len(flags)
    while start > 0 and flags[start - 1]:
        start -= 1
    return start


def perturbation_followable(episode: SkillEpisode) -> bool:
    """The perturbation landed, flipped atoms, and the beliefs held their old values just
    before it: only then can following it be told from having believed it all along."""
    if episode.perturbed_at is None or not episode.perturbed_atoms or episode.perturbed_at < 1:
        return False
    if not episode.beliefs.size:  # an action-only skill believes nothing
        return False
    return bool(_agreement(episode)[episode.perturbed_at - 1])


def perturbation_summary(episodes: list[SkillEpisode], kind: str) -> dict:
    """How often the perturbation landed (flipping some atom), how often the beliefs, right
    before it, still held the old values, how often they then followed the oracle on the
    flipped atoms, and after how many steps (median)."""
    landed = [e for e in episodes if e.perturbed_at is not None and e.perturbed_atoms]
    followable = [e for e in landed if perturbation_followable(e)]
    latency = [perturbation_seen(e) for e in followable]
    seen = [x for x in latency if x is not None]
    return {
        "perturbation": kind,
        "perturbation_landed": len(landed),
        "perturbation_followable": len(followable),
        "perturbation_seen": len(seen),
        "perturbation_latency_steps_median": float(np.median(seen)) if seen else None,
        "perturbation_refused": sorted({e.perturb_message for e in episodes
                                        if e.perturbed_at is None and e.perturb_message}),
        "perturbation_not_reached": sum(e.perturbed_at is None and not e.perturb_message
                                        for e in episodes),
    }


def run_skill_chain(
    env: gym.Env,
    policies: dict,
    effects: dict[str, dict[str, bool]],
    order: list[str],
    seed: int,
    max_attempts: int = 3,
    **episode_kwargs,
) -> dict:
    """Runs the skills of `order` one after another in one episode, as the planner would:
    a skill ends when its beliefs show its effects, the arm goes home (the env's `home_path`)
    and the skill succeeded if the oracle then shows them; a failed skill is retried up to
    `max_attempts` times. Returns the attempts each skill took and whether all succeeded."""
    if not hasattr(env.unwrapped, "home_path"):
        raise ValueError(f"{env.unwrapped.spec.id} has no home_path: skill chains need one")
    obs, _ = env.reset(seed=seed)
    attempts = {}
    for i, skill in enumerate(order):
        for attempt in range(1, max_attempts + 1):
            run_skill_from(env, obs, policies[skill], effects[skill],
                           seed * 1_000 + i * 10 + attempt, stop_on_beliefs=True,
                           **episode_kwargs)
            obs, info = go_home(env)
            attempts[skill] = attempt
            if success := effects_hold(info["predicates"], effect_targets(env, effects[skill])):
                break
        if not success:
            return {"seed": seed, "order": order, "success": False, "failed": skill,
                    "attempts": attempts}
    return {"seed": seed, "order": order, "success": True, "failed": None, "attempts": attempts}
