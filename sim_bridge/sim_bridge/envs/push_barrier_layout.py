"""PushBarrier geometry: block outlines, barrier, button, start and goal poses (pixels, y down).

The workspace is 512 x 512 as in Push-T. A vertical barrier splits it; the T and the L start on
the left, their goals lie on the right, and the only way across is a gap that a gate blocks until
the agent touches the button. Blocks are Push-T's T at 0.8 scale (arms 24 px thick, 96 px
across) so that two blocks, the barrier and room for the pusher to get round them all fit.
"""

from dataclasses import dataclass, field

import numpy as np

BLOCK_NAMES = ("t", "l")
ARM = 24.0  # arm thickness of both blocks (Push-T's T uses 30)
SPAN = 96.0  # bounding-box side of both blocks (Push-T's T: 120)


def _centroid(outline: np.ndarray) -> np.ndarray:
    """Area centroid of a simple polygon (the shoelace formula)."""
    x, y = outline[:, 0], outline[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * area)


@dataclass(frozen=True)
class BlockShape:
    """A block as its outline (for coverage and drawing) and its convex pieces (for pymunk)."""

    name: str
    outline: np.ndarray  # (V, 2) in the body frame, centroid (centre of gravity) at the origin
    pieces: tuple[np.ndarray, ...]  # convex boxes, same frame
    color: tuple[int, int, int]

    @property
    def area(self) -> float:
        x, y = self.outline[:, 0], self.outline[:, 1]
        return float(abs((x * np.roll(y, -1) - np.roll(x, -1) * y).sum()) / 2.0)


def _box(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def make_block_shapes() -> dict[str, BlockShape]:
    """The T (bar on top of a stem) and the L (upright with a foot to the right), equal areas."""
    half = SPAN / 2.0
    t_outline = [
        (-half, 0),
        (half, 0),
        (half, ARM),
        (ARM / 2, ARM),
        (ARM / 2, SPAN),
        (-ARM / 2, SPAN),
        (-ARM / 2, ARM),
        (-half, ARM),
    ]
    t_boxes = [_box(-half, 0, half, ARM), _box(-ARM / 2, ARM, ARM / 2, SPAN)]
    l_outline = [(0, 0), (ARM, 0), (ARM, SPAN - ARM), (SPAN, SPAN - ARM), (SPAN, SPAN), (0, SPAN)]
    l_boxes = [_box(0, 0, ARM, SPAN), _box(ARM, SPAN - ARM, SPAN, SPAN)]
    shapes = {}
    for name, outline, boxes, color in (
        ("t", t_outline, t_boxes, (119, 136, 153)),
        ("l", l_outline, l_boxes, (176, 122, 82)),
    ):
        raw = np.asarray(outline, dtype=np.float64)
        offset = _centroid(raw)
        pieces = tuple(np.asarray(b, dtype=np.float64) - offset for b in boxes)
        shapes[name] = BlockShape(name=name, outline=raw - offset, pieces=pieces, color=color)
    return shapes


@dataclass(frozen=True)
class PushBarrierLayout:
    """Every number that defines the scene; defaults are the benchmark's."""

    size: float = 512.0
    wall_inset: float = 5.0  # Push-T's border segments sit at 5 and 506
    barrier_x: tuple[float, float] = (248.0, 264.0)  # left and right face of the barrier
    gap_y: tuple[float, float] = (176.0, 336.0)  # the gap the gate blocks; 160 px > 96*sqrt(2)
    button_center: tuple[float, float] = (44.0, 256.0)
    button_half: float = 20.0  # the button is a 40 x 40 square pad
    agent_radius: float = 15.0
    agent_start: tuple[float, float] = (196.0, 256.0)
    agent_start_noise: float = 16.0  # +- px per axis
    start_poses: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: {"t": (124.0, 120.0, 0.0), "l": (124.0, 400.0, 0.0)}
    )
    start_noise_xy: float = 16.0  # +- px per axis
    start_noise_angle: float = 0.3  # +- rad
    goal_poses: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: {"t": (400.0, 120.0, 0.0), "l": (400.0, 400.0, 0.0)}
    )
    success_coverage: float = 0.95  # Push-T's threshold
    block_mass: float = 1.0
    k_p: float = 100.0  # Push-T's PD gains on the agent's acceleration
    k_v: float = 20.0
    # Push-T's agent has no speed limit; this one has, so that no ram can carry a block through
    # the 16 px barrier within one substep (3 px per 10 ms substep; the expert needs 2).
    agent_max_speed: float = 300.0  # px/s
    dt: float = 0.01  # 100 Hz physics
    substeps: int = 10  # 10 Hz control

    def __post_init__(self):
        if self.agent_max_speed <= 0:
            raise ValueError(f"agent_max_speed must be positive, got {self.agent_max_speed}")
        if self.size <= 0 or self.dt <= 0 or self.substeps < 1:
            raise ValueError(
                f"size, dt and substeps must be positive: {self.size}, {self.dt}, {self.substeps}"
            )
        x0, x1 = self.barrier_x
        if not 0 < x0 < x1 < self.size:
            raise ValueError(
                f"barrier_x must satisfy 0 < left < right < size, got {self.barrier_x}"
            )
        y0, y1 = self.gap_y
        if not 0 < y0 < y1 < self.size:
            raise ValueError(f"gap_y must satisfy 0 < top < bottom < size, got {self.gap_y}")
        if y1 - y0 <= SPAN * np.sqrt(2.0):
            raise ValueError(
                f"the gap ({y1 - y0} px) must let a {SPAN} px block through at any angle"
            )
        for label, poses in (("start_poses", self.start_poses), ("goal_poses", self.goal_poses)):
            if set(poses) != set(BLOCK_NAMES):
                raise ValueError(
                    f"{label} must name exactly the blocks {BLOCK_NAMES}, got {sorted(poses)}"
                )
        if self.button_center[0] + self.button_half >= x0:
            raise ValueError("the button must lie left of the barrier, on the blocks' start side")
        if not 0 < self.success_coverage <= 1:
            raise ValueError(f"success_coverage must be in (0, 1], got {self.success_coverage}")

    @property
    def control_hz(self) -> float:
        return 1.0 / (self.dt * self.substeps)
