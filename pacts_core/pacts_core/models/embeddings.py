"""Embeddings of the diffusion / flow time shared by both backbones."""

import math

import torch
from torch import nn


class SinusoidalTimeEmbedding(nn.Module):
    """Maps a scalar time (DDPM step index or flow time scaled to [0, 1000]) to a vector."""

    def __init__(self, dim: int):
        super().__init__()
        if dim % 2:
            raise ValueError(f"time embedding dim must be even, got {dim}")
        self.dim = dim

    def forward(self, t: torch.Tensor) -> torch.Tensor:
        half = self.dim // 2
        scale = math.log(10000.0) / (half - 1)
        freqs = torch.exp(torch.arange(half, device=t.device, dtype=torch.float32) * -scale)
        angles = t.float()[:, None] * freqs[None, :]
        return torch.cat([angles.sin(), angles.cos()], dim=-1)


def time_mlp(dim: int) -> nn.Sequential:
    return nn.Sequential(
        SinusoidalTimeEmbedding(dim), nn.Linear(dim, dim * 4), nn.SiLU(), nn.Linear(dim * 4, dim)
    )
