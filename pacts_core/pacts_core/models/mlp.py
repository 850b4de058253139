"""MLP over the flattened trajectory with FiLM conditioning: a fast denoiser for low-dim state."""

import torch
from torch import nn

from pacts_core.models.embeddings import time_mlp


class FiLMLinearBlock(nn.Module):
    """LayerNorm, Linear, SiLU, Linear; the condition scales and shifts the hidden layer."""

    def __init__(self, width: int, cond_dim: int):
        super().__init__()
        self.norm = nn.LayerNorm(width)
        self.linear1 = nn.Linear(width, width)
        self.linear2 = nn.Linear(width, width)
        self.film = nn.Sequential(nn.SiLU(), nn.Linear(cond_dim, width * 2))

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        scale, bias = self.film(cond).chunk(2, dim=-1)
        hidden = torch.nn.functional.silu(self.linear1(self.norm(x)))
        return x + self.linear2(hidden * (1 + scale) + bias)


class ConditionalMlp(nn.Module):
    """eps/velocity network over a [B, H, input_dim] trajectory, flattened, conditioned on
    [B, cond_dim] and the diffusion time through FiLM in every residual block."""

    def __init__(
        self,
        input_dim: int,
        global_cond_dim: int,
        horizon: int,
        width: int = 512,
        n_blocks: int = 3,
        diffusion_step_embed_dim: int = 128,
    ):
        super().__init__()
        self.horizon, self.input_dim = horizon, input_dim
        self.time_embedding = time_mlp(diffusion_step_embed_dim)
        cond_dim = diffusion_step_embed_dim + global_cond_dim
        self.input_proj = nn.Linear(horizon * input_dim, width)
        self.blocks = nn.ModuleList(FiLMLinearBlock(width, cond_dim) for _ in range(n_blocks))
        self.head = nn.Sequential(nn.LayerNorm(width), nn.Linear(width, horizon * input_dim))

    def forward(
        self, sample: torch.Tensor, timestep: torch.Tensor, global_cond: torch.Tensor
    ) -> torch.Tensor:
        """sample [B, H, input_dim], timestep [B], global_cond [B, D] -> [B, H, input_dim]."""
        if not torch.jit.is_tracing() and sample.shape[1:] != (self.horizon, self.input_dim):
            raise ValueError(
                f"expected a [B, {self.horizon}, {self.input_dim}] trajectory, "
                f"got {list(sample.shape)}"
            )
        cond = torch.cat([self.time_embedding(timestep), global_cond], dim=-1)
        x = self.input_proj(sample.flatten(1))
        for block in self.blocks:
            x = block(x, cond)
        return self.head(x).view(-1, self.horizon, self.input_dim)
