"""Greedy push-primitive search for the PushBarrier expert.

Each decision samples pushes (a contact point on the block's outline, a direction within
+-max_turn of the inward normal, a length), scores each by simulating it from rest in a private
copy of the world, then re-simulates the best few with their full approach from the agent's
actual state and keeps the one whose predicted outcome is best. What the real environment then
executes is exactly the re-simulated target sequence, so predictions hold to contact-cache noise.
"""

from dataclasses import dataclass, replace

import numpy as np
import shapely

from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES, PushBarrierLayout
from sim_bridge.envs.push_barrier_world import PushBarrierWorld, WorldState
from sim_bridge.experts.push_barrier_feedback import outward_edges, rotation
from sim_bridge.experts.push_barrier_paths import (
    exit_distance,
    ramped_targets_along,
    shortest_path,
    targets_along,
)

LAG_STEPS = 3  # control steps the PD agent needs to all but reach a target it was trailing


@dataclass(frozen=True)
class PushPlannerConfig:
    candidates: int = 24  # pushes scored from rest per decision
    scout_substeps: int = 5  # physics substeps per control step when ranking candidates
    finalists: int = 3  # of which this many are re-simulated with their approach
    rounds: int = 3  # candidate rounds drawn at most while none is predicted to help
    min_gain: float = 0.02  # px of keypoint error a push must be predicted to remove
    push_speed: float = 12.0  # px per control step while pushing
    fine_speed: float = 1.0  # px per control step of the slowest (shortest) pushes
    approach_speed: float = 12.0  # px per control step on the last stretch to the contact
    travel_speed: float = 20.0  # px per control step in free space: the agent's speed bound
    accel: float = 6.0  # px per control step, per step: how fast the commanded speed may change
    turn_accel: float = 12.0  # px per step: the most the commanded velocity may jump at a corner
    standoff: float = 4.0  # px between agent and block before a push starts
    obstacle_margin: float = 6.0  # px of clearance kept round blocks while travelling
    max_turn: float = 0.5  # rad between push direction and the inward normal
    max_length: float = 100.0  # px of the longest push
    min_length: float = 1.0  # px of the longest push once the block is almost aligned
    hold_steps: int = 2  # control steps the target rests after a push (the agent catches up)
    disturb_weight: float = 3.0  # penalty per px that the other block is moved
    give_up_steps: int = 2  # a candidate's simulation stops after this many steps without gain
    fixed_candidates: bool = False  # the same candidate draws at every decision: one push per state

    def __post_init__(self):
        for name in ("candidates", "finalists", "rounds", "hold_steps", "give_up_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.scout_substeps < 1:
            raise ValueError(f"scout_substeps must be >= 1, got {self.scout_substeps}")
        if self.finalists > self.candidates:
            raise ValueError(
                f"finalists ({self.finalists}) cannot exceed candidates ({self.candidates})"
            )
        for name in (
            "push_speed",
            "fine_speed",
            "approach_speed",
            "travel_speed",
            "accel",
            "turn_accel",
            "standoff",
            "max_length",
            "min_length",
        ):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.min_length > self.max_length:
            raise ValueError(
                f"min_length ({self.min_length}) exceeds max_length ({self.max_length})"
            )


@dataclass(frozen=True)
class PushPlan:
    targets: list[np.ndarray]  # agent targets, one per control step: approach, then the push
    cost: float  # predicted keypoint error of the pushed block afterwards (px)
    normal_local: np.ndarray  # outward normal of the contact in the block's frame


@dataclass(frozen=True)
class _Candidate:
    start: np.ndarray  # agent position before the push
    normal: np.ndarray  # outward contact normal, world frame
    normal_local: np.ndarray
    push: list[np.ndarray]  # the push's targets
    speed: float  # px per control step of the push
    score: float


class PushPlanner:
    def __init__(self, layout: PushBarrierLayout, config: PushPlannerConfig, seed: int):
        self.layout = layout
        self.config = config
        self.rng = np.random.default_rng(seed)
        self.sim = PushBarrierWorld(layout)
        # Candidates are ranked in a coarser copy (fewer, longer substeps): cheaper, and the
        # finalists are re-simulated at the environment's own step anyway.
        ratio = layout.substeps // config.scout_substeps
        self.scout = PushBarrierWorld(
            replace(layout, dt=layout.dt * ratio, substeps=config.scout_substeps)
        )
        self._goal_vertices: dict[tuple, np.ndarray] = {}
        self.edges = {
            name: outward_edges(shape.outline) for name, shape in self.sim.shapes.items()
        }

    # ---- scoring -------------------------------------------------------------------------
    def keypoint_cost(self, name: str, pose, goal) -> float:
        """Mean distance between the block's outline vertices at `pose` and at `goal` (px)."""
        key = (name, *map(float, goal))
        ref = self._goal_vertices.get(key)
        if ref is None:
            ref = self._goal_vertices[key] = self.sim.block_vertices(name, goal)
        diff = self.sim.block_vertices(name, pose) - ref
        return float(np.sqrt((diff * diff).sum(axis=1)).mean())

    @staticmethod
    def _moved(sim: PushBarrierWorld, name: str, pose) -> bool:
        """Whether the block in `sim` left `pose` (untouched blocks keep it exactly)."""
        body = sim.blocks[name]
        x, y = body.position
        return x != pose[0] or y != pose[1] or body.angle != pose[2]

    def _outcome(
        self,
        sim: PushBarrierWorld,
        name: str,
        state: WorldState,
        goal,
        current: float,
        steps: float,
    ) -> tuple[float, float]:
        """(block cost, score) of world `sim` after a simulated primitive of `steps`
        control steps. The score ranks pushes that help by error removed per step (faster is
        better at every scale), before pushes that do not help, by how much they hurt."""
        cost = self.keypoint_cost(name, sim.block_pose(name), goal)
        other = [b for b in BLOCK_NAMES if b != name]
        disturbed = sum(
            self.keypoint_cost(b, sim.block_pose(b), state.block_poses[b])
            for b in other
            if self._moved(sim, b, state.block_poses[b])
        )
        gain = current - cost - self.config.disturb_weight * disturbed
        return cost, (-gain / max(steps, 1.0) if gain > 0 else -gain)

    def _run(self, state: WorldState, targets: list[np.ndarray]) -> None:
        self.sim.restore(state)
        for target in targets:
            self.sim.step(target)

    # ---- geometry ------------------------------------------------------------------------
    def obstacles(self, world: PushBarrierWorld) -> dict[str, shapely.Polygon]:
        """Where the travelling agent's centre may not go: block hulls grown by radius + margin."""
        grow = self.layout.agent_radius + self.config.obstacle_margin
        # Mitred growth keeps the hull's few corners: a small visibility graph.
        return {
            b: world.block_polygon(b).convex_hull.buffer(grow, join_style="mitre")
            for b in BLOCK_NAMES
        }

    def _leave(self, world, obstacles, start, escape_local, last_block) -> list[np.ndarray]:
        """`start`, then a point outside any block's hull it lies in: back out along the normal
        of the last push (or straight away from the block's centre)."""
        points = [np.asarray(start, float)]
        for b, hull in obstacles.items():
            if hull.contains(shapely.Point(points[0])):
                pose = world.block_pose(b)
                if b == last_block and escape_local is not None:
                    away = rotation(pose[2]) @ escape_local
                else:
                    away = points[0] - pose[:2]
                away = away / max(np.linalg.norm(away), 1e-9)
                points.append(points[0] + away * (exit_distance(hull, points[0], away) + 1.0))
        return points

    def _route(self, name, obstacles, lead, cand: _Candidate) -> list[np.ndarray]:
        """Targets from the end of `lead` to the candidate's start without touching a block."""
        cfg = self.config
        # Leave the pushed block's hull straight along the contact normal: T and L are orthogonally
        # convex, so that line never crosses the block.
        outside = cand.start + cand.normal * (
            exit_distance(obstacles[name], cand.start, cand.normal) + 1.0
        )
        free = shortest_path(lead[-1], outside, list(obstacles.values()), 0.0, self.layout.size)
        path = lead + free[1:] + [cand.start]
        speeds = [cfg.travel_speed] * (len(path) - 2) + [cfg.approach_speed]
        return ramped_targets_along(path, speeds, cfg.accel, 0.0, cand.speed, cfg.turn_accel)

    # ---- search --------------------------------------------------------------------------
    def plan(
        self,
        world: PushBarrierWorld,
        name: str,
        goal,
        start,
        escape_normal_local: np.ndarray | None = None,
        last_block: str | None = None,
    ) -> PushPlan | None:
        """The best push of block `name` toward pose `goal`, with the travel from target `start`.
        Rounds of candidates are drawn until one is predicted to reduce the block's error;
        after `rounds` without, the best found is returned anyway (to leave a local minimum)."""
        cfg = self.config
        state = world.snapshot()
        pose = np.asarray(state.block_poses[name])
        current = self.keypoint_cost(name, pose, goal)
        longest = float(np.clip(1.5 * current, cfg.min_length, cfg.max_length))
        obstacles = self.obstacles(world)
        lead = self._leave(world, obstacles, start, escape_normal_local, last_block)
        best = None
        rng = np.random.default_rng(0) if cfg.fixed_candidates else self.rng
        for _ in range(cfg.rounds):
            candidates = self._sample(world, name, pose, state, goal, start, current, longest, rng)
            candidates.sort(key=lambda c: c.score)
            for cand in candidates[: cfg.finalists]:
                targets = self._route(name, obstacles, lead, cand) + cand.push
                self._run(state, targets)
                cost, score = self._outcome(self.sim, name, state, goal, current, len(targets))
                if best is None or score < best[0]:
                    best = (
                        score,
                        PushPlan(targets=targets, cost=cost, normal_local=cand.normal_local),
                    )
            if best is not None and best[1].cost < current - cfg.min_gain:
                break
        return None if best is None else best[1]

    def _sample(
        self, world, name, pose, state, goal, start, current, longest, rng
    ) -> list[_Candidate]:
        """Pushes simulated from rest; each is cut at the step where its score is best."""
        cfg, lay, scout = self.config, self.layout, self.scout
        starts, vectors, normals = self.edges[name]
        weights = np.linalg.norm(vectors, axis=1)
        rot = rotation(pose[2])
        block_poly = world.block_polygon(name)
        others = [world.block_polygon(b) for b in BLOCK_NAMES if b != name]
        reach = lay.agent_radius + cfg.standoff
        # Short pushes go slowly, so that the PD-driven agent tracks them to a fraction of a px.
        speed = float(np.clip(longest / 4.0, cfg.fine_speed, cfg.push_speed))
        out = []
        for _ in range(cfg.candidates):
            e = rng.choice(len(weights), p=weights / weights.sum())
            local = starts[e] + vectors[e] * rng.uniform(0.1, 0.9)
            normal = rot @ normals[e]
            first = pose[:2] + rot @ local + normal * reach
            if np.any(first < 0.0) or np.any(first > lay.size):
                continue
            point = shapely.Point(first)
            if point.distance(block_poly) < reach - 0.5 or any(
                point.distance(o) < lay.agent_radius + 1.0 for o in others
            ):
                continue  # the agent would not fit there (a notch, or the other block)
            direction = rotation(rng.uniform(-cfg.max_turn, cfg.max_turn)) @ -normal
            reach_out = cfg.standoff + rng.uniform(0.5, 1.0) * longest
            push = targets_along([first, first + direction * reach_out], speed)
            travel = np.linalg.norm(first - np.asarray(start)) / cfg.travel_speed
            scout.restore(replace(state, agent_position=tuple(first), agent_velocity=(0.0, 0.0)))
            best_score, best_reach, worse = np.inf, None, 0
            # The agent runs on past the last target while it catches up (PD lag).
            for target in push + [push[-1]] * LAG_STEPS:
                if worse >= cfg.give_up_steps:
                    break  # this push only makes things worse from here on
                scout.step(target)
                if not self._moved(scout, name, pose):
                    continue  # not in contact yet
                # Its motion along the line does not depend on contact (it is kinematic) and
                # quasi-static pushing depends only on how far it got: a push ending here
                # leaves the block as it is now.
                reached = float(np.dot(scout.agent_position - first, direction))
                steps = np.ceil(reached / speed) + cfg.hold_steps + travel
                _, score = self._outcome(scout, name, state, goal, current, steps)
                if score < best_score:
                    best_score, best_reach, worse = score, reached, 0
                else:
                    worse += 1
            if best_reach is None:
                continue  # never touched the block
            cut = targets_along([first, first + direction * best_reach], speed)
            if not cut:
                continue  # the block moved before the agent got going (e.g. it was settling)
            out.append(
                _Candidate(
                    start=first,
                    normal=normal,
                    normal_local=normals[e],
                    push=cut + [cut[-1]] * cfg.hold_steps,
                    speed=speed,
                    score=best_score,
                )
            )
        return out
