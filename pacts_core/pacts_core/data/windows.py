"""Windowed training samples: (observation history, x = a_t..a_{t+H-1}, z = p_{t+1}..p_{t+H}),
plus the loss masks `action_is_pad` and `predicates_is_pad` [H] where episodes mark frames of
an interruption (their actions are not the skill's, and a window from before the interruption
cannot foresee it: only windows from within it learn its predicates) or frames after the
skill's end (their actions are the next skill's; their predicates are the skill's effects)."""

from dataclasses import dataclass

import numpy as np
import torch

from pacts_core.data.normalize import MinMaxNormalizer


@dataclass
class EpisodeArrays:
    """One episode as arrays; T frames each."""

    state: np.ndarray
    """[T, state_dim] float."""
    action: np.ndarray
    """[T, action_dim] float."""
    predicates: np.ndarray | None = None
    """[T, J] labels in {0, 1}; row t is what holds at frame t."""
    images: np.ndarray | None = None
    """[T, H, W, 3] uint8 camera frames."""
    interruption: np.ndarray | None = None
    """[T] bool: frames of an interruption (an interrupted attempt's last frames)."""
    after_end: np.ndarray | None = None
    """[T] bool: frames past the skill's end (a completed segment's kept-after frames)."""

    def __post_init__(self):
        t = len(self.state)
        if t == 0:
            raise ValueError("episode has no frames")
        for name in ("action", "predicates", "images", "interruption", "after_end"):
            value = getattr(self, name)
            if value is not None and len(value) != t:
                raise ValueError(f"episode {name} has {len(value)} frames, state has {t}")
        for name in ("state", "action"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"episode {name} contains NaN or inf")


class WindowDataset(torch.utils.data.Dataset):
    """Every frame t of every episode is one sample; windows are padded at episode ends."""

    def __init__(
        self,
        episodes: list[EpisodeArrays],
        n_obs_steps: int,
        horizon: int,
        state_normalizer: MinMaxNormalizer,
        action_normalizer: MinMaxNormalizer | None = None,
        encode_actions=None,
    ):
        """`encode_actions(chunks [N, H, A], frames [N])`: the network's form of each window's
        chunk, given the index of the window's observation frame among all episodes' frames
        (e.g. Representation.encode_actions against that frame's state). `action_normalizer`
        None: fit on the windows' (encoded) actions, then kept as `self.action_normalizer`."""
        if not episodes:
            raise ValueError("no episodes to train on")
        self.state = state_normalizer.normalize(
            torch.from_numpy(np.concatenate([e.state for e in episodes]).astype(np.float32))
        )
        has_predicates = [e.predicates is not None for e in episodes]
        has_images = [e.images is not None for e in episodes]
        if len(set(has_predicates)) > 1 or len(set(has_images)) > 1:
            raise ValueError("episodes disagree on which features they have")
        self.predicates = (
            torch.from_numpy(np.concatenate([e.predicates for e in episodes]).astype(np.float32))
            if has_predicates[0]
            else None
        )
        self.images = (
            torch.from_numpy(np.concatenate([e.images for e in episodes]))
            if has_images[0]
            else None
        )
        self.interruption = self._marks(episodes, "interruption")
        self.no_action = self._marks(episodes, "interruption", "after_end")
        lengths = np.array([len(e.state) for e in episodes])
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
        frame_start = np.repeat(starts, lengths)
        frame_length = np.repeat(lengths, lengths)
        frame_t = np.concatenate([np.arange(n) for n in lengths])
        base = frame_start + frame_t
        self.obs_index = torch.from_numpy(
            self._clamped(base, frame_start, frame_length, np.arange(-n_obs_steps + 1, 1))
        )
        self.action_index = torch.from_numpy(
            self._clamped(base, frame_start, frame_length, np.arange(0, horizon))
        )
        self.predicate_index = torch.from_numpy(
            self._clamped(base, frame_start, frame_length, np.arange(1, horizon + 1))
        )
        actions = np.concatenate([e.action for e in episodes]).astype(np.float32)
        windows = actions[self.action_index.numpy()]  # [N, H, A], every window's chunk
        if encode_actions is not None:
            windows = np.asarray(encode_actions(windows, base), dtype=np.float32)
        self.action_normalizer = action_normalizer or MinMaxNormalizer.fit(windows)
        self.action_windows = self.action_normalizer.normalize(torch.from_numpy(windows))

    @staticmethod
    def _marks(episodes: list[EpisodeArrays], *names: str) -> torch.Tensor | None:
        """[N] bool over all frames: marked by any of `names`; None where no frame is."""
        marks = np.zeros(sum(len(e.state) for e in episodes), bool)
        start = 0
        for e in episodes:
            for name in names:
                if getattr(e, name) is not None:
                    marks[start : start + len(e.state)] |= getattr(e, name).astype(bool)
            start += len(e.state)
        return torch.from_numpy(marks) if marks.any() else None

    @staticmethod
    def _clamped(base, start, length, offsets) -> np.ndarray:
        local = (base - start)[:, None] + offsets[None, :]
        return start[:, None] + np.clip(local, 0, length[:, None] - 1)

    def __len__(self) -> int:
        return len(self.obs_index)

    def __getitems__(self, indices: list[int]) -> dict[str, torch.Tensor]:
        idx = torch.as_tensor(indices)
        batch = {
            "state": self.state[self.obs_index[idx]],
            "action": self.action_windows[idx],
        }
        if self.predicates is not None:
            batch["predicates"] = self.predicates[self.predicate_index[idx]]
        if self.no_action is not None:
            batch["action_is_pad"] = self.no_action[self.action_index[idx]]
        if self.interruption is not None:
            before = ~self.interruption[self.obs_index[idx, -1]][:, None]
            batch["predicates_is_pad"] = self.interruption[self.predicate_index[idx]] & before
        if self.images is not None:
            batch["images"] = self.images[self.obs_index[idx]]
        return batch

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        return {k: v[0] for k, v in self.__getitems__([index]).items()}
