"""A discriminative head that predicts predicate logits over the horizon from the condition."""

import torch
from torch import nn


class PredicateHead(nn.Module):
    """MLP: global condition [B, D] -> logits [B, H, J]."""

    def __init__(
        self,
        cond_dim: int,
        horizon: int,
        num_predicates: int,
        hidden_dims: tuple[int, ...] = (256, 256),
    ):
        super().__init__()
        layers: list[nn.Module] = []
        width = cond_dim
        for hidden in hidden_dims:
            layers += [nn.Linear(width, hidden), nn.SiLU()]
            width = hidden
        layers.append(nn.Linear(width, horizon * num_predicates))
        self.net = nn.Sequential(*layers)
        self.horizon, self.num_predicates = horizon, num_predicates

    def forward(self, cond: torch.Tensor) -> torch.Tensor:
        return self.net(cond).reshape(-1, self.horizon, self.num_predicates)
