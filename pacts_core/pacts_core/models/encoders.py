"""Observation encoders: an MLP for low-dim state and a ResNet-18 for camera images."""

import torch
import torch.nn.functional as F
from torch import nn


class MLPStateEncoder(nn.Module):
    """Encodes each low-dim state of the observation history with a shared MLP."""

    def __init__(self, state_dim: int, hidden_dims: tuple[int, ...] = (256,), output_dim: int = 64):
        super().__init__()
        layers: list[nn.Module] = []
        width = state_dim
        for hidden in hidden_dims:
            layers += [nn.Linear(width, hidden), nn.SiLU()]
            width = hidden
        layers.append(nn.Linear(width, output_dim))
        self.net = nn.Sequential(*layers)
        self.output_dim = output_dim

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        """state [B, T, state_dim] -> [B, T, output_dim]."""
        return self.net(state)


class SpatialSoftmax(nn.Module):
    """Turns a feature map into 2D keypoints: the softmax-weighted mean position of each channel."""

    def __init__(self, in_channels: int, num_keypoints: int):
        super().__init__()
        self.project = nn.Conv2d(in_channels, num_keypoints, kernel_size=1)
        self.num_keypoints = num_keypoints

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        maps = self.project(features)
        b, k, h, w = maps.shape
        ys = torch.linspace(-1.0, 1.0, h, device=maps.device, dtype=maps.dtype)
        xs = torch.linspace(-1.0, 1.0, w, device=maps.device, dtype=maps.dtype)
        grid_y, grid_x = torch.meshgrid(ys, xs, indexing="ij")
        attention = F.softmax(maps.reshape(b, k, h * w), dim=-1)
        x = (attention * grid_x.reshape(1, 1, -1)).sum(-1)
        y = (attention * grid_y.reshape(1, 1, -1)).sum(-1)
        return torch.stack([x, y], dim=-1).reshape(b, k * 2)


class _BasicBlock(nn.Module):
    def __init__(self, in_channels: int, out_channels: int, stride: int, groups: int):
        super().__init__()
        self.conv1 = nn.Conv2d(in_channels, out_channels, 3, stride, 1, bias=False)
        self.norm1 = nn.GroupNorm(groups, out_channels)
        self.conv2 = nn.Conv2d(out_channels, out_channels, 3, 1, 1, bias=False)
        self.norm2 = nn.GroupNorm(groups, out_channels)
        self.shortcut = nn.Identity()
        if stride != 1 or in_channels != out_channels:
            self.shortcut = nn.Sequential(
                nn.Conv2d(in_channels, out_channels, 1, stride, bias=False),
                nn.GroupNorm(groups, out_channels),
            )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = F.relu(self.norm1(self.conv1(x)))
        out = self.norm2(self.conv2(out))
        return F.relu(out + self.shortcut(x))


class ResNet18Encoder(nn.Module):
    """ResNet-18 with GroupNorm and spatial-softmax keypoints, as Diffusion Policy's image encoder.

    Written here because torchvision's wheel does not import beside the torch CPU build we pin.
    Images arrive as uint8 or float [B, H, W, 3]; they are cropped to `crop_shape` at random in
    training and at the centre in eval.
    """

    def __init__(
        self,
        image_shape: tuple[int, int] = (96, 96),
        crop_shape: tuple[int, int] = (84, 84),
        num_keypoints: int = 32,
        output_dim: int = 64,
        groups_per_channel: int = 16,
    ):
        super().__init__()
        if crop_shape[0] > image_shape[0] or crop_shape[1] > image_shape[1]:
            raise ValueError(f"crop_shape {crop_shape} is larger than image_shape {image_shape}")
        self.image_shape = tuple(image_shape)
        self.crop_shape = tuple(crop_shape)

        def groups(channels: int) -> int:
            return channels // groups_per_channel

        self.stem = nn.Sequential(
            nn.Conv2d(3, 64, 7, 2, 3, bias=False),
            nn.GroupNorm(groups(64), 64),
            nn.ReLU(),
            nn.MaxPool2d(3, 2, 1),
        )
        stages: list[nn.Module] = []
        width = 64
        for channels, stride in ((64, 1), (128, 2), (256, 2), (512, 2)):
            stages += [
                _BasicBlock(width, channels, stride, groups(channels)),
                _BasicBlock(channels, channels, 1, groups(channels)),
            ]
            width = channels
        self.stages = nn.Sequential(*stages)
        self.keypoints = SpatialSoftmax(512, num_keypoints)
        self.out = nn.Linear(num_keypoints * 2, output_dim)
        self.output_dim = output_dim

    def crop(self, images: torch.Tensor) -> torch.Tensor:
        h, w = images.shape[-2:]
        ch, cw = self.crop_shape
        if self.training:
            top = int(torch.randint(0, h - ch + 1, ()).item())
            left = int(torch.randint(0, w - cw + 1, ()).item())
        else:
            top, left = (h - ch) // 2, (w - cw) // 2
        return images[..., top : top + ch, left : left + cw]

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """images [B, T, H, W, 3] (uint8 or float in [0, 255]) -> [B, T, output_dim]."""
        b, t = images.shape[:2]
        x = images.reshape(b * t, *images.shape[2:]).permute(0, 3, 1, 2).float() / 255.0
        x = self.crop(x)
        x = self.keypoints(self.stages(self.stem(x)))
        return self.out(x).reshape(b, t, -1)


class ObservationEncoder(nn.Module):
    """Encodes an observation history (state and, optionally, images) into one global condition."""

    def __init__(
        self,
        state_dim: int,
        n_obs_steps: int,
        state_hidden_dims: tuple[int, ...] = (256,),
        state_feature_dim: int = 64,
        image_shape: tuple[int, int] | None = None,
        crop_shape: tuple[int, int] = (84, 84),
        image_feature_dim: int = 64,
    ):
        super().__init__()
        self.state = MLPStateEncoder(state_dim, state_hidden_dims, state_feature_dim)
        self.image = (
            ResNet18Encoder(image_shape, crop_shape, output_dim=image_feature_dim)
            if image_shape is not None
            else None
        )
        per_step = state_feature_dim + (image_feature_dim if self.image is not None else 0)
        self.n_obs_steps = n_obs_steps
        self.output_dim = per_step * n_obs_steps

    def forward(self, state: torch.Tensor, images: torch.Tensor | None = None) -> torch.Tensor:
        """state [B, n_obs, state_dim], images [B, n_obs, H, W, 3] -> [B, output_dim]."""
        features = [self.state(state)]
        if self.image is not None:
            if images is None:
                raise ValueError("this encoder was built for images but none were given")
            features.append(self.image(images))
        return torch.cat(features, dim=-1).flatten(1)
