"""A block-triangular denoiser over y = [x | z]: the actions' output never sees the beliefs."""

import torch
from torch import nn


class ActionThenBeliefDenoiser(nn.Module):
    """eps/velocity of [B, H, action_dim + J]: `action_net` on the action channels alone (as the
    action-only baseline), `belief_net` on the belief channels conditioned on the observation
    and the whole noisy action chunk. One reverse process then samples p(x | o) p(z | x, o):
    the beliefs follow the sampled actions, and a sampled belief cannot steer the actions.
    `action_cond_dim`: the actions' backbone reads global_cond[:, :action_cond_dim] and the
    beliefs' the rest (two observation encoders); None: both read all of it (one encoder)."""

    def __init__(self, action_net: nn.Module, belief_net: nn.Module, action_dim: int,
                 action_cond_dim: int | None = None):
        super().__init__()
        self.action_net, self.belief_net, self.action_dim = action_net, belief_net, action_dim
        self.action_cond_dim = action_cond_dim

    def forward(
        self, sample: torch.Tensor, timestep: torch.Tensor, global_cond: torch.Tensor
    ) -> torch.Tensor:
        actions, beliefs = sample[..., : self.action_dim], sample[..., self.action_dim :]
        action_cond, belief_cond = global_cond, global_cond
        if self.action_cond_dim is not None:
            action_cond = global_cond[:, : self.action_cond_dim]
            belief_cond = global_cond[:, self.action_cond_dim :]
        action_out = self.action_net(actions, timestep, action_cond)
        belief_cond = torch.cat([belief_cond, actions.flatten(1)], dim=-1)
        return torch.cat([action_out, self.belief_net(beliefs, timestep, belief_cond)], dim=-1)
