"""Normalisers kept outside the network and saved with the checkpoint."""

import numpy as np
import torch


class MinMaxNormalizer:
    """Maps each dimension linearly from the dataset's [min, max] to [-1, 1].

    Constant dimensions (max == min) map to 0 and back to their constant value.
    """

    def __init__(self, low: np.ndarray | torch.Tensor, high: np.ndarray | torch.Tensor):
        self.low = torch.as_tensor(low, dtype=torch.float32)
        self.high = torch.as_tensor(high, dtype=torch.float32)
        if self.low.shape != self.high.shape:
            raise ValueError(
                f"normalizer bounds differ in shape: {self.low.shape} vs {self.high.shape}"
            )
        if torch.any(self.high < self.low):
            raise ValueError("normalizer has max < min in some dimension")
        span = self.high - self.low
        self.scale = torch.where(span > 1e-8, span / 2.0, torch.ones_like(span))
        self.center = (self.high + self.low) / 2.0

    @classmethod
    def fit(cls, values: np.ndarray) -> "MinMaxNormalizer":
        values = np.asarray(values, dtype=np.float32).reshape(-1, values.shape[-1])
        return cls(values.min(axis=0), values.max(axis=0))

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.center.to(x.device)) / self.scale.to(x.device)

    def unnormalize(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.scale.to(x.device) + self.center.to(x.device)

    def state_dict(self, prefix: str) -> dict[str, torch.Tensor]:
        return {f"{prefix}.min": self.low, f"{prefix}.max": self.high}

    @classmethod
    def from_state_dict(cls, tensors: dict[str, torch.Tensor], prefix: str) -> "MinMaxNormalizer":
        try:
            return cls(tensors[f"{prefix}.min"], tensors[f"{prefix}.max"])
        except KeyError as exc:
            raise ValueError(f"normalizer stats lack {exc.args[0]!r}") from None


def labels_to_signed(labels: torch.Tensor) -> torch.Tensor:
    """Predicate labels {0, 1} -> generation targets {-1, +1}."""
    return labels * 2.0 - 1.0


def signed_to_beliefs(values: torch.Tensor) -> torch.Tensor:
    """Generated predicate channels -> beliefs in [0, 1], clamped."""
    return ((values + 1.0) / 2.0).clamp(0.0, 1.0)
