"""Rollouts in parallel processes. One pool serves every row of a table: each worker builds a
policy the first time a task names it and keeps it, so a worker's start-up (~8 s of imports
here) is paid once per table, not once per row."""

import multiprocessing
from collections.abc import Callable, Hashable
from concurrent.futures import ProcessPoolExecutor, as_completed

from tqdm import tqdm

from pacts_core.evaluation.config import EnvSpec, EvalConfig
from pacts_core.evaluation.policy import ChunkPolicy
from pacts_core.evaluation.rollout import EpisodeRecord, rollout

PolicyFactory = Callable[[], ChunkPolicy]

# Per worker process: the policies it has built, by factory (a PolicySpec is hashable).
_policies: dict[Hashable, ChunkPolicy] = {}


def _init_worker(threads: int) -> None:
    import torch  # in the worker only: the parent need not pay for it

    torch.set_num_threads(threads)


def _run_episode(
    factory: PolicyFactory, env_spec: EnvSpec, config: EvalConfig, seed: int
) -> EpisodeRecord:
    policy = _policies.get(factory)
    if policy is None:
        try:
            policy = factory()
        except Exception as exc:  # re-raised with what failed: the worker's traceback stays here
            raise RuntimeError(
                f"a rollout worker could not build {factory}: {type(exc).__name__}: {exc}"
            ) from None
        _policies[factory] = policy
    return rollout(policy, env_spec, config, seed)


def evaluate_rows(
    factories: dict[str, PolicyFactory],
    env_spec: EnvSpec,
    config: EvalConfig,
    progress: bool = True,
) -> dict[str, list[EpisodeRecord]]:
    """One episode per (row, seed of `config`), run by `config.workers` spawned processes
    (0: in this process). Factories must be picklable and hashable (e.g. PolicySpec).
    Returns each row's records sorted by seed."""
    if not factories:
        raise ValueError("no policies to evaluate")
    tasks = [(name, seed) for name in factories for seed in config.seeds]
    bar = tqdm(total=len(tasks), desc="rollouts", unit="episode", disable=not progress)
    records: dict[str, list[EpisodeRecord]] = {name: [] for name in factories}
    if config.workers == 0:
        try:
            with bar:
                for name, seed in tasks:
                    records[name].append(_run_episode(factories[name], env_spec, config, seed))
                    bar.update()
        finally:
            _policies.clear()  # this process is no worker: do not keep models beyond the call
        return records
    # spawn, not fork: a forked child inherits torch's thread pool in an undefined state.
    context = multiprocessing.get_context("spawn")
    workers = min(config.workers, len(tasks))
    with (
        bar,
        ProcessPoolExecutor(
            max_workers=workers,
            mp_context=context,
            initializer=_init_worker,
            initargs=(config.threads_per_worker,),
        ) as pool,
    ):
        futures = {
            pool.submit(_run_episode, factories[name], env_spec, config, seed): name
            for name, seed in tasks
        }
        try:
            for future in as_completed(futures):
                records[futures[future]].append(future.result())
                bar.update()
        except BaseException:
            for future in futures:
                future.cancel()
            raise
    return {name: sorted(rows, key=lambda r: r.seed) for name, rows in records.items()}


def evaluate(
    factory: PolicyFactory, env_spec: EnvSpec, config: EvalConfig, progress: bool = True
) -> list[EpisodeRecord]:
    """The episodes of one policy (see evaluate_rows)."""
    return evaluate_rows({"policy": factory}, env_spec, config, progress)["policy"]
