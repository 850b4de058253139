"""Builds a Trainer from a RunConfig: dataset -> normalisers -> policy config -> trainer."""

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from pacts_core.checkpoint import read_checkpoint
from pacts_core.data.episodes import EpisodeSource, load_episodes
from pacts_core.data.normalize import MinMaxNormalizer
from pacts_core.data.transforms import Representation
from pacts_core.data.windows import WindowDataset
from pacts_core.models.configs import PolicyConfig
from pacts_core.training.config import RunConfig
from pacts_core.training.trainer import Trainer


def trainer_from_source(
    run: RunConfig, source: EpisodeSource, normalizers: dict[str, MinMaxNormalizer] | None = None
) -> Trainer:
    """`normalizers` (state, action) default to a fit on the source's episodes, as the
    network sees them (after the run's representation)."""
    action_dim = source.episodes[0].action.shape[1]
    representation = Representation.from_dict(run.representation, source.state_names, action_dim)
    episodes = [replace(e, state=representation.state_features(e.state)) for e in source.episodes]
    policy_fields = {**run.policy, "approach": run.approach}
    observation = dict(policy_fields.get("observation", {}))
    observation["state_dim"] = episodes[0].state.shape[1]
    if episodes[0].images is not None:
        observation["image_shape"] = list(episodes[0].images.shape[1:3])
    policy_fields["observation"] = observation
    policy_fields["action_dim"] = action_dim
    policy_fields["predicate_names"] = source.predicate_names
    config = PolicyConfig.from_dict(policy_fields)
    normalizers = normalizers or {
        "state": MinMaxNormalizer.fit(np.concatenate([e.state for e in episodes]))
    }
    dataset = WindowDataset(
        episodes,
        config.observation.n_obs_steps,
        config.horizon,
        normalizers["state"],
        normalizers.get("action"),
        window_encoder(representation, source.episodes),
    )
    normalizers["action"] = dataset.action_normalizer
    skill = run.skill or (source.tasks[0] if len(source.tasks) == 1 else "")
    metadata = {
        "skill": skill,
        "state_names": source.state_names,
        "action_names": source.action_names,
        "fps": source.fps,
        "dataset": run.dataset,
        "predicate_key": run.predicate_key,
        "representation": representation.to_dict(),
    }
    return Trainer(config, run.train, dataset, normalizers, metadata, run.output)


def window_encoder(representation: Representation, episodes: list) -> Callable | None:
    """The representation's action encoding against each window's observed (env) state."""
    if representation.action is None:
        return None
    states = np.concatenate([e.state for e in episodes])
    return lambda chunks, frames: representation.encode_actions(chunks, states[frames])


def trainer_from_run(run: RunConfig) -> Trainer:
    from pacts_core.data.lerobot import LeRobotDataset  # deferred: pyarrow/av import is slow

    paths = run.dataset if isinstance(run.dataset, list) else [run.dataset]
    sources = [
        load_episodes(
            LeRobotDataset(path),
            run.state_key,
            run.action_key,
            run.predicate_key if run.approach != "action_only" else None,
            run.image_key,
        )
        for path in paths
    ]
    source = concatenate_sources(sources, paths)
    if run.predicates is not None and run.approach != "action_only":
        source = select_predicates(source, run.predicates)
    if not run.init:
        return trainer_from_source(run, source)
    init = read_checkpoint(run.init)
    # A fine-tune keeps the scale its weights were trained on, even where new data goes beyond.
    normalizers = {
        key: MinMaxNormalizer.from_state_dict(init["normalizers"], key)
        for key in ("state", "action")
    }
    trainer = trainer_from_source(run, source, normalizers)
    trainer.load_weights(init["weights"], run.init)
    return trainer


def select_predicates(source: EpisodeSource, atoms: list[str]) -> EpisodeSource:
    """The source with only `atoms`' label channels, in that order."""
    unknown = [a for a in atoms if a not in source.predicate_names]
    if unknown:
        raise ValueError(
            f"predicates {unknown} are not in the dataset; it labels {source.predicate_names}"
        )
    if len(set(atoms)) != len(atoms):
        raise ValueError(f"predicates name an atom twice: {atoms}")
    index = [source.predicate_names.index(a) for a in atoms]
    return replace(
        source,
        episodes=[replace(e, predicates=e.predicates[:, index]) for e in source.episodes],
        predicate_names=list(atoms),
    )


def concatenate_sources(sources: list[EpisodeSource], paths: list[str]) -> EpisodeSource:
    """One source of all episodes; the datasets must name their features alike."""
    first = sources[0]
    for source, path in zip(sources[1:], paths[1:], strict=True):
        for field in ("state_names", "action_names", "predicate_names", "fps"):
            if getattr(source, field) != getattr(first, field):
                raise ValueError(
                    f"dataset {path} differs from {paths[0]} in {field}: "
                    f"{getattr(source, field)} against {getattr(first, field)}"
                )
    tasks = [t for s in sources for t in s.tasks]
    return replace(
        first,
        episodes=[e for s in sources for e in s.episodes],
        tasks=list(dict.fromkeys(tasks)),
    )
