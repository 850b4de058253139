"""Rollouts in parallel processes: each worker builds the policy once, then runs episodes."""

import multiprocessing
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed

from tqdm import tqdm

from pacts_core.evaluation.config import EnvSpec, EvalConfig
from pacts_core.evaluation.policy import ChunkPolicy
from pacts_core.evaluation.rollout import EpisodeRecord, rollout

# Per worker process: the policy it built, or why it could not build one.
_policy: ChunkPolicy | None = None
_build_error: str | None = None


def _init_worker(policy_factory: Callable[[], ChunkPolicy], threads: int) -> None:
    global _policy, _build_error
    import torch  # in the worker only: the parent need not pay for it

    torch.set_num_threads(threads)
    try:
        _policy = policy_factory()
    except Exception as exc:  # surfaced by every task: an initializer's error is otherwise lost
        _build_error = f"{type(exc).__name__}: {exc}"


def _run_episode(env_spec: EnvSpec, config: EvalConfig, seed: int) -> EpisodeRecord:
    if _policy is None:
        raise RuntimeError(f"the rollout worker could not build its policy: {_build_error}")
    return rollout(_policy, env_spec, config, seed)


def evaluate(
    policy_factory: Callable[[], ChunkPolicy],
    env_spec: EnvSpec,
    config: EvalConfig,
    progress: bool = True,
) -> list[EpisodeRecord]:
    """One episode per seed of `config`, run by `config.workers` spawned processes (0: here);
    the records come back sorted by seed. `policy_factory` must be picklable (e.g. PolicySpec)."""
    if config.workers == 0:
        policy = policy_factory()
        seeds = tqdm(config.seeds, desc="rollouts", unit="episode", disable=not progress)
        return [rollout(policy, env_spec, config, s) for s in seeds]
    # spawn, not fork: a forked child inherits torch's thread pool in an undefined state.
    context = multiprocessing.get_context("spawn")
    workers = min(config.workers, config.num_seeds)
    records = []
    with ProcessPoolExecutor(
        max_workers=workers,
        mp_context=context,
        initializer=_init_worker,
        initargs=(policy_factory, config.threads_per_worker),
    ) as pool:
        futures = [pool.submit(_run_episode, env_spec, config, s) for s in config.seeds]
        try:
            for future in tqdm(
                as_completed(futures),
                total=len(futures),
                desc="rollouts",
                unit="episode",
                disable=not progress,
            ):
                records.append(future.result())
        except BaseException:
            for future in futures:
                future.cancel()
            raise
    return sorted(records, key=lambda r: r.seed)
