"""Top-down rendering of a PushBarrierWorld with Pillow (no display needed).

Small images are drawn at 4x and box-filtered down, so that a 96 x 96 observation carries
sub-pixel block poses in its anti-aliased edges rather than 5 px staircase steps.
"""

import numpy as np
from PIL import Image, ImageDraw

from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES
from sim_bridge.envs.push_barrier_world import PushBarrierWorld, rect

BACKGROUND = (255, 255, 255)
GOAL = (144, 238, 144)  # Push-T's LightGreen goal
WALL = (90, 90, 90)
GATE = (178, 34, 34)
BUTTON_IDLE = (220, 80, 80)
BUTTON_PRESSED = (60, 170, 75)
AGENT = (65, 105, 225)  # Push-T's RoyalBlue
SUPERSAMPLE_BELOW = 256  # images smaller than this are drawn at 4x and reduced


def render_world(world: PushBarrierWorld, size: int) -> np.ndarray:
    """An RGB uint8 image (size x size x 3) of the scene."""
    if size <= 0:
        raise ValueError(f"image size must be positive, got {size}")
    factor = 4 if size < SUPERSAMPLE_BELOW else 1
    canvas = size * factor
    scale = canvas / world.layout.size
    image = Image.new("RGB", (canvas, canvas), BACKGROUND)
    draw = ImageDraw.Draw(image)

    def polygon(points, color):
        draw.polygon([(float(x) * scale, float(y) * scale) for x, y in points], fill=color)

    lay = world.layout
    for name in BLOCK_NAMES:
        polygon(world.block_vertices(name, lay.goal_poses[name]), GOAL)
    bx0, bx1 = lay.barrier_x
    gy0, gy1 = lay.gap_y
    polygon(rect(bx0, 0.0, bx1, gy0), WALL)
    polygon(rect(bx0, gy1, bx1, lay.size), WALL)
    if not world.barrier_open:
        polygon(rect(bx0, gy0, bx1, gy1), GATE)
    polygon(rect(*world.button_box), BUTTON_PRESSED if world.barrier_open else BUTTON_IDLE)
    for name in BLOCK_NAMES:
        polygon(world.block_vertices(name), world.shapes[name].color)
    ax, ay = world.agent_position * scale
    r = lay.agent_radius * scale
    draw.ellipse((ax - r, ay - r, ax + r, ay + r), fill=AGENT)
    if factor > 1:
        image = image.reduce(factor)
    return np.asarray(image, dtype=np.uint8)
