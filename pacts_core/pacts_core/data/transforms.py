"""Observation and action representations of a skill, named and saved in its checkpoint.

A Representation maps environment units to what the network sees and back: observation
transforms append features computed from the state, an action transform expresses each action
relative to the current observation. Training (pacts_core.training.run), `load_policy(...)
.sample()` and skill nodes all go through the same object, rebuilt from the checkpoint, so a
shipped skill cannot be run in another frame than it was trained in.

    representation:
      action: {kind: delta, reference: [agent_x, agent_y]}
      observation:
        - {kind: goal_frame, block: t, goal: [400.0, 256.0, 0.0]}

    representation:                       # a robosuite pick: gripper command stays absolute
      action: {kind: delta, reference: [eef_x, eef_y, eef_z, eef_yaw, null]}
      observation:
        - {kind: offset, origin: [eef_x, eef_y, eef_z], to: [can_x, can_y, can_z]}

    representation:                       # a box's heading, for the yaw that grasps it
      observation:
        - {kind: heading, quaternion: [cereal_qw, cereal_qx, cereal_qy, cereal_qz], symmetry: 2}
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


class RepresentationError(ValueError):
    """A representation that does not fit the state or action names, or is malformed."""


def _indices(names: list[str], wanted: list[str], what: str) -> list[int]:
    missing = [n for n in wanted if n not in names]
    if missing:
        raise RepresentationError(f"{what} names state channel(s) {missing}; the state has {names}")
    return [names.index(n) for n in wanted]


@dataclass(frozen=True)
class DeltaActions:
    """Each action of a chunk minus state channels of the current observation (the last of the
    history): a target position as an offset from where the agent is. Offsets span a small
    range, so their normalisation resolves finer steps than absolute targets over the scene."""

    reference: tuple[str | None, ...]
    """State channels subtracted from the action channels, in action order (agent_x, agent_y);
    None keeps that channel absolute (a gripper command has no state to be relative to)."""
    kind = "delta"

    def bind(self, state_names: list[str], action_dim: int) -> list[int | None]:
        if len(self.reference) != action_dim:
            raise RepresentationError(
                f"delta actions need one reference per action channel (None: absolute): "
                f"{action_dim} actions, reference {list(self.reference)}"
            )
        if all(r is None for r in self.reference):
            raise RepresentationError("delta actions with every reference None are absolute")
        named = [r for r in self.reference if r is not None]
        found = iter(_indices(state_names, named, "delta actions' reference"))
        return [None if r is None else next(found) for r in self.reference]

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "reference": list(self.reference)}


@dataclass(frozen=True)
class IncrementActions(DeltaActions):
    """The chunk as steps: its first action minus the reference state channels, each later
    action minus the one before. Steps span what the agent moves in one control step (tens of
    px), not in a whole chunk (hundreds), so their normalisation is finer still than deltas';
    decoding sums them, so the error of late rows is the sum of the steps' errors."""

    kind = "increments"


@dataclass(frozen=True)
class GoalFrame:
    """Appends a planar block's pose error in its goal's frame, and the agent's position in the
    block's frame: [dx, dy, sin(dθ), cos(dθ), agent_u, agent_v] (px, px, -, -, px, px). Near the
    goal these few pixels and radians are what the last pushes depend on. With `fine`, also
    tanh(dx / px), tanh(dy / px), tanh(dθ / rad): min-max scaling maps a 2 px error over a
    600 px range to 0.007, these to about tanh(2 / px)."""

    block: str
    """Block name: the state has <block>_x, <block>_y, <block>_sin, <block>_cos."""
    goal: tuple[float, float, float]
    """The block's goal pose: x, y (px), angle (rad)."""
    agent: tuple[str, str] = ("agent_x", "agent_y")
    """State channels of the agent's position."""
    fine: tuple[float, float] | None = None
    """(px, rad): the scales of the saturating error channels; None: none appended."""
    kind = "goal_frame"

    def __post_init__(self) -> None:
        if len(self.goal) != 3 or not all(np.isfinite(self.goal)):
            raise RepresentationError(
                f"goal_frame goal must be finite [x, y, angle], got {self.goal}"
            )
        if len(self.agent) != 2:
            raise RepresentationError(f"goal_frame agent must name 2 channels, got {self.agent}")
        if self.fine is not None:
            if len(self.fine) != 2 or not all(np.isfinite(self.fine)) or min(self.fine) <= 0:
                raise RepresentationError(
                    f"goal_frame fine must be two scales > 0 [px, rad], got {self.fine}")
            object.__setattr__(self, "fine", tuple(float(v) for v in self.fine))

    def names(self) -> list[str]:
        b = self.block
        fine = [f"{b}_goal_dx_fine", f"{b}_goal_dy_fine", f"{b}_goal_dtheta_fine"]
        return [f"{b}_goal_dx", f"{b}_goal_dy", f"{b}_goal_dsin", f"{b}_goal_dcos"] + [
            f"agent_in_{b}_u",
            f"agent_in_{b}_v",
        ] + (fine if self.fine else [])

    def bind(self, state_names: list[str]) -> list[int]:
        wanted = [f"{self.block}_{k}" for k in ("x", "y", "sin", "cos")] + list(self.agent)
        return _indices(state_names, wanted, f"goal_frame of block {self.block!r}")

    def features(self, state: np.ndarray, index: list[int]) -> np.ndarray:
        x, y, s, c, ax, ay = (state[..., i] for i in index)
        gx, gy, gtheta = self.goal
        theta = np.arctan2(s, c)
        g_cos, g_sin = np.cos(gtheta), np.sin(gtheta)
        dx, dy = x - gx, y - gy
        error_u = g_cos * dx + g_sin * dy  # the block's offset in the goal's axes
        error_v = -g_sin * dx + g_cos * dy
        dtheta = theta - gtheta
        rx, ry = ax - x, ay - y
        cos_t, sin_t = np.cos(theta), np.sin(theta)
        agent_u = cos_t * rx + sin_t * ry
        agent_v = -sin_t * rx + cos_t * ry
        channels = [error_u, error_v, np.sin(dtheta), np.cos(dtheta), agent_u, agent_v]
        if self.fine:
            px, rad = self.fine
            wrapped = np.arctan2(np.sin(dtheta), np.cos(dtheta))
            channels += [np.tanh(error_u / px), np.tanh(error_v / px), np.tanh(wrapped / rad)]
        return np.stack(channels, axis=-1).astype(np.float32)

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "block": self.block,
            "goal": list(self.goal),
            "agent": list(self.agent),
        } | ({"fine": list(self.fine)} if self.fine else {})


@dataclass(frozen=True)
class Offset:
    """Appends `to` minus `origin`, channel by channel: an object's position as seen from the
    hand. Which phase a pick is in (above it, around it, lifting it) shows in a few centimetres
    of these, a small part of the absolute coordinates' range over the table."""

    origin: tuple[str, ...]
    """State channels subtracted (eef_x, eef_y, eef_z)."""
    to: tuple[str, ...]
    """State channels they are subtracted from, in the same order (can_x, can_y, can_z)."""
    kind = "offset"

    def __post_init__(self) -> None:
        if not self.origin or len(self.origin) != len(self.to):
            raise RepresentationError(
                f"offset needs as many 'to' as 'origin' channels (at least one), got "
                f"origin {list(self.origin)}, to {list(self.to)}"
            )

    def names(self) -> list[str]:
        return [f"{t}_from_{o}" for o, t in zip(self.origin, self.to, strict=True)]

    def bind(self, state_names: list[str]) -> list[int]:
        return _indices(state_names, list(self.origin) + list(self.to), "offset")

    def features(self, state: np.ndarray, index: list[int]) -> np.ndarray:
        n = len(self.origin)
        return (state[..., index[n:]] - state[..., index[:n]]).astype(np.float32)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "origin": list(self.origin), "to": list(self.to)}


@dataclass(frozen=True)
class Heading:
    """Appends an object's heading about the world's vertical from its quaternion (w, x, y, z),
    as [cos(kψ), sin(kψ)] for a k-fold symmetric footprint: a box looks the same turned by
    π (k = 2), so its grasp yaw is a smooth function of these two, while the raw quaternion
    flips sign and wraps, and a small network fits it late or not at all."""

    quaternion: tuple[str, str, str, str]
    """State channels of the quaternion, scalar first (cereal_qw, cereal_qx, cereal_qy, ...)."""
    symmetry: int = 1
    """k: how many turns within 2π leave the footprint unchanged (1 none, 2 a box)."""
    kind = "heading"

    def __post_init__(self) -> None:
        if len(self.quaternion) != 4:
            raise RepresentationError(
                f"heading needs the 4 quaternion channels (w, x, y, z), got {list(self.quaternion)}"
            )
        if not isinstance(self.symmetry, int) or self.symmetry < 1:
            raise RepresentationError(
                f"heading symmetry must be an int >= 1, got {self.symmetry!r}"
            )

    def names(self) -> list[str]:
        stem = self.quaternion[0].removesuffix("_qw")
        return [f"{stem}_heading{self.symmetry}_cos", f"{stem}_heading{self.symmetry}_sin"]

    def bind(self, state_names: list[str]) -> list[int]:
        return _indices(state_names, list(self.quaternion), "heading")

    def features(self, state: np.ndarray, index: list[int]) -> np.ndarray:
        w, x, y, z = (state[..., i].astype(np.float64) for i in index)
        # yaw of the rotation; unchanged when the quaternion flips sign
        psi = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        k = self.symmetry
        return np.stack([np.cos(k * psi), np.sin(k * psi)], axis=-1).astype(np.float32)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "quaternion": list(self.quaternion), "symmetry": self.symmetry}


ObservationTransform = GoalFrame | Offset | Heading
OBSERVATION_KINDS = {"goal_frame": GoalFrame, "offset": Offset, "heading": Heading}
ACTION_KINDS = {"delta": DeltaActions, "increments": IncrementActions}


def _build(kinds: dict[str, type], spec: Any, what: str):
    if not isinstance(spec, dict) or "kind" not in spec:
        raise RepresentationError(f"{what} must be a mapping with a 'kind', got {spec!r}")
    fields = {k: v for k, v in spec.items() if k != "kind"}
    kind = kinds.get(spec["kind"])
    if kind is None:
        raise RepresentationError(f"unknown {what} kind {spec['kind']!r}; known: {sorted(kinds)}")
    for key in ("reference", "goal", "agent", "origin", "to", "quaternion"):
        if key in fields and isinstance(fields[key], list):
            fields[key] = tuple(fields[key])
    try:
        return kind(**fields)
    except TypeError as exc:
        raise RepresentationError(f"{what} {spec['kind']!r}: {exc}") from None


class Representation:
    """A skill's observation and action transforms, bound to its state names and action size."""

    def __init__(
        self,
        state_names: list[str],
        action_dim: int,
        observation: list[ObservationTransform] | None = None,
        action: DeltaActions | None = None,
    ) -> None:
        self.state_names = list(state_names)
        self.action_dim = action_dim
        self.observation = list(observation or [])
        self.action = action
        self._observation_index = [t.bind(self.state_names) for t in self.observation]
        bound = action.bind(self.state_names, action_dim) if action else []
        # action channels that are relative, and the state channels they are relative to
        self._relative_channels = [c for c, i in enumerate(bound) if i is not None]
        self._reference_index = [i for i in bound if i is not None]

    @classmethod
    def from_dict(
        cls, data: dict[str, Any] | None, state_names: list[str], action_dim: int
    ) -> Representation:
        data = data or {}
        if not isinstance(data, dict) or set(data) - {"observation", "action"}:
            raise RepresentationError(
                f"representation takes 'observation' and 'action', got {data!r}"
            )
        observation = data.get("observation") or []
        if not isinstance(observation, list):
            raise RepresentationError("representation.observation must be a list of transforms")
        return cls(
            state_names,
            action_dim,
            [_build(OBSERVATION_KINDS, s, "observation transform") for s in observation],
            _build(ACTION_KINDS, data["action"], "action transform")
            if data.get("action")
            else None,
        )

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.observation:
            out["observation"] = [t.to_dict() for t in self.observation]
        if self.action is not None:
            out["action"] = self.action.to_dict()
        return out

    @property
    def is_identity(self) -> bool:
        return not self.observation and self.action is None

    @property
    def feature_names(self) -> list[str]:
        """Names of the network's state channels: the state's, then each transform's."""
        return self.state_names + [n for t in self.observation for n in t.names()]

    def state_features(self, state: np.ndarray) -> np.ndarray:
        """[..., D] env state -> [..., D'] network state (the state, then appended features)."""
        state = np.asarray(state, dtype=np.float32)
        if state.shape[-1] != len(self.state_names):
            raise RepresentationError(
                f"state has {state.shape[-1]} channels, the representation {len(self.state_names)}"
            )
        if not self.observation:
            return state
        parts = [state] + [
            t.features(state, index)
            for t, index in zip(self.observation, self._observation_index, strict=True)
        ]
        return np.concatenate(parts, axis=-1)

    def offsets(self, state: np.ndarray) -> np.ndarray:
        """[..., D] current state -> [..., A] what delta actions are relative to (0 if absolute)."""
        state = np.asarray(state, dtype=np.float32)
        offsets = np.zeros((*state.shape[:-1], self.action_dim), np.float32)
        offsets[..., self._relative_channels] = state[..., self._reference_index]
        return offsets

    def encode_actions(self, actions: np.ndarray, current_state: np.ndarray) -> np.ndarray:
        """Env actions [..., H, A] from the observation `current_state` [..., D] -> network's."""
        relative = actions - self.offsets(current_state)[..., None, :]
        if isinstance(self.action, IncrementActions):
            relative = np.concatenate([relative[..., :1, :], np.diff(relative, axis=-2)], axis=-2)
        return relative

    def decode_actions(self, actions: np.ndarray, current_state: np.ndarray) -> np.ndarray:
        """The network's actions [..., H, A] -> env actions, for the observation they came from."""
        if isinstance(self.action, IncrementActions):
            actions = np.cumsum(actions, axis=-2)
        return actions + self.offsets(current_state)[..., None, :]
