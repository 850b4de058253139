"""PushBarrier physics (pymunk 7, Push-T's model) and the geometric queries the oracle is made of.

Push-T physics: a kinematic round agent whose velocity follows a PD law toward the commanded
target each 10 ms substep; no gravity; space damping 0, which in pymunk zeroes every dynamic
body's velocity each step, so blocks move only while pushed (quasi-static pushing). Push-T sets
friction on bodies, which pymunk ignores, so its contacts are frictionless; here shape friction
is 0 explicitly. The agent is kinematic, so it passes over static walls and the barrier: the
barrier stops blocks, not the pusher; but it cannot press a block into a wall deeper than
MAX_PENETRATION (a pymunk 7 `on_collision` callback watches block-wall contacts).
"""

import math
from dataclasses import dataclass

import numpy as np
import pymunk
import shapely

from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES, PushBarrierLayout, make_block_shapes

BLOCK_TYPE, STATIC_TYPE = 1, 2  # pymunk collision types
# px a block may sink into a wall before the kinematic agent is held back: without this limit
# an infinitely strong pusher can squeeze a block through the closed gate.
MAX_PENETRATION = 2.0


@dataclass(frozen=True)
class WorldState:
    """Everything that the next physics step depends on (contact caches aside)."""

    agent_position: tuple[float, float]
    agent_velocity: tuple[float, float]
    block_poses: dict[str, tuple[float, float, float]]
    barrier_open: bool


def rect(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


class PushBarrierWorld:
    def __init__(self, layout: PushBarrierLayout):
        self.layout = layout
        self.shapes = make_block_shapes()
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.damping = 0.0

        lo, hi = layout.wall_inset, layout.size - layout.wall_inset
        corners = [(lo, lo), (hi, lo), (hi, hi), (lo, hi)]
        static = self.space.static_body
        walls = [pymunk.Segment(static, corners[i], corners[(i + 1) % 4], 2.0) for i in range(4)]
        bx0, bx1 = layout.barrier_x
        gy0, gy1 = layout.gap_y
        walls += [
            pymunk.Poly(static, rect(bx0, 0.0, bx1, gy0)),
            pymunk.Poly(static, rect(bx0, gy1, bx1, layout.size)),
        ]
        self.gate = pymunk.Poly(static, rect(bx0, gy0, bx1, gy1))
        for wall in [*walls, self.gate]:
            wall.friction = 0.0
            wall.collision_type = STATIC_TYPE
        self.space.add(*walls, self.gate)
        self._open = False
        self._squeezed = False
        self._wall_contacts = 0
        self.space.on_collision(
            BLOCK_TYPE,
            STATIC_TYPE,
            begin=self._note_touch,
            post_solve=self._note_squeeze,
            separate=self._note_parting,
        )

        self.blocks: dict[str, pymunk.Body] = {}
        for name in BLOCK_NAMES:
            shape = self.shapes[name]
            piece_mass = [layout.block_mass * _area(p) / shape.area for p in shape.pieces]
            moment = sum(
                pymunk.moment_for_poly(m, p.tolist())
                for m, p in zip(piece_mass, shape.pieces, strict=True)
            )
            body = pymunk.Body(layout.block_mass, moment)
            polys = [pymunk.Poly(body, p.tolist()) for p in shape.pieces]
            for poly in polys:
                poly.friction = 0.0
                poly.collision_type = BLOCK_TYPE
            self.space.add(body, *polys)
            self.blocks[name] = body

        self.agent = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        agent_shape = pymunk.Circle(self.agent, layout.agent_radius)
        agent_shape.friction = 0.0
        self.space.add(self.agent, agent_shape)

        self.goal_polygons = {
            name: self.block_polygon(name, layout.goal_poses[name]) for name in BLOCK_NAMES
        }
        self.gap_polygon = shapely.box(bx0, gy0, bx1, gy1)
        cx, cy = layout.button_center
        h = layout.button_half
        self.button_box = (cx - h, cy - h, cx + h, cy + h)

    # ---- state ---------------------------------------------------------------------------
    @property
    def barrier_open(self) -> bool:
        return self._open

    def open_barrier(self) -> None:
        if not self._open:
            self.space.remove(self.gate)
            self._open = True

    def close_barrier(self) -> None:
        if self._open:
            self.space.add(self.gate)
            self._open = False

    @property
    def agent_position(self) -> np.ndarray:
        return np.array(self.agent.position, dtype=np.float64)

    @property
    def agent_velocity(self) -> np.ndarray:
        return np.array(self.agent.velocity, dtype=np.float64)

    def set_agent(self, position, velocity=(0.0, 0.0)) -> None:
        self.agent.position = (float(position[0]), float(position[1]))
        self.agent.velocity = (float(velocity[0]), float(velocity[1]))
        self.space.reindex_shapes_for_body(self.agent)

    def block_pose(self, name: str) -> np.ndarray:
        body = self.blocks[name]
        x, y = _get_position(body)
        return np.array([x, y, body.angle], dtype=np.float64)

    def set_block_pose(self, name: str, pose) -> None:
        body = self.blocks[name]
        body.position = (float(pose[0]), float(pose[1]))
        body.angle = float(pose[2])
        body.velocity = (0.0, 0.0)
        body.angular_velocity = 0.0
        self.space.reindex_shapes_for_body(body)

    def snapshot(self) -> WorldState:
        return WorldState(
            agent_position=tuple(self.agent.position),
            agent_velocity=tuple(self.agent.velocity),
            block_poses={name: tuple(self.block_pose(name)) for name in BLOCK_NAMES},
            barrier_open=self._open,
        )

    def restore(self, state: WorldState) -> None:
        self.set_agent(state.agent_position, state.agent_velocity)
        for name, pose in state.block_poses.items():
            self.set_block_pose(name, pose)
        if state.barrier_open:
            self.open_barrier()
        else:
            self.close_barrier()

    # ---- dynamics ------------------------------------------------------------------------
    def step(self, target) -> None:
        """One control step: `substeps` physics steps of the PD-driven agent toward `target`."""
        lay = self.layout
        kp, kv, dt, vmax = lay.k_p, lay.k_v, lay.dt, lay.agent_max_speed
        tx, ty = float(target[0]), float(target[1])
        agent, space = self.agent, self.space
        # Plain property access: pymunk's guarded setattr costs as much as a physics step.
        vx, vy = _get_velocity(agent)
        for _ in range(lay.substeps):
            px, py = _get_position(agent)
            vx += (kp * (tx - px) - kv * vx) * dt
            vy += (kp * (ty - py) - kv * vy) * dt
            speed = math.hypot(vx, vy)
            if speed > vmax:
                vx, vy = vx * vmax / speed, vy * vmax / speed
            _set_velocity(agent, (vx, vy))  # a kinematic body keeps exactly this velocity
            # Only while a block touches a wall can a push squeeze it: keep what to go back to.
            before = self._block_positions() if self._wall_contacts else None
            space.step(dt)
            if self._squeezed:
                # The agent pressed a block into a wall: undo the substep and stop the agent
                # there, as a finger meeting a block that cannot give way would be stopped.
                self._squeezed = False
                if before is not None:
                    self._put_blocks(before)
                else:  # first contact this substep: stop the blocks from sinking further
                    self._put_blocks(self._block_positions())
                _set_position(agent, (px, py))
                vx = vy = 0.0
                _set_velocity(agent, (0.0, 0.0))
            if not self._open and self._touches_button(*_get_position(agent)):
                self.open_barrier()

    def _block_positions(self) -> list[tuple[pymunk.Body, tuple[float, float], float]]:
        return [(body, _get_position(body), body.angle) for body in self.blocks.values()]

    @staticmethod
    def _put_blocks(saved) -> None:
        for body, position, angle in saved:
            _set_position(body, position)
            body.angle = angle
            _set_velocity(body, (0.0, 0.0))
            body.angular_velocity = 0.0

    def _note_touch(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        self._wall_contacts += 1

    def _note_parting(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        self._wall_contacts -= 1

    def _note_squeeze(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        """Collision callback (block vs. static geometry): flag a block pressed into a wall."""
        if any(p.distance < -MAX_PENETRATION for p in arbiter.contact_point_set.points):
            self._squeezed = True

    # ---- geometry (the oracle's building blocks) -----------------------------------------
    def block_polygon(self, name: str, pose=None) -> shapely.Polygon:
        return shapely.Polygon(self.block_vertices(name, pose))

    def block_vertices(self, name: str, pose=None) -> np.ndarray:
        """The block's outline in the world at `pose` (default: where it is now)."""
        if pose is None:
            body = self.blocks[name]
            (x, y), a = _get_position(body), body.angle
        else:
            x, y, a = pose
        c, s = math.cos(a), math.sin(a)
        out = self.shapes[name].outline @ np.array(((c, s), (-s, c)))
        out += (x, y)
        return out

    def coverage(self, name: str, pose=None) -> float:
        """Fraction of the goal polygon covered by the block (Push-T's success measure)."""
        goal = self.goal_polygons[name]
        return float(goal.intersection(self.block_polygon(name, pose)).area / goal.area)

    def through(self, name: str) -> bool:
        """The whole block lies beyond the barrier's far face."""
        return bool(self.block_vertices(name)[:, 0].min() > self.layout.barrier_x[1])

    def in_gap(self, name: str) -> bool:
        return bool(self.block_polygon(name).intersects(self.gap_polygon))

    def button_touched(self) -> bool:
        return self._touches_button(*self.agent.position)

    def _touches_button(self, px: float, py: float) -> bool:
        x0, y0, x1, y1 = self.button_box
        dx = max(x0 - px, 0.0, px - x1)
        dy = max(y0 - py, 0.0, py - y1)
        return dx * dx + dy * dy <= self.layout.agent_radius**2


_get_position = pymunk.Body.position.fget
_set_position = pymunk.Body.position.fset
_get_velocity = pymunk.Body.velocity.fget
_set_velocity = pymunk.Body.velocity.fset


def _area(vertices: np.ndarray) -> float:
    x, y = vertices[:, 0], vertices[:, 1]
    return float(abs((x * np.roll(y, -1) - np.roll(x, -1) * y).sum()) / 2.0)
