"""Transformer over the H time steps as tokens, with the observation as cross-attention memory."""

import torch
from torch import nn

from pacts_core.models.embeddings import SinusoidalTimeEmbedding


class TimeTokenTransformer(nn.Module):
    """eps/velocity network: tokens = trajectory steps; memory = [time token, observation token]."""

    def __init__(
        self,
        input_dim: int,
        global_cond_dim: int,
        horizon: int,
        n_layer: int = 4,
        n_head: int = 4,
        n_emb: int = 128,
        dropout: float = 0.0,
    ):
        super().__init__()
        if n_emb % n_head:
            raise ValueError(f"n_emb {n_emb} must be divisible by n_head {n_head}")
        self.horizon = horizon
        self.input_proj = nn.Linear(input_dim, n_emb)
        self.position = nn.Parameter(torch.zeros(1, horizon, n_emb))
        self.time_embedding = SinusoidalTimeEmbedding(n_emb)
        self.cond_proj = nn.Sequential(
            nn.Linear(global_cond_dim, n_emb), nn.SiLU(), nn.Linear(n_emb, n_emb)
        )
        self.memory_position = nn.Parameter(torch.zeros(1, 2, n_emb))
        layer = nn.TransformerDecoderLayer(
            d_model=n_emb,
            nhead=n_head,
            dim_feedforward=4 * n_emb,
            dropout=dropout,
            activation="gelu",
            batch_first=True,
            norm_first=True,
        )
        self.decoder = nn.TransformerDecoder(layer, num_layers=n_layer)
        self.norm = nn.LayerNorm(n_emb)
        self.head = nn.Linear(n_emb, input_dim)
        nn.init.normal_(self.position, std=0.02)
        nn.init.normal_(self.memory_position, std=0.02)

    def forward(
        self, sample: torch.Tensor, timestep: torch.Tensor, global_cond: torch.Tensor
    ) -> torch.Tensor:
        """sample [B, H, input_dim], timestep [B], global_cond [B, D] -> [B, H, input_dim]."""
        if not torch.jit.is_tracing() and sample.shape[1] != self.horizon:
            raise ValueError(f"expected horizon {self.horizon}, got {sample.shape[1]}")
        tokens = self.input_proj(sample) + self.position
        memory = (
            torch.stack([self.time_embedding(timestep), self.cond_proj(global_cond)], dim=1)
            + self.memory_position
        )
        return self.head(self.norm(self.decoder(tokens, memory)))
