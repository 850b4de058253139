"""State-feedback pushing for PushBarrier: the agent target that moves a block toward a pose,
decided afresh every control step from the world state alone.

Each step: the pose error e = (dx, dy, dtheta) is weighed by diag(1, 1, rho^2); candidate
contacts lie every few px along the block's outline; a frictionless quasi-static model (force
along the inward normal, the block's mass and moment of inertia) predicts the pose change per px
of push, and a line search on that linear model gives each contact's best push length. The
contact with the most predicted error removed per estimated control step wins; the contact the
agent is already at travels 0 px, so it keeps pushing there while that still helps. A push that
would press the block harder into a wall, the barrier or the other block is shortened or
dropped. Engaged, the target lies along the inward normal; otherwise it lies a bounded distance
along a shortest path round both blocks to the winner's pre-contact point.
"""

import functools
from dataclasses import dataclass, fields

import numpy as np
import shapely

from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES, make_block_shapes
from sim_bridge.envs.push_barrier_world import PushBarrierWorld, rect
from sim_bridge.experts.push_barrier_paths import exit_distance, shortest_path

PUSH_FRACTIONS = (1.0, 0.5, 0.25)  # of a push's length, tried in turn when it would collide
LEAVE_DIRECTIONS = 16  # directions tried for the shortest way out of the grown blocks


@dataclass(frozen=True)
class PushAlignerConfig:
    angle_scale: float = 100.0
    """px of pose error that one radian counts as (rho); ~35 over-rotates the T onto a wall."""
    contact_spacing: float = 4.0
    """px between candidate contacts along each outline edge."""
    corner_margin: float = 2.0
    """px at each end of an edge without candidates: a push on a corner is unpredictable."""
    standoff: float = 4.0
    """px between the agent's disc and the block at a pre-contact point."""
    engage_tolerance: float = 2.0
    """px beyond the standoff within which the agent counts as already at a contact."""
    obstacle_margin: float = 6.0
    """px of clearance kept round the blocks while travelling."""
    other_clearance: float = 4.0
    """px that a contact's touching disc keeps from the other block."""
    collision_margin: float = 1.0
    """px that a predicted block pose keeps from walls, the barrier and the other block."""
    approach_steps: float = 3.0
    """control steps that slowing onto a new contact costs, on top of the travel."""
    min_gain: float = 0.02
    """px of weighted pose error a push must be predicted to remove to count."""

    def __post_init__(self):
        for f in fields(self):
            if getattr(self, f.name) < 0:
                raise ValueError(f"{f.name} must be >= 0, got {getattr(self, f.name)}")
        for name in ("angle_scale", "contact_spacing"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")


@dataclass(frozen=True)
class PushProfile:
    """How fast to push, and to travel between contacts, toward one kind of target pose. The
    PD agent trails a target held `lead` px ahead by about half of it per control step."""

    lead: float
    """px of the push target ahead of the agent."""
    reach: float
    """px of the longest push the line search considers."""
    travel_lead: float
    """px along the path of a travel target ahead of the agent."""

    def __post_init__(self):
        if min(self.lead, self.reach, self.travel_lead) <= 0:
            raise ValueError(f"lead, reach and travel_lead must be positive, got {self}")


def rotation(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def outward_edges(outline: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edge start points, edge vectors and unit outward normals of a simple polygon."""
    vectors = np.roll(outline, -1, axis=0) - outline
    normals = np.stack([vectors[:, 1], -vectors[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    x, y = outline[:, 0], outline[:, 1]
    if (x * np.roll(y, -1) - np.roll(x, -1) * y).sum() < 0:  # clockwise: flip to point outward
        normals = -normals
    return outline, vectors, normals


def _segment_distances(points: np.ndarray, outline: np.ndarray) -> np.ndarray:
    """Distance from each point (N, 2) to the closed polyline `outline` (V, 2)."""
    a = outline[None]
    ab = np.roll(outline, -1, axis=0)[None] - a
    ap = points[:, None] - a
    t = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    return np.linalg.norm(ap - t[..., None] * ab, axis=-1).min(axis=1)


@functools.cache
def _contact_table(block: str, radius: float, cfg: "PushAlignerConfig"):
    """Candidate contacts in the block's frame: points, outward normals, and how far along the
    normal the approach line leaves the block grown by radius + obstacle_margin (+ 1 px).
    Kept are those where the agent's disc can touch without overlapping the block elsewhere
    (not deep in a notch). The same for every pose, so computed once per block and config."""
    outline = make_block_shapes()[block].outline
    points, normals = [], []
    for start, vector, normal in zip(*outward_edges(outline), strict=True):
        length = float(np.linalg.norm(vector))
        usable = length - 2 * cfg.corner_margin
        if usable > 0:
            count = int(np.floor(usable / cfg.contact_spacing)) + 1
            offsets = cfg.corner_margin + np.linspace(0.0, usable, count)
        else:  # an edge too short for its margins: its middle only
            count, offsets = 1, np.array([length / 2])
        points.append(start + np.outer(offsets / length, vector))
        normals.append(np.repeat(normal[None], count, axis=0))
    points, normals = np.concatenate(points), np.concatenate(normals)
    free = _segment_distances(points + normals * radius, outline) >= radius - 0.5
    points, normals = points[free], normals[free]
    grown = shapely.Polygon(outline).buffer(radius + cfg.obstacle_margin, join_style="mitre")
    exits = np.array([exit_distance(grown, p, n) + 1.0 for p, n in zip(points, normals,
                                                                        strict=True)])
    return points, normals, exits


class PushAligner:
    """`target(world, block, pose, profile)`: the agent target of this control step."""

    def __init__(self, world: PushBarrierWorld, config: PushAlignerConfig | None = None):
        self.layout = lay = world.layout
        self.config = config or PushAlignerConfig()
        self.weights = np.array([1.0, 1.0, self.config.angle_scale**2])  # of (dx, dy, dtheta)^2
        self.outlines = {b: world.shapes[b].outline for b in BLOCK_NAMES}
        self.inverse_mass = {b: 1.0 / world.blocks[b].mass for b in BLOCK_NAMES}
        self.inverse_moment = {b: 1.0 / world.blocks[b].moment for b in BLOCK_NAMES}
        self.edges = {b: outward_edges(o) for b, o in self.outlines.items()}
        self.contacts = {b: _contact_table(b, lay.agent_radius, self.config) for b in BLOCK_NAMES}
        inner = lay.wall_inset + 2.0  # the border segments are 2 px thick
        walls = shapely.box(-lay.size, -lay.size, 2 * lay.size, 2 * lay.size).difference(
            shapely.box(inner, inner, lay.size - inner, lay.size - inner))
        bx0, bx1 = lay.barrier_x
        gy0, gy1 = lay.gap_y
        barrier = shapely.union_all([walls, shapely.Polygon(rect(bx0, 0.0, bx1, gy0)),
                                     shapely.Polygon(rect(bx0, gy1, bx1, lay.size))])
        gate = shapely.Polygon(rect(bx0, gy0, bx1, gy1))
        # What a pushed block must not run into, by whether the barrier is open.
        self.static = {True: barrier, False: shapely.union_all([barrier, gate])}
        # A block through the barrier also keeps clear of its far face, so that it stays through.
        self.static_through = shapely.union_all([walls, shapely.box(-lay.size, -lay.size, bx1,
                                                                    2 * lay.size)])
        for geometry in (*self.static.values(), self.static_through):
            shapely.prepare(geometry)

    # ---- the decision --------------------------------------------------------------------
    def target(self, world: PushBarrierWorld, block: str, pose, profile: PushProfile):
        """The agent target toward block pose `pose` (x, y, angle) for this control step."""
        cfg, radius = self.config, self.layout.agent_radius
        agent = world.agent_position
        current = world.block_pose(block)
        error = self._error(current, pose)
        rot = rotation(current[2])
        local_points, local_normals, exits = self.contacts[block]
        engaged_points, engaged_normals = self._engaged_contacts(block, current, rot, agent)
        engaged = len(engaged_points)  # the first rows: the contacts the agent is at
        points = np.vstack([engaged_points, current[:2] + local_points @ rot.T])
        normals = np.vstack([engaged_normals, local_normals @ rot.T])
        exits = np.concatenate([np.zeros(engaged), exits])
        shift, push = self._best_pushes(block, current, points, normals, error, profile.reach)
        gain = np.sqrt(error**2 @ self.weights) - np.sqrt((error + shift) ** 2 @ self.weights)
        starts = points + normals * (radius + cfg.standoff)
        distance = np.linalg.norm(starts - agent, axis=1)
        travel = distance / (0.5 * profile.travel_lead) + cfg.approach_steps
        travel[:engaged] = 0.0  # already there: keep pushing from this contact while it helps
        steps = travel + push / (0.5 * profile.lead) + 1.0
        score = np.where(gain > cfg.min_gain, gain / steps, -np.inf)
        outside = points + normals * exits[:, None]  # where a travel to the contact turns in
        usable = self._usable(world, block, points, normals, starts, outside, engaged)
        score[~usable] = -np.inf
        blocking = self._blocking(world, block)
        overlap_now = self._overlap(world, block, current, blocking)
        for k in np.argsort(-score):
            if not np.isfinite(score[k]):
                break
            fraction = next((f for f in PUSH_FRACTIONS if self._overlap(
                world, block, current + f * shift[k], blocking) <= overlap_now + 0.5), None)
            if fraction is None:
                continue  # it would only press the block harder into something
            if k < engaged or self._in_corridor(agent, points[k], normals[k]):
                touch = points[k] + normals[k] * radius
                return self._toward(agent, touch - normals[k] * fraction * push[k], profile.lead)
            return self._travel(world, block, agent, outside[k], starts[k], profile.travel_lead)
        return agent  # nothing predicted to help: hold still

    @staticmethod
    def _error(current, pose) -> np.ndarray:
        error = current - np.asarray(pose, float)
        error[2] = (error[2] + np.pi) % (2 * np.pi) - np.pi
        return error

    def pose_error(self, world: PushBarrierWorld, block: str, pose) -> float:
        """px: the weighted norm sqrt(dx^2 + dy^2 + (rho dtheta)^2) of the block's pose error."""
        return float(np.sqrt(self._error(world.block_pose(block), pose) ** 2 @ self.weights))

    def _engaged_contacts(self, block, pose, rot, agent):
        """(contact points, outward normals) of the edges the agent is at: it lies in front of
        the edge, between touching it and the standoff (plus tolerance)."""
        cfg, radius = self.config, self.layout.agent_radius
        starts, vectors, normals = self.edges[block]
        starts = pose[:2] + starts @ rot.T
        vectors = vectors @ rot.T
        normals = normals @ rot.T
        lengths = np.linalg.norm(vectors, axis=1)
        rel = agent - starts
        along = (rel * vectors).sum(axis=1) / lengths
        gap = (rel * normals).sum(axis=1) - radius
        low, high = cfg.corner_margin, lengths - cfg.corner_margin
        inside = (along >= low - cfg.engage_tolerance) & (along <= high + cfg.engage_tolerance)
        near = (gap >= -cfg.engage_tolerance) & (gap <= cfg.standoff + cfg.engage_tolerance)
        at = np.flatnonzero(inside & near)
        # Just past an edge's usable part the contact is its nearest usable point.
        along = np.clip(along[at], low, np.maximum(high[at], low))
        points = starts[at] + vectors[at] * (along / lengths[at])[:, None]
        return points, normals[at]

    def _in_corridor(self, agent, point, normal) -> bool:
        """Whether the agent lies on the contact's approach line, between touching the block
        and the standoff (plus tolerance): from there it pushes instead of travelling."""
        cfg = self.config
        rel = agent - point
        gap = float(rel @ normal) - self.layout.agent_radius
        lateral = abs(float(rel @ np.array([-normal[1], normal[0]])))
        return lateral <= cfg.engage_tolerance and (
            -cfg.engage_tolerance <= gap <= cfg.standoff + cfg.engage_tolerance)

    def _best_pushes(self, block, pose, points, normals, error, reach):
        """Per contact: the predicted pose change of its best push, and that push's length."""
        im, ii = self.inverse_mass[block], self.inverse_moment[block]
        force = -normals
        arm = points - pose[:2]
        torque = arm[:, 0] * force[:, 1] - arm[:, 1] * force[:, 0]
        # Per px of push: the contact point must follow the agent along the force direction.
        per_px = np.column_stack([force * im, torque * ii]) / (im + torque**2 * ii)[:, None]
        slope = (per_px * error) @ self.weights
        curvature = per_px**2 @ self.weights
        push = np.clip(-slope / np.maximum(curvature, 1e-12), 0.0, reach)
        return per_px * push[:, None], push

    def _usable(self, world, block, points, normals, starts, outside, engaged) -> np.ndarray:
        """Contacts whose touching disc and pre-contact point lie in the workspace, clear of
        the other block, and (those the agent is not at) whose approach line turns in outside
        the other block's grown outline (a contact in a narrow gap between the blocks would
        trap the path there)."""
        cfg, radius, size = self.config, self.layout.agent_radius, self.layout.size
        touching = points + normals * radius
        inside = np.all((starts >= 1.0) & (starts <= size - 1.0), axis=1)
        inside &= np.all((touching >= 1.0) & (touching <= size - 1.0), axis=1)
        for other in BLOCK_NAMES:
            if other != block:
                outline = world.block_vertices(other)
                clear = radius + cfg.other_clearance
                inside &= _segment_distances(touching, outline) >= clear
                inside &= _segment_distances(starts, outline) >= clear
                grown = shapely.Polygon(outline).buffer(radius + cfg.obstacle_margin,
                                                        join_style="mitre")  # as route grows it
                far = outside[engaged:]
                inside[engaged:] &= ~shapely.contains_xy(grown, far[:, 0], far[:, 1])
        return inside

    def _blocking(self, world, block) -> list[shapely.Geometry]:
        """What the pushed block must not run into: walls, barrier (gate if closed), the other
        block; for a block through the barrier, everything left of the barrier's far face."""
        others = [world.block_polygon(b) for b in BLOCK_NAMES if b != block]
        static = self.static_through if world.through(block) else self.static[world.barrier_open]
        return [static, *others]

    def _overlap(self, world, block, pose, blocking) -> float:
        """px^2 of the block at `pose`, grown by collision_margin, inside what blocks it: a push
        is refused if it raises this (a block already touching may slide along or leave)."""
        grown = world.block_polygon(block, pose).buffer(self.config.collision_margin,
                                                        join_style="mitre")
        return sum(float(grown.intersection(g).area) for g in blocking if grown.intersects(g))

    # ---- motion --------------------------------------------------------------------------
    @staticmethod
    def _toward(agent, goal, lead: float) -> np.ndarray:
        """`goal`, or the point `lead` px toward it."""
        offset = goal - agent
        distance = float(np.linalg.norm(offset))
        return goal if distance <= lead else agent + offset * (lead / distance)

    def path_target(self, path: list[np.ndarray], lead: float) -> np.ndarray:
        """The point `lead` px along the polyline `path` (its end if shorter), but at most
        obstacle_margin px past its first corner, so that the trailing agent does not cut the
        corner into a block. It is counted from the last point where the path passes the
        agent at path[0]: a path that leaves a block and comes back past the agent is followed
        from there on, not back and forth."""
        path = [np.asarray(p, float) for p in path]
        start = 0
        for k in range(1, len(path) - 1):  # a later segment passing within 1 px of the agent
            a, b = path[k], path[k + 1]
            t = np.clip(np.dot(path[0] - a, b - a) / max(np.dot(b - a, b - a), 1e-12), 0, 1)
            if np.linalg.norm(a + t * (b - a) - path[0]) <= 1.0:
                start, path[k] = k, a + t * (b - a)
        left = lead
        for k, (a, b) in enumerate(zip(path[start:-1], path[start + 1:], strict=True)):
            length = float(np.linalg.norm(b - a))
            if length >= left:
                return a + (b - a) * (left / length)
            left -= length
            if k == 0:
                left = min(left, self.config.obstacle_margin)
        return path[-1]

    def route(self, world: PushBarrierWorld, agent, goal) -> list[np.ndarray]:
        """A shortest path from `agent` to `goal` round both blocks grown by radius +
        obstacle_margin; an agent inside a grown block first leaves the grown blocks (a path
        planned from inside one could cross the block)."""
        grow = self.layout.agent_radius + self.config.obstacle_margin
        obstacles = [world.block_polygon(b).buffer(grow, join_style="mitre") for b in BLOCK_NAMES]
        path = [np.asarray(agent, float)] + self._leave(world, agent, obstacles)
        return path + shortest_path(path[-1], goal, obstacles, 0.0, self.layout.size)[1:]

    def _leave(self, world, agent, obstacles) -> list[np.ndarray]:
        """[] outside the grown blocks; else the nearest way out of them along one of
        LEAVE_DIRECTIONS that the agent's disc can take without crossing a block (between two
        blocks close together that is along the gap, not into the other block)."""
        agent = np.asarray(agent, float)
        grown = shapely.union_all(obstacles)
        if not grown.contains(shapely.Point(agent)):
            return []
        solid = []  # where the disc would cross a block; never around the agent itself
        for b in BLOCK_NAMES:
            block = world.block_polygon(b)
            margin = min(self.layout.agent_radius - 1.0, block.distance(shapely.Point(agent)) - 0.5)
            solid.append(block.buffer(margin, quad_segs=2))
        angles = np.linspace(0.0, 2 * np.pi, LEAVE_DIRECTIONS, endpoint=False)
        directions = np.column_stack([np.cos(angles), np.sin(angles)])
        far = agent + directions * 2 * self.layout.size
        rays = shapely.linestrings(np.stack([np.broadcast_to(agent, far.shape), far], axis=1))
        crossings, ray = shapely.get_coordinates(
            shapely.intersection(rays, grown.boundary), return_index=True)
        distance = np.full(LEAVE_DIRECTIONS, np.inf)
        np.minimum.at(distance, ray, np.linalg.norm(crossings - agent, axis=1))
        ok = np.isfinite(distance)
        out = agent + directions * (np.where(ok, distance, 0.0) + 1.0)[:, None]
        ok &= np.all((out >= 0.0) & (out <= self.layout.size), axis=1)
        steps = shapely.linestrings(np.stack([np.broadcast_to(agent, out.shape), out], axis=1))
        for s in solid:
            ok &= ~shapely.intersects(steps, s)
        if not ok.any():
            return []
        return [out[np.flatnonzero(ok)[np.argmin(distance[ok])]]]

    def _travel(self, world, block, agent, outside, start, lead) -> np.ndarray:
        """A target along the way to a contact's pre-contact point `start`: round the blocks to
        `outside`, where its approach line leaves the grown block, then along that line."""
        radius, margin = self.layout.agent_radius, self.config.obstacle_margin
        line = shapely.LineString([agent, start])
        others = [world.block_polygon(b) for b in BLOCK_NAMES if b != block]
        if line.distance(world.block_polygon(block)) >= radius - 0.5 and all(
            line.distance(o) >= radius + margin for o in others
        ):
            return self.path_target([agent, start], lead)  # a clear straight line
        return self.path_target(self.route(world, agent, outside) + [start], lead)
