"""The earlier PushBarrier expert, kept for comparison: it plans a queue of push primitives.

It presses the button (skill open_barrier), then pushes each block, in random order, to its goal
(align_t, align_l): first to a pose in front of the gap, then through it, then onto the goal
pose. Every push is chosen by PushPlanner (greedy search over push primitives simulated in a
private copy of the world) and executed as a queue of targets (approach, push, hold, back off)
that moves at most `travel_speed` px per control step. Its next action depends on where it is in
that queue, which no observation shows: built anew at every step it aligns no block
(docs/push_barrier.md), so demonstrations come from PushBarrierExpert instead.
"""

from collections import deque
from dataclasses import dataclass, field

import numpy as np
import shapely
import shapely.ops

from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES
from sim_bridge.experts.push_barrier_paths import ramped_targets_along, shortest_path
from sim_bridge.experts.push_barrier_planner import PushPlanner, PushPlannerConfig


@dataclass(frozen=True)
class QueuedPushBarrierExpertConfig:
    finish_coverage: float = 0.96  # leave a block this well aligned (0.95 counts): a margin
    gap_clearance: float = 10.0  # px between a block and the barrier at the gap waypoints
    gap_edge_margin: float = 20.0  # px kept between a block and the gap's edges there
    pre_gap_tolerance: float = 10.0  # px of keypoint error at which the pre-gap pose is reached
    press_depth: float = 5.0  # px by which the agent's disc overlaps the button when it stops
    patience: int = 6  # pushes without gain before an aligned (>= 0.95) block is accepted
    planner: PushPlannerConfig = field(default_factory=PushPlannerConfig)

    def __post_init__(self):
        if not 0 < self.finish_coverage <= 1:
            raise ValueError(f"finish_coverage must be in (0, 1], got {self.finish_coverage}")
        if self.gap_clearance < 0 or self.gap_edge_margin < 0:
            raise ValueError("gap_clearance and gap_edge_margin must be >= 0")
        if self.press_depth <= 0:
            raise ValueError(f"press_depth must be positive, got {self.press_depth}")
        if self.pre_gap_tolerance <= 0 or self.patience < 1:
            raise ValueError("pre_gap_tolerance must be positive and patience >= 1")


class QueuedPushBarrierExpert:
    """Opens the barrier, then aligns the blocks one by one; `skill` names the current one."""

    def __init__(
        self, *, seed: int | None = None, config: QueuedPushBarrierExpertConfig | None = None
    ):
        self.config = config or QueuedPushBarrierExpertConfig()
        self.rng = np.random.default_rng(seed)
        self.skill: str | None = None
        self.done = True
        self.env = None

    def reset(self, env, order: list[str] | None = None) -> None:
        """Plan for `env` (already reset); `order` of blocks defaults to a random one."""
        self.env = env.unwrapped
        if order is None:
            order = [BLOCK_NAMES[i] for i in self.rng.permutation(len(BLOCK_NAMES))]
        order = list(order)
        if sorted(order) != sorted(BLOCK_NAMES):
            raise ValueError(
                f"order must list each block once, from {list(BLOCK_NAMES)}; got {order}"
            )
        self.order = order
        layout = self.env.layout
        self.planner = PushPlanner(layout, self.config.planner, seed=int(self.rng.integers(2**31)))
        world = self.env.world
        self.waypoints = {b: self._gap_waypoints(b) for b in BLOCK_NAMES}
        self._phase = {b: "pre_gap" for b in BLOCK_NAMES}
        self._finished = {b: False for b in BLOCK_NAMES}
        self._stale = {b: 0 for b in BLOCK_NAMES}
        self._best = {b: np.inf for b in BLOCK_NAMES}
        self._queue: deque[np.ndarray] = deque()
        self._target = world.agent_position.copy()
        self._escape: tuple[str, np.ndarray] | None = None
        self.done = False
        self.skill = None
        self._choose_skill()

    # ---- the policy ----------------------------------------------------------------------
    def act(self, obs) -> np.ndarray:
        if self.env is None:
            raise RuntimeError("call reset(env) before act(obs)")
        if self.skill == "open_barrier" and self.env.world.barrier_open:
            self._queue.clear()  # pressed: stop heading for the button
        elif self.skill is not None and self.skill.startswith("align_"):
            if self._gate_blocks(self.skill[-1]):
                self._queue.clear()  # closed in front of the block: go to the button at once
        if not self._queue:
            self._decide()
        if self._queue:
            self._target = self._queue.popleft()
        return np.asarray(self._target, dtype=np.float32)

    def _choose_skill(self) -> str | None:
        world = self.env.world
        thr = self.env.layout.success_coverage
        for b in self.order:
            coverage = world.coverage(b)
            if self._finished[b] and coverage < thr:
                self._finished[b] = False  # knocked out of its goal: go back to it
            if not self._finished[b] and coverage >= self.config.finish_coverage:
                self._finished[b] = True
        pending = [b for b in self.order if not self._finished[b]]
        self.done = not pending  # a block knocked off its goal later makes it pending again
        if not pending:
            return None
        if self._gate_blocks(pending[0]):
            self.skill = "open_barrier"
            return None
        self.skill = f"align_{pending[0]}"
        return pending[0]

    def _gate_blocks(self, block: str) -> bool:
        """A closed barrier only stops a block that still has to pass it."""
        world = self.env.world
        return not world.barrier_open and not world.through(block)

    def _decide(self) -> None:
        block = self._choose_skill()
        if self.done:
            return
        world = self.env.world
        if block is None:
            self._go_to_button()
            return
        goal = self._subgoal(block)
        escape = self._escape[1] if self._escape else None
        last = self._escape[0] if self._escape else None
        plan = self.planner.plan(
            world, block, goal, self._target, escape_normal_local=escape, last_block=last
        )
        if plan is None:  # nowhere to push from this time: wait a step, then resample
            self._queue.append(self._target)
            return
        self._queue.extend(plan.targets)
        self._escape = (block, plan.normal_local)
        if self._phase[block] == "goal":
            self._track_progress(block, plan.cost)

    def _track_progress(self, block: str, predicted: float) -> None:
        """After `patience` pushes that do not improve an aligned block, accept it as it is."""
        if predicted < self._best[block] - 0.05:
            self._best[block] = predicted
            self._stale[block] = 0
            return
        self._stale[block] += 1
        aligned = self.env.world.coverage(block) >= self.env.layout.success_coverage
        if aligned and self._stale[block] >= self.config.patience:
            self._finished[block] = True

    def _subgoal(self, block: str) -> np.ndarray:
        world = self.env.world
        if world.through(block):
            self._phase[block] = "goal"
            return np.asarray(self.env.layout.goal_poses[block], float)
        before, after = self.waypoints[block]
        if self._phase[block] == "pre_gap":
            error = self.planner.keypoint_cost(block, world.block_pose(block), before)
            # A block already in the gap (a skill started mid-way) goes on through.
            if error > self.config.pre_gap_tolerance and not world.in_gap(block):
                return before
            self._phase[block] = "post_gap"
        return after

    def _go_to_button(self) -> None:
        world = self.env.world
        lay = self.env.layout
        obstacles = list(self.planner.obstacles(world).values())
        path = shortest_path(self._target, lay.button_center, obstacles, 0.0, lay.size)
        # Stop, at rest, where the agent's disc overlaps the pad by press_depth: any overlap
        # presses it, and the barrier opens with the agent already slow.
        line = shapely.LineString(path)
        zone = shapely.box(*world.button_box).buffer(lay.agent_radius - self.config.press_depth)
        inside = shapely.get_coordinates(line.intersection(zone))
        entry = min(line.project(shapely.Point(c)) for c in inside)
        path = shapely.get_coordinates(shapely.ops.substring(line, 0.0, entry))
        cfg = self.config.planner
        targets = ramped_targets_along(path, cfg.travel_speed, cfg.accel, 0.0, 0.0, cfg.turn_accel)
        self._queue.extend(targets if targets else [self._target])

    def _gap_waypoints(self, block: str) -> tuple[np.ndarray, np.ndarray]:
        """Poses just before and just after the gap at the goal angle, on the block's own side
        of the gap's centre line, so it can be pushed straight through."""
        lay, cfg = self.env.layout, self.config
        angle = lay.goal_poses[block][2]
        rel = self.planner.sim.block_vertices(block, (0.0, 0.0, angle))
        (xmin, ymin), (xmax, ymax) = rel.min(axis=0), rel.max(axis=0)
        gy0, gy1 = lay.gap_y
        centre = (gy0 + gy1) / 2.0 - (ymin + ymax) / 2.0
        slack = (gy1 - gy0 - (ymax - ymin)) / 2.0
        side = np.sign(lay.start_poses[block][1] - (gy0 + gy1) / 2.0)
        y = centre + side * max(0.0, slack - cfg.gap_edge_margin)
        before = np.array([lay.barrier_x[0] - cfg.gap_clearance - xmax, y, angle])
        after = np.array([lay.barrier_x[1] + cfg.gap_clearance - xmin, y, angle])
        return before, after
