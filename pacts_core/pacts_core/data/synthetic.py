"""A bimodal task built to test PACTS's central claim: the action mode decides the predicate.

A point agent waits at the origin, then moves to the left or the right goal (50/50, unseen in
the observation while it waits). "(at left)" / "(at right)" become true near the goal. A model
that samples actions and beliefs jointly must pair a left-going chunk with "(at left)".
"""

import numpy as np

from pacts_core.data.windows import EpisodeArrays

PREDICATES = ("(at left)", "(at right)")
GOALS = np.array([[-1.0, 0.0], [1.0, 0.0]], dtype=np.float32)
WAIT, MOVE, HOLD = 3, 8, 8
REACHED = 0.15  # distance to a goal at which its predicate holds


def bimodal_episode(mode: int, rng: np.random.Generator) -> EpisodeArrays:
    start = rng.normal(0.0, 0.02, size=2).astype(np.float32)
    goal = GOALS[mode] + rng.normal(0.0, 0.02, size=2).astype(np.float32)
    phase = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, MOVE + 1)[1:])  # smooth start and stop
    path = np.concatenate(
        [
            np.repeat(start[None], WAIT, axis=0),
            start + phase[:, None] * (goal - start),
            np.repeat(goal[None], HOLD, axis=0),
        ]
    ).astype(np.float32)
    action = np.concatenate([path[1:], path[-1:]])  # absolute target = next position
    predicates = np.stack([np.linalg.norm(path - g, axis=1) < REACHED for g in GOALS], axis=1)
    return EpisodeArrays(state=path, action=action, predicates=predicates.astype(np.float32))


def bimodal_episodes(n: int, seed: int = 0) -> list[EpisodeArrays]:
    rng = np.random.default_rng(seed)
    return [bimodal_episode(i % 2, rng) for i in range(n)]


def induced_mode(actions: np.ndarray) -> np.ndarray:
    """Which goal each sampled chunk [B, H, 2] heads for: 0 = left, 1 = right."""
    return (actions[:, -1, 0] > 0).astype(int)


def coherent(actions: np.ndarray, beliefs: np.ndarray, threshold: float = 0.5) -> np.ndarray:
    """Per sample: do the final-step beliefs say exactly the predicate its actions induce?"""
    mode = induced_mode(actions)
    final = beliefs[:, -1, :] > threshold
    expected = np.stack([mode == 0, mode == 1], axis=1)
    return np.all(final == expected, axis=1)


def coherence(actions: np.ndarray, beliefs: np.ndarray, threshold: float = 0.5) -> float:
    """Fraction of samples whose beliefs agree with their own actions."""
    return float(np.mean(coherent(actions, beliefs, threshold)))


def balanced_coherence(actions: np.ndarray, beliefs: np.ndarray, threshold: float = 0.5) -> float:
    """Coherence averaged over the two modes, so a belief head that always says one goal scores
    0.5 however unevenly the action modes are sampled."""
    mode = induced_mode(actions)
    ok = coherent(actions, beliefs, threshold)
    return float(np.mean([ok[mode == m].mean() if np.any(mode == m) else 0.0 for m in (0, 1)]))
