"""Typed, validated configurations: one per backbone, objective and approach.

Shapes (state_dim, action_dim, predicate names) come from the dataset at training time; the
rest is chosen by the user. Every config round-trips through plain JSON (`to_dict`/`from_dict`).
"""

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar


def _positive(owner: str, **values: int | float) -> None:
    for name, value in values.items():
        if value <= 0:
            raise ValueError(f"{owner}.{name} must be > 0, got {value}")


@dataclass
class UnetConfig:
    """Temporal 1D-conv UNet with FiLM conditioning (Diffusion Policy's backbone)."""

    down_dims: tuple[int, ...] = (32, 64, 128)
    """Channel widths of the levels; the horizon must be divisible by 2**(len - 1)."""
    kernel_size: int = 5
    """Temporal kernel size of every conv."""
    n_groups: int = 8
    """GroupNorm groups; must divide every width."""
    diffusion_step_embed_dim: int = 128
    """Width of the time embedding."""
    kind: ClassVar[str] = "unet"

    def __post_init__(self):
        self.down_dims = tuple(self.down_dims)
        if not self.down_dims:
            raise ValueError("UnetConfig.down_dims must not be empty")
        _positive(
            "UnetConfig",
            kernel_size=self.kernel_size,
            n_groups=self.n_groups,
            diffusion_step_embed_dim=self.diffusion_step_embed_dim,
        )
        if self.kernel_size % 2 == 0:
            raise ValueError(f"UnetConfig.kernel_size must be odd, got {self.kernel_size}")
        for width in self.down_dims:
            if width % self.n_groups:
                raise ValueError(
                    f"UnetConfig: width {width} not divisible by n_groups {self.n_groups}"
                )


@dataclass
class TransformerConfig:
    """Transformer over the H time steps as tokens, observation as cross-attention memory."""

    n_layer: int = 4
    """Decoder layers."""
    n_head: int = 4
    """Attention heads; must divide n_emb."""
    n_emb: int = 128
    """Token width."""
    dropout: float = 0.0
    """Dropout inside attention and feed-forward blocks."""
    kind: ClassVar[str] = "transformer"

    def __post_init__(self):
        _positive("TransformerConfig", n_layer=self.n_layer, n_head=self.n_head, n_emb=self.n_emb)
        if self.n_emb % self.n_head:
            raise ValueError(
                f"TransformerConfig.n_emb {self.n_emb} not divisible by n_head {self.n_head}"
            )
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"TransformerConfig.dropout must be in [0, 1), got {self.dropout}")


@dataclass
class MlpConfig:
    """Residual MLP over the flattened trajectory with FiLM conditioning (for low-dim state)."""

    width: int = 512
    """Width of every residual block."""
    n_blocks: int = 3
    """Residual blocks."""
    diffusion_step_embed_dim: int = 128
    """Width of the time embedding."""
    kind: ClassVar[str] = "mlp"

    def __post_init__(self):
        _positive("MlpConfig", width=self.width, n_blocks=self.n_blocks,
                  diffusion_step_embed_dim=self.diffusion_step_embed_dim)


@dataclass
class DDPMConfig:
    """Denoising diffusion: noise prediction, squared-cosine schedule, DDIM sampling by default."""

    num_train_steps: int = 100
    """Diffusion steps in training."""
    num_inference_steps: int = 8
    """Sampler steps at inference (DDIM: few; DDPM: as many as train steps)."""
    beta_schedule: str = "squaredcos_cap_v2"
    """diffusers beta schedule name."""
    sampler: str = "ddim"
    """'ddim' (fast, deterministic) or 'ddpm' (ancestral, the Diffusion Policy default)."""
    clip_sample: bool = True
    """Clip the predicted clean sample to [-1, 1]."""
    prediction_type: str = "epsilon"
    """What the network predicts: 'epsilon' (the noise) or 'sample' (the clean trajectory)."""
    kind: ClassVar[str] = "ddpm"

    def __post_init__(self):
        _positive(
            "DDPMConfig",
            num_train_steps=self.num_train_steps,
            num_inference_steps=self.num_inference_steps,
        )
        if self.sampler not in ("ddim", "ddpm"):
            raise ValueError(f"DDPMConfig.sampler must be 'ddim' or 'ddpm', got {self.sampler!r}")
        if self.prediction_type not in ("epsilon", "sample"):
            raise ValueError(f"DDPMConfig.prediction_type must be 'epsilon' or 'sample', got "
                             f"{self.prediction_type!r}")
        if self.num_inference_steps > self.num_train_steps:
            raise ValueError("DDPMConfig.num_inference_steps must be <= num_train_steps")


@dataclass
class CFMConfig:
    """Conditional flow matching with Beta-shaped time sampling and an Euler integrator."""

    num_inference_steps: int = 8
    """Euler steps from tau = 1 (noise) to tau = 0."""
    beta_a: float = 1.5
    """Alpha of the Beta time distribution."""
    beta_b: float = 1.0
    """Beta of the Beta time distribution."""
    kind: ClassVar[str] = "cfm"

    def __post_init__(self):
        _positive(
            "CFMConfig",
            num_inference_steps=self.num_inference_steps,
            beta_a=self.beta_a,
            beta_b=self.beta_b,
        )


@dataclass
class ObservationConfig:
    """What the policy observes and how it is encoded."""

    state_dim: int = 0
    """Low-dim state size (filled from the dataset)."""
    n_obs_steps: int = 2
    """Observation history length."""
    state_hidden_dims: tuple[int, ...] = (256,)
    """Hidden widths of the state MLP."""
    state_feature_dim: int = 64
    """State feature width per history step."""
    image_shape: tuple[int, int] | None = None
    """(H, W) of camera images; None for state-only policies."""
    crop_shape: tuple[int, int] = (84, 84)
    """Random crop in training, centre crop at eval."""
    image_feature_dim: int = 64
    """Image feature width per history step."""

    def __post_init__(self):
        self.state_hidden_dims = tuple(self.state_hidden_dims)
        self.crop_shape = tuple(self.crop_shape)
        if self.image_shape is not None:
            self.image_shape = tuple(self.image_shape)
        if self.state_dim < 0:
            raise ValueError(f"ObservationConfig.state_dim must be >= 0, got {self.state_dim}")
        _positive(
            "ObservationConfig",
            n_obs_steps=self.n_obs_steps,
            state_feature_dim=self.state_feature_dim,
        )


BACKBONES = {c.kind: c for c in (UnetConfig, TransformerConfig, MlpConfig)}
OBJECTIVES = {c.kind: c for c in (DDPMConfig, CFMConfig)}


@dataclass
class PolicyConfig:
    """Fields every approach shares."""

    horizon: int = 16
    """Length H of the action chunk and the belief trajectory."""
    action_dim: int = 0
    """Action size (filled from the dataset)."""
    predicate_names: tuple[str, ...] = ()
    """Ground atoms modelled, in PDDL syntax (filled from the dataset)."""
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    """Observation encoding."""
    backbone: UnetConfig | TransformerConfig | MlpConfig = field(default_factory=UnetConfig)
    """Generative network."""
    objective: DDPMConfig | CFMConfig = field(default_factory=DDPMConfig)
    """Generative objective and sampler."""
    approach: ClassVar[str] = ""
    needs_actions: ClassVar[bool] = True
    needs_predicates: ClassVar[bool] = True

    def __post_init__(self):
        self.predicate_names = tuple(self.predicate_names)
        _positive(type(self).__name__, horizon=self.horizon)
        if isinstance(self.backbone, UnetConfig):
            levels = 2 ** (len(self.backbone.down_dims) - 1)
            if self.horizon % levels:
                raise ValueError(
                    f"horizon {self.horizon} must be divisible by {levels} for "
                    f"UNet down_dims {self.backbone.down_dims}"
                )

    def check_shapes(self) -> None:
        """Raises unless the dataset-derived shapes are filled in."""
        if self.observation.state_dim <= 0:
            raise ValueError(f"{type(self).__name__}: observation.state_dim is not set")
        if self.needs_actions and self.action_dim <= 0:
            raise ValueError(f"{type(self).__name__}: action_dim is not set")
        if self.needs_predicates and not self.predicate_names:
            raise ValueError(f"{type(self).__name__}: predicate_names is empty")

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["approach"] = self.approach
        data["backbone"]["kind"] = self.backbone.kind
        data["objective"]["kind"] = self.objective.kind
        return data

    @staticmethod
    def from_dict(data: dict[str, Any]) -> "PolicyConfig":
        data = dict(data)
        approach = data.pop("approach", None)
        if approach not in APPROACHES:
            raise ValueError(f"unknown approach {approach!r}; expected one of {sorted(APPROACHES)}")
        backbone = dict(data.pop("backbone", {}))
        objective = dict(data.pop("objective", {}))
        backbone_kind, objective_kind = backbone.pop("kind", "unet"), objective.pop("kind", "ddpm")
        if backbone_kind not in BACKBONES:
            raise ValueError(
                f"unknown backbone {backbone_kind!r}; expected one of {sorted(BACKBONES)}"
            )
        if objective_kind not in OBJECTIVES:
            raise ValueError(
                f"unknown objective {objective_kind!r}; expected one of {sorted(OBJECTIVES)}"
            )
        cls = APPROACHES[approach]
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown {cls.__name__} fields: {sorted(unknown)}")
        return cls(
            **{k: v for k, v in data.items() if k != "observation"},
            observation=ObservationConfig(**data.get("observation", {})),
            backbone=BACKBONES[backbone_kind](**backbone),
            objective=OBJECTIVES[objective_kind](**objective),
        )


@dataclass
class PactsConfig(PolicyConfig):
    """PACTS: one generative model of y = [actions | predicate beliefs]."""

    beliefs_follow_actions: bool = False
    """Denoise the actions with a backbone that never sees the belief channels and the beliefs
    with a second one (same kind) conditioned on the noisy action chunk: p(x | o) p(z | x, o) in
    one reverse process. False: one backbone over the whole of y (the paper's)."""
    belief_encoder: bool = False
    """With beliefs_follow_actions: the beliefs' backbone reads the observation through an
    encoder of its own, so the belief loss never shapes the actions' features."""
    approach: ClassVar[str] = "pacts"

    def __post_init__(self):
        super().__post_init__()
        if not isinstance(self.beliefs_follow_actions, bool):
            raise ValueError(f"PactsConfig.beliefs_follow_actions must be true or false, got "
                             f"{self.beliefs_follow_actions!r}")
        if not isinstance(self.belief_encoder, bool):
            raise ValueError(f"PactsConfig.belief_encoder must be true or false, got "
                             f"{self.belief_encoder!r}")
        if self.belief_encoder and not self.beliefs_follow_actions:
            raise ValueError("PactsConfig.belief_encoder needs beliefs_follow_actions: true (one "
                             "backbone over [actions | beliefs] has one conditioning)")


@dataclass
class ActionOnlyConfig(PolicyConfig):
    """Baseline: a generative model of the actions alone, p(x | o)."""

    approach: ClassVar[str] = "action_only"
    needs_predicates: ClassVar[bool] = False


@dataclass
class PredicateOnlyConfig(PolicyConfig):
    """Baseline: a discriminative (BCE) predictor of the belief trajectory, p(z | o)."""

    head_hidden_dims: tuple[int, ...] = (256, 256)
    """Hidden widths of the predicate MLP head."""
    approach: ClassVar[str] = "predicate_only"
    needs_actions: ClassVar[bool] = False

    def __post_init__(self):
        super().__post_init__()
        self.head_hidden_dims = tuple(self.head_hidden_dims)


@dataclass
class MultiTaskConfig(PolicyConfig):
    """Baseline: shared encoder, generative action head + BCE predicate head, summed losses."""

    head_hidden_dims: tuple[int, ...] = (256, 256)
    """Hidden widths of the predicate MLP head."""
    predicate_loss_weight: float = 1.0
    """Weight of the BCE term in the summed loss."""
    approach: ClassVar[str] = "multitask"

    def __post_init__(self):
        super().__post_init__()
        self.head_hidden_dims = tuple(self.head_hidden_dims)
        if self.predicate_loss_weight < 0:
            raise ValueError("MultiTaskConfig.predicate_loss_weight must be >= 0")


APPROACHES: dict[str, type[PolicyConfig]] = {
    c.approach: c for c in (PactsConfig, ActionOnlyConfig, PredicateOnlyConfig, MultiTaskConfig)
}
