"""The one home of the generative objectives and their samplers (DDPM/DDIM and flow matching).

Every policy trains and samples through these, so a sampler is never copied per policy.
"""

from typing import Protocol

import torch
import torch.nn.functional as F
from diffusers import DDIMScheduler, DDPMScheduler


class DenoisingNetwork(Protocol):
    def __call__(
        self, sample: torch.Tensor, timestep: torch.Tensor, global_cond: torch.Tensor
    ) -> torch.Tensor: ...


def initial_noise(
    shape: tuple[int, ...], cond: torch.Tensor, generator: torch.Generator | None
) -> torch.Tensor:
    """Noise drawn on the generator's device (a CPU generator seeds a GPU model alike)."""
    device = generator.device if generator is not None else cond.device
    return torch.randn(shape, generator=generator, device=device, dtype=cond.dtype).to(cond.device)


class DDPMObjective:
    """Denoising diffusion with a squared-cosine schedule: the network predicts the noise
    ("epsilon") or the clean sample ("sample"); DDIM ("trailing") or full DDPM sampling."""

    def __init__(
        self,
        num_train_steps: int = 100,
        num_inference_steps: int = 8,
        beta_schedule: str = "squaredcos_cap_v2",
        sampler: str = "ddim",
        clip_sample: bool = True,
        prediction_type: str = "epsilon",
    ):
        if sampler not in ("ddim", "ddpm"):
            raise ValueError(f"sampler must be 'ddim' or 'ddpm', got {sampler!r}")
        if prediction_type not in ("epsilon", "sample"):
            raise ValueError(f"prediction_type must be 'epsilon' or 'sample', got "
                             f"{prediction_type!r}")
        self.prediction_type = prediction_type
        self.train_scheduler = DDPMScheduler(
            num_train_timesteps=num_train_steps,
            beta_schedule=beta_schedule,
            clip_sample=clip_sample,
            prediction_type=prediction_type,
        )
        if sampler == "ddim":
            # "trailing" spacing starts sampling at the last train step, where the noise is pure.
            self.sample_scheduler = DDIMScheduler(
                num_train_timesteps=num_train_steps,
                beta_schedule=beta_schedule,
                clip_sample=clip_sample,
                prediction_type=prediction_type,
                timestep_spacing="trailing",
                set_alpha_to_one=True,
            )
        else:
            self.sample_scheduler = DDPMScheduler(
                num_train_timesteps=num_train_steps,
                beta_schedule=beta_schedule,
                clip_sample=clip_sample,
                prediction_type=prediction_type,
            )
        self.sample_scheduler.set_timesteps(num_inference_steps)
        self.num_train_steps = num_train_steps
        self.num_inference_steps = num_inference_steps

    def loss(self, net: DenoisingNetwork, y0: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """Per-element squared error of the predicted noise (or clean sample), [B, H, C]."""
        noise = torch.randn_like(y0)
        steps = torch.randint(0, self.num_train_steps, (y0.shape[0],), device=y0.device)
        noisy = self.train_scheduler.add_noise(y0, noise, steps)
        target = noise if self.prediction_type == "epsilon" else y0
        return F.mse_loss(net(noisy, steps, cond), target, reduction="none")

    @torch.no_grad()
    def sample(
        self,
        net: DenoisingNetwork,
        cond: torch.Tensor,
        shape: tuple[int, ...],
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        y = initial_noise(shape, cond, generator)
        scheduler = self.sample_scheduler
        for t in scheduler.timesteps:
            steps = torch.full((shape[0],), int(t), device=cond.device, dtype=torch.long)
            y = scheduler.step(net(y, steps, cond), t, y, generator=generator).prev_sample
        return y


class CFMObjective:
    """Conditional flow matching: y_tau = tau*eps + (1-tau)*y0, velocity eps - y0, Euler 1 -> 0."""

    time_scale = 1000.0  # puts tau on the same embedding scale as DDPM step indices

    def __init__(
        self,
        num_inference_steps: int = 8,
        beta_a: float = 1.5,
        beta_b: float = 1.0,
        min_time: float = 0.001,
    ):
        if num_inference_steps < 1:
            raise ValueError(f"num_inference_steps must be >= 1, got {num_inference_steps}")
        self.time_distribution = torch.distributions.Beta(beta_a, beta_b)
        self.num_inference_steps = num_inference_steps
        self.min_time = min_time

    def loss(self, net: DenoisingNetwork, y0: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """Per-element squared error of the predicted velocity, [B, H, C]."""
        noise = torch.randn_like(y0)
        # Beta(1.5, 1) puts more weight near tau = 1 (the noisy end), as pi0 does.
        tau = self.time_distribution.sample((y0.shape[0],)).to(y0.device)
        tau = tau * (1.0 - self.min_time) + self.min_time
        y_tau = tau[:, None, None] * noise + (1.0 - tau[:, None, None]) * y0
        return F.mse_loss(net(y_tau, tau * self.time_scale, cond), noise - y0, reduction="none")

    @torch.no_grad()
    def sample(
        self,
        net: DenoisingNetwork,
        cond: torch.Tensor,
        shape: tuple[int, ...],
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        y = initial_noise(shape, cond, generator)
        dt = 1.0 / self.num_inference_steps
        for i in range(self.num_inference_steps):
            tau = torch.full((shape[0],), 1.0 - i * dt, device=cond.device)
            y = y - dt * net(y, tau * self.time_scale, cond)
        return y
