"""The four approaches, built from the same parts so that only the modelling target differs.

All work in normalised units: actions in [-1, 1], predicate labels in {0, 1}. Generated
predicate channels use {-1, +1} and map back to beliefs in [0, 1].
"""

import torch
import torch.nn.functional as F
from torch import nn

from pacts_core.data.normalize import labels_to_signed, signed_to_beliefs
from pacts_core.models.configs import (
    ActionOnlyConfig,
    CFMConfig,
    DDPMConfig,
    MlpConfig,
    MultiTaskConfig,
    PactsConfig,
    PolicyConfig,
    PredicateOnlyConfig,
    TransformerConfig,
    UnetConfig,
)
from pacts_core.models.encoders import ObservationEncoder
from pacts_core.models.factored import ActionThenBeliefDenoiser
from pacts_core.models.heads import PredicateHead
from pacts_core.models.mlp import ConditionalMlp
from pacts_core.models.objectives import CFMObjective, DDPMObjective
from pacts_core.models.transformer import TimeTokenTransformer
from pacts_core.models.unet1d import ConditionalUnet1D

Batch = dict[str, torch.Tensor]


def build_encoder(config: PolicyConfig) -> ObservationEncoder:
    obs = config.observation
    return ObservationEncoder(
        state_dim=obs.state_dim,
        n_obs_steps=obs.n_obs_steps,
        state_hidden_dims=obs.state_hidden_dims,
        state_feature_dim=obs.state_feature_dim,
        image_shape=obs.image_shape,
        crop_shape=obs.crop_shape,
        image_feature_dim=obs.image_feature_dim,
    )


def build_backbone(config: PolicyConfig, input_dim: int, cond_dim: int) -> nn.Module:
    b = config.backbone
    if isinstance(b, UnetConfig):
        return ConditionalUnet1D(
            input_dim=input_dim,
            global_cond_dim=cond_dim,
            diffusion_step_embed_dim=b.diffusion_step_embed_dim,
            down_dims=b.down_dims,
            kernel_size=b.kernel_size,
            n_groups=b.n_groups,
        )
    if isinstance(b, TransformerConfig):
        return TimeTokenTransformer(
            input_dim=input_dim,
            global_cond_dim=cond_dim,
            horizon=config.horizon,
            n_layer=b.n_layer,
            n_head=b.n_head,
            n_emb=b.n_emb,
            dropout=b.dropout,
        )
    if isinstance(b, MlpConfig):
        return ConditionalMlp(
            input_dim=input_dim,
            global_cond_dim=cond_dim,
            horizon=config.horizon,
            width=b.width,
            n_blocks=b.n_blocks,
            diffusion_step_embed_dim=b.diffusion_step_embed_dim,
        )
    raise TypeError(f"unknown backbone config {type(b).__name__}")


def build_objective(config: PolicyConfig) -> DDPMObjective | CFMObjective:
    o = config.objective
    if isinstance(o, DDPMConfig):
        return DDPMObjective(
            num_train_steps=o.num_train_steps,
            num_inference_steps=o.num_inference_steps,
            beta_schedule=o.beta_schedule,
            sampler=o.sampler,
            clip_sample=o.clip_sample,
            prediction_type=o.prediction_type,
        )
    if isinstance(o, CFMConfig):
        return CFMObjective(
            num_inference_steps=o.num_inference_steps, beta_a=o.beta_a, beta_b=o.beta_b
        )
    raise TypeError(f"unknown objective config {type(o).__name__}")


def loss_weights(batch: Batch, per_element: torch.Tensor, action_dim: int) -> torch.Tensor:
    """1/0 like the [B, H, C] loss over [actions | predicates]: rows marked `action_is_pad` give
    their action channels no loss, rows marked `predicates_is_pad` their predicate channels."""
    weight = torch.ones_like(per_element)
    if "action_is_pad" in batch and action_dim:
        weight[..., :action_dim] = (~batch["action_is_pad"]).float()[..., None]
    if "predicates_is_pad" in batch and per_element.shape[-1] > action_dim:
        weight[..., action_dim:] = (~batch["predicates_is_pad"]).float()[..., None]
    return weight


def masked_mean(values: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    return (values * weight).sum() / weight.sum().clamp(min=1.0)


def predicate_bce(logits: torch.Tensor, batch: Batch) -> torch.Tensor:
    """The belief heads' BCE, without the rows marked `predicates_is_pad`."""
    per_element = F.binary_cross_entropy_with_logits(
        logits, batch["predicates"], reduction="none"
    )
    return masked_mean(per_element, loss_weights(batch, per_element, 0))


class Policy(nn.Module):
    """Common interface: `compute_loss(batch) -> (loss, info)`, `sample(...) -> (x, beliefs)`."""

    has_actions = True
    has_beliefs = True

    def __init__(self, config: PolicyConfig):
        super().__init__()
        config.check_shapes()
        self.config = config
        self.encoder = build_encoder(config)
        self.cond_dim = self.encoder.output_dim  # width of what `encode` gives the backbone

    def forward(self, batch: Batch) -> tuple[torch.Tensor, dict[str, float]]:
        """The training loss, as forward so that DistributedDataParallel syncs its gradients."""
        return self.compute_loss(batch)

    def encode(self, batch: Batch) -> torch.Tensor:
        return self.encoder(batch["state"], batch.get("images"))

    def set_inference_steps(self, steps: int) -> None:
        """Re-creates the sampler with another number of steps (weights are unaffected)."""
        kind = type(self.config.objective)
        fields = {**vars(self.config.objective), "num_inference_steps": steps}
        self.config.objective = kind(**fields)
        self.objective = build_objective(self.config)


class GenerativePolicy(Policy):
    """PACTS (joint y = [x | z]) or, with predicates off, the action-only baseline."""

    def __init__(self, config: PactsConfig | ActionOnlyConfig):
        super().__init__(config)
        self.has_beliefs = isinstance(config, PactsConfig)
        self.action_dim = config.action_dim
        self.num_predicates = len(config.predicate_names) if self.has_beliefs else 0
        self.channels = self.action_dim + self.num_predicates
        cond_dim = self.encoder.output_dim
        self.belief_encoder = None
        if self.has_beliefs and config.beliefs_follow_actions:
            if config.belief_encoder:
                self.belief_encoder = build_encoder(config)
                self.cond_dim += self.belief_encoder.output_dim
            self.backbone = ActionThenBeliefDenoiser(
                build_backbone(config, self.action_dim, cond_dim),
                build_backbone(config, self.num_predicates,
                               cond_dim + config.horizon * self.action_dim),
                self.action_dim,
                action_cond_dim=cond_dim if config.belief_encoder else None,
            )
        else:
            self.backbone = build_backbone(config, self.channels, cond_dim)
        self.objective = build_objective(config)

    def encode(self, batch: Batch) -> torch.Tensor:
        """The observation features; with a belief encoder, [actions' | beliefs'] features."""
        cond = super().encode(batch)
        if self.belief_encoder is None:
            return cond
        return torch.cat([cond, self.belief_encoder(batch["state"], batch.get("images"))], -1)

    def compute_loss(self, batch: Batch) -> tuple[torch.Tensor, dict[str, float]]:
        parts = [batch["action"]]
        if self.has_beliefs:
            parts.append(labels_to_signed(batch["predicates"]))
        y0 = torch.cat(parts, dim=-1)
        per_element = self.objective.loss(self.backbone, y0, self.encode(batch))
        weight = loss_weights(batch, per_element, self.action_dim)
        loss = masked_mean(per_element, weight)
        info = {
            "loss": loss.item(),
            "action_loss": masked_mean(
                per_element[..., : self.action_dim], weight[..., : self.action_dim]
            ).item(),
        }
        if self.has_beliefs:
            info["predicate_loss"] = masked_mean(
                per_element[..., self.action_dim :], weight[..., self.action_dim :]
            ).item()
        return loss, info

    def sample(
        self, batch: Batch, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        cond = self.encode(batch)
        shape = (cond.shape[0], self.config.horizon, self.channels)
        y = self.objective.sample(self.backbone, cond, shape, generator)
        actions = y[..., : self.action_dim]
        if not self.has_beliefs:
            return actions, None
        return actions, signed_to_beliefs(y[..., self.action_dim :])


class PredicateOnlyPolicy(Policy):
    """Discriminative baseline p(z | o): BCE over the belief trajectory."""

    has_actions = False

    def __init__(self, config: PredicateOnlyConfig):
        super().__init__(config)
        self.head = PredicateHead(
            self.encoder.output_dim,
            config.horizon,
            len(config.predicate_names),
            config.head_hidden_dims,
        )

    def compute_loss(self, batch: Batch) -> tuple[torch.Tensor, dict[str, float]]:
        loss = predicate_bce(self.head(self.encode(batch)), batch)
        return loss, {"loss": loss.item(), "predicate_loss": loss.item()}

    def sample(
        self, batch: Batch, generator: torch.Generator | None = None
    ) -> tuple[None, torch.Tensor]:
        return None, torch.sigmoid(self.head(self.encode(batch)))


class MultiTaskPolicy(Policy):
    """Shared encoder; generative action head and BCE predicate head, independent at sampling."""

    def __init__(self, config: MultiTaskConfig):
        super().__init__(config)
        self.action_dim = self.channels = config.action_dim
        self.backbone = build_backbone(config, self.action_dim, self.encoder.output_dim)
        self.objective = build_objective(config)
        self.head = PredicateHead(
            self.encoder.output_dim,
            config.horizon,
            len(config.predicate_names),
            config.head_hidden_dims,
        )

    def compute_loss(self, batch: Batch) -> tuple[torch.Tensor, dict[str, float]]:
        cond = self.encode(batch)
        per_element = self.objective.loss(self.backbone, batch["action"], cond)
        action_loss = masked_mean(
            per_element, loss_weights(batch, per_element, self.action_dim)
        )
        predicate_loss = predicate_bce(self.head(cond), batch)
        loss = action_loss + self.config.predicate_loss_weight * predicate_loss
        return loss, {
            "loss": loss.item(),
            "action_loss": action_loss.item(),
            "predicate_loss": predicate_loss.item(),
        }

    def sample(
        self, batch: Batch, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        cond = self.encode(batch)
        shape = (cond.shape[0], self.config.horizon, self.action_dim)
        actions = self.objective.sample(self.backbone, cond, shape, generator)
        return actions, torch.sigmoid(self.head(cond))


def make_policy(config: PolicyConfig) -> Policy:
    if isinstance(config, PactsConfig | ActionOnlyConfig):
        return GenerativePolicy(config)
    if isinstance(config, PredicateOnlyConfig):
        return PredicateOnlyPolicy(config)
    if isinstance(config, MultiTaskConfig):
        return MultiTaskPolicy(config)
    raise TypeError(f"unknown policy config {type(config).__name__}")
