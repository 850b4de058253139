"""Temporal 1D-conv UNet with FiLM conditioning on the observation and the diffusion time."""

import torch
from torch import nn

from pacts_core.models.embeddings import time_mlp


# SiLU rather than Diffusion Policy's Mish: same role, ~5x faster forward+backward on CPU here.
class Conv1dBlock(nn.Sequential):
    def __init__(self, in_channels: int, out_channels: int, kernel_size: int, n_groups: int):
        super().__init__(
            nn.Conv1d(in_channels, out_channels, kernel_size, padding=kernel_size // 2),
            nn.GroupNorm(n_groups, out_channels),
            nn.SiLU(),
        )


class FiLMResidualBlock(nn.Module):
    """Two conv blocks; the condition gives a per-channel scale and bias between them."""

    def __init__(
        self, in_channels: int, out_channels: int, cond_dim: int, kernel_size: int, n_groups: int
    ):
        super().__init__()
        self.block1 = Conv1dBlock(in_channels, out_channels, kernel_size, n_groups)
        self.block2 = Conv1dBlock(out_channels, out_channels, kernel_size, n_groups)
        self.film = nn.Sequential(nn.SiLU(), nn.Linear(cond_dim, out_channels * 2))
        self.residual = (
            nn.Conv1d(in_channels, out_channels, 1)
            if in_channels != out_channels
            else nn.Identity()
        )

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        out = self.block1(x)
        scale, bias = self.film(cond).unsqueeze(-1).chunk(2, dim=1)
        out = self.block2(scale * out + bias)
        return out + self.residual(x)


class ConditionalUnet1D(nn.Module):
    """eps/velocity network over a [B, H, input_dim] trajectory, conditioned on [B, cond_dim]."""

    def __init__(
        self,
        input_dim: int,
        global_cond_dim: int,
        diffusion_step_embed_dim: int = 128,
        down_dims: tuple[int, ...] = (32, 64, 128),
        kernel_size: int = 5,
        n_groups: int = 8,
    ):
        super().__init__()
        self.time_embedding = time_mlp(diffusion_step_embed_dim)
        cond_dim = diffusion_step_embed_dim + global_cond_dim
        widths = [input_dim, *down_dims]
        self.down = nn.ModuleList()
        for i, (w_in, w_out) in enumerate(zip(widths[:-1], widths[1:], strict=True)):
            last = i == len(down_dims) - 1
            self.down.append(
                nn.ModuleList(
                    [
                        FiLMResidualBlock(w_in, w_out, cond_dim, kernel_size, n_groups),
                        FiLMResidualBlock(w_out, w_out, cond_dim, kernel_size, n_groups),
                        nn.Conv1d(w_out, w_out, 3, 2, 1) if not last else nn.Identity(),
                    ]
                )
            )
        mid = down_dims[-1]
        self.mid = nn.ModuleList(
            [
                FiLMResidualBlock(mid, mid, cond_dim, kernel_size, n_groups),
                FiLMResidualBlock(mid, mid, cond_dim, kernel_size, n_groups),
            ]
        )
        self.up = nn.ModuleList()
        reversed_dims = list(reversed(down_dims))
        for w_in, w_out in zip(reversed_dims[:-1], reversed_dims[1:], strict=True):
            self.up.append(
                nn.ModuleList(
                    [
                        FiLMResidualBlock(w_in * 2, w_out, cond_dim, kernel_size, n_groups),
                        FiLMResidualBlock(w_out, w_out, cond_dim, kernel_size, n_groups),
                        nn.ConvTranspose1d(w_out, w_out, 4, 2, 1),
                    ]
                )
            )
        self.final = nn.Sequential(
            Conv1dBlock(down_dims[0], down_dims[0], kernel_size, n_groups),
            nn.Conv1d(down_dims[0], input_dim, 1),
        )
        self.downsamples = len(down_dims) - 1

    def forward(
        self, sample: torch.Tensor, timestep: torch.Tensor, global_cond: torch.Tensor
    ) -> torch.Tensor:
        """sample [B, H, input_dim], timestep [B], global_cond [B, D] -> [B, H, input_dim]."""
        if not torch.jit.is_tracing() and sample.shape[1] % (2**self.downsamples):
            raise ValueError(
                f"horizon {sample.shape[1]} must be divisible by {2**self.downsamples} "
                f"for a UNet with {self.downsamples + 1} levels"
            )
        cond = torch.cat([self.time_embedding(timestep), global_cond], dim=-1)
        x = sample.transpose(1, 2)
        skips = []
        for block1, block2, downsample in self.down:
            x = block2(block1(x, cond), cond)
            skips.append(x)
            x = downsample(x)
        for block in self.mid:
            x = block(x, cond)
        for block1, block2, upsample in self.up:
            x = torch.cat([x, skips.pop()], dim=1)
            x = upsample(block2(block1(x, cond), cond))
        return self.final(x).transpose(1, 2)
