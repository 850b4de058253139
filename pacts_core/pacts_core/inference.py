"""The inference API of skill nodes and evaluation: `load_policy(path)`, `policy.sample(obs)`."""

from pathlib import Path

import numpy as np
import torch

from pacts_core.checkpoint import CheckpointError, read_checkpoint
from pacts_core.data.normalize import MinMaxNormalizer
from pacts_core.data.transforms import Representation, RepresentationError
from pacts_core.models.configs import PolicyConfig
from pacts_core.models.policies import Policy, make_policy


class ObservationError(ValueError):
    """An observation the policy refuses: wrong shape, wrong type, NaN or inf."""


class SkillPolicy:
    """A trained policy in environment units, with the metadata its checkpoint carries."""

    def __init__(
        self,
        policy: Policy,
        state_normalizer: MinMaxNormalizer,
        action_normalizer: MinMaxNormalizer | None,
        metadata: dict,
        representation: Representation | None = None,
    ):
        self.policy = policy.eval()
        self.config = policy.config
        self.state_normalizer = state_normalizer
        self.action_normalizer = action_normalizer
        self.skill: str = metadata.get("skill", "")
        self.state_names: list[str] = list(metadata.get("state_names", []))
        self.action_names: list[str] = list(metadata.get("action_names", []))
        self.predicate_names: list[str] = list(self.config.predicate_names)
        self.horizon = self.config.horizon
        self.n_obs_steps = self.config.observation.n_obs_steps
        self.representation = representation or Representation(
            self.state_names, self.config.action_dim
        )
        # The environment's state size: what callers pass (the network may see more channels).
        self.state_dim = (
            self.config.observation.state_dim
            if self.representation.is_identity
            else len(self.representation.state_names)
        )
        self.image_shape = self.config.observation.image_shape
        self.belief_samples = 1  # joint samples per call whose beliefs are averaged

    @property
    def device(self) -> torch.device:
        return next(self.policy.parameters()).device

    def set_sampler_steps(self, steps: int) -> None:
        self.policy.set_inference_steps(steps)

    def set_belief_samples(self, samples: int) -> None:
        """Each call draws `samples` joint samples in one batch: the beliefs are their mean (a
        Monte-Carlo estimate of each atom's probability), the actions the first sample's."""
        if samples < 1:
            raise ValueError(f"belief_samples must be >= 1, got {samples}")
        self.belief_samples = samples

    def compile(self, mode: str = "trace", warm_up: int = 0) -> None:
        """Speeds up sampling: 'trace' freezes the backbone with TorchScript (cheap, ~1.5-2x at
        batch 1 here); 'inductor' uses torch.compile (slow to warm up). The compiled backbone
        is run `warm_up` times before it replaces the eager one, so a caller may keep
        sampling from another thread meanwhile and never pays TorchScript's first calls."""
        backbone = getattr(self.policy, "backbone", None)
        if backbone is None:
            return
        device = self.device
        example = (
            torch.zeros(1, self.horizon, self.policy.channels, device=device),
            torch.zeros(1, dtype=torch.long, device=device),
            torch.zeros(1, self.policy.cond_dim, device=device),
        )
        if mode == "inductor":
            compiled = torch.compile(backbone)
        elif mode == "trace":
            with torch.inference_mode():
                # check_trace re-runs and compares the trace (half its cost); a test does that.
                traced = torch.jit.trace(backbone.eval(), example, check_trace=False)
                compiled = torch.jit.freeze(traced)
        else:
            raise ValueError(f"compile mode must be 'trace' or 'inductor', got {mode!r}")
        with torch.inference_mode():
            for _ in range(warm_up):
                compiled(*example)
        self.policy.backbone = compiled

    def check_observation(self, state: np.ndarray, images: np.ndarray | None) -> None:
        expected = (self.n_obs_steps, self.state_dim)
        if state.ndim not in (2, 3) or state.shape[-2:] != expected:
            raise ObservationError(
                f"state history must have shape {expected} or (batch, *{expected}), "
                f"got {tuple(state.shape)}"
            )
        if not np.all(np.isfinite(state)):
            raise ObservationError("state history contains NaN or inf")
        if self.image_shape is not None:
            if images is None:
                raise ObservationError(f"skill '{self.skill}' needs camera images; none given")
            want = (self.n_obs_steps, *self.image_shape, 3)
            if images.shape[-4:] != want or images.ndim != state.ndim + 2:
                raise ObservationError(
                    f"images must have shape {want} per sample, got {tuple(images.shape)}"
                )

    @torch.inference_mode()
    def sample(
        self, state: np.ndarray, images: np.ndarray | None = None, seed: int | None = None
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """state [n_obs, state_dim] (or [B, n_obs, state_dim]) in env units ->
        (actions [H, d_a] in env units, beliefs [H, J] in [0, 1]); batched in, batched out.
        Either output is None for an approach that does not model it."""
        state = np.asarray(state, dtype=np.float32)
        if images is not None:
            images = np.asarray(images)
        self.check_observation(state, images)
        single = state.ndim == 2
        if single:
            state, images = state[None], None if images is None else images[None]
        n = self.belief_samples if self.policy.has_beliefs else 1
        if n > 1:  # copies of one observation lie next to each other: [o0, o0, .., o1, o1, ..]
            state = np.repeat(state, n, axis=0)
            images = None if images is None else np.repeat(images, n, axis=0)
        device = self.device
        features = torch.from_numpy(self.representation.state_features(state)).to(device)
        batch = {"state": self.state_normalizer.normalize(features)}
        if images is not None:
            batch["images"] = torch.from_numpy(images).to(device)
        # Noise from a CPU generator: a seed gives the same samples on every device.
        generator = torch.Generator().manual_seed(seed) if seed is not None else None
        actions, beliefs = self.policy.sample(batch, generator)
        if actions is not None:
            actions = self.action_normalizer.unnormalize(actions[::n]).cpu().numpy()
            actions = self.representation.decode_actions(actions, state[::n, -1])
            actions = actions[0] if single else actions
        if beliefs is not None:
            beliefs = beliefs.cpu().numpy()
            if n > 1:
                beliefs = beliefs.reshape(-1, n, *beliefs.shape[1:]).mean(1)
            beliefs = beliefs[0] if single else beliefs
        return actions, beliefs


def build_from_checkpoint(data: dict) -> tuple[Policy, MinMaxNormalizer, MinMaxNormalizer | None]:
    try:
        config = PolicyConfig.from_dict(data["config"]["policy"])
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint config is invalid: {exc}") from None
    policy = make_policy(config)
    try:
        policy.load_state_dict(data["weights"])
    except RuntimeError as exc:
        raise CheckpointError(f"checkpoint weights do not fit its config: {exc}") from None
    normalizers = data["normalizers"]
    state = MinMaxNormalizer.from_state_dict(normalizers, "state")
    action = (
        MinMaxNormalizer.from_state_dict(normalizers, "action") if config.needs_actions else None
    )
    return policy, state, action


def load_policy(path: str | Path, device: str = "cpu", compile: str | None = None) -> SkillPolicy:
    """Loads a checkpoint directory; raises CheckpointError naming what is missing or corrupt."""
    data = read_checkpoint(path)
    policy, state, action = build_from_checkpoint(data)
    metadata = data["config"]
    try:
        representation = Representation.from_dict(
            metadata.get("representation"),
            list(metadata.get("state_names", [])),
            policy.config.action_dim,
        )
    except RepresentationError as exc:
        raise CheckpointError(f"{path}: representation does not fit its metadata: {exc}") from None
    skill_policy = SkillPolicy(policy.to(device), state, action, metadata, representation)
    if compile is not None:
        skill_policy.compile(compile)
    return skill_policy
