"""PushBarrier: push a T and an L block through a gated barrier onto their goal poses.

Push-T physics (see push_barrier_world) in a 512 x 512 workspace at 10 Hz control. The gate in
the barrier's gap opens when the agent touches the button and stays open until the
`close_barrier` perturbation. Action: absolute agent target xy (px). Reward: the mean over the
two blocks of min(coverage / 0.95, 1), where coverage is the fraction of the block's goal
polygon that the block covers; it is 1.0 exactly when both blocks are aligned.
Predicates (the oracle): (barrier_open), (through t), (through l), (aligned t), (aligned l).
"""

from functools import partial

import gymnasium as gym
import numpy as np
import shapely

from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES, PushBarrierLayout
from sim_bridge.envs.push_barrier_render import render_world
from sim_bridge.envs.push_barrier_world import PushBarrierWorld, rect

OBS_TYPES = ("state", "pixels_state")
RESET_OPTIONS = ("barrier_open", "aligned", "through")
PERTURBATIONS = ("close_barrier", "nudge t", "nudge l")
NUDGE_DISTANCE = (25.0, 45.0)  # px: far enough that an aligned block is no longer aligned
NUDGE_ANGLE = 0.35  # +- rad
THROUGH_REGION = ((314.0, 70.0), (450.0, 440.0))  # where a block placed `through` may sit
THROUGH_MAX_COVERAGE = 0.5  # a block placed `through` is clearly not yet aligned
CLEARANCE = 32.0  # px between blocks placed by reset or nudge: room for the agent to pass
GOAL_CLEARANCE = 32.0  # px between a block placed `through` and another block's goal pose
PLACEMENT_TRIES = 200


def transit_start_options(block: str, seed: int) -> dict:
    """Reset options of a seeded push_through_<block> start: the barrier open, the block on the
    start side and the other block aligned with probability 1/2 (the skill evaluation's
    starts)."""
    if block not in BLOCK_NAMES:
        raise ValueError(f"unknown block {block!r}; known: {list(BLOCK_NAMES)}")
    rng = np.random.default_rng(seed)
    return {"barrier_open": True,
            "aligned": [b for b in BLOCK_NAMES if b != block and rng.random() < 0.5]}


def through_start_options(block: str, seed: int) -> dict:
    """Reset options of a seeded alignment start for `block`: the barrier open, the block just
    through the gap, and the other block, drawn from the seed, still on the start side, through
    or aligned (1/3 each): the states an alignment skill meets once a transit skill is done.
    The env places no `through` block within GOAL_CLEARANCE px of another block's goal, so every
    such start can be aligned (`goal_obstruction` names what blocks a goal otherwise)."""
    if block not in BLOCK_NAMES:
        raise ValueError(f"unknown block {block!r}; known: {list(BLOCK_NAMES)}")
    rng = np.random.default_rng(seed)
    other = rng.integers(3)
    others = [b for b in BLOCK_NAMES if b != block]
    return {
        "barrier_open": True,
        "through": [block] + (others if other == 1 else []),
        "aligned": others if other == 2 else [],
    }


def skill_starts(start: str = "scene") -> dict:
    """skill -> (its effects, seed -> reset options): open_barrier from a fresh scene;
    push_through_<b> from `transit_start_options`; align_<b> from `through_start_options`, with
    `start` "closed" the barrier closed (what a closing mid-plan leaves it). The offline
    evaluations' starts (scripts/eval_skills.py, eval_belief_debounce.py) and the corrections'
    (scripts/record_corrections.py)."""
    def align_starts(block):
        def options(seed: int) -> dict:
            return through_start_options(block, seed) | (
                {"barrier_open": False} if start == "closed" else {})
        return options

    skills = {"open_barrier": ({"(barrier_open)": True}, lambda seed: None)}
    for b in BLOCK_NAMES:
        skills[f"push_through_{b}"] = ({f"(through {b})": True},
                                       partial(transit_start_options, b))
        skills[f"align_{b}"] = ({f"(aligned {b})": True}, align_starts(b))
    return skills


class PushBarrierEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        obs_type: str = "state",
        render_mode: str | None = None,
        camera_size: int = 96,
        render_size: int = 512,
        layout: PushBarrierLayout | None = None,
    ):
        if obs_type not in OBS_TYPES:
            raise ValueError(f"obs_type must be one of {OBS_TYPES}, got {obs_type!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        if camera_size <= 0 or render_size <= 0:
            raise ValueError(f"image sizes must be positive: {camera_size}, {render_size}")
        self.obs_type = obs_type
        self.render_mode = render_mode
        self.camera_size = camera_size
        self.render_size = render_size
        self.layout = PushBarrierLayout() if layout is None else layout
        self.control_hz = self.layout.control_hz
        self.block_names = list(BLOCK_NAMES)

        self.state_names = ["agent_x", "agent_y"]
        for b in BLOCK_NAMES:
            self.state_names += [f"{b}_x", f"{b}_y", f"{b}_sin", f"{b}_cos"]
        self.state_names.append("barrier_open")
        self.action_names = ["target_x", "target_y"]
        self.predicate_names = (
            ["(barrier_open)"]
            + [f"(through {b})" for b in BLOCK_NAMES]
            + [f"(aligned {b})" for b in BLOCK_NAMES]
        )
        size = self.layout.size
        self.action_space = gym.spaces.Box(0.0, size, (2,), np.float32)
        low = [0.0, 0.0] + [-size, -size, -1.0, -1.0] * len(BLOCK_NAMES) + [0.0]
        high = [size, size] + [2 * size, 2 * size, 1.0, 1.0] * len(BLOCK_NAMES) + [1.0]
        state_space = gym.spaces.Box(np.array(low, np.float32), np.array(high, np.float32))
        if obs_type == "state":
            self.observation_space = state_space
        else:
            pixels = gym.spaces.Box(0, 255, (camera_size, camera_size, 3), np.uint8)
            self.observation_space = gym.spaces.Dict({"state": state_space, "pixels": pixels})
        self.world = PushBarrierWorld(self.layout)
        self._static_keep_out = self._static_obstacles()

    # ---- gymnasium API -------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        barrier_open, aligned, through = self._parse_options(options)
        lay = self.layout
        rng = self.np_random
        # A fresh space each episode: no contact caches carry over, so seeds replay exactly.
        self.world = PushBarrierWorld(lay)
        for name in BLOCK_NAMES:
            if name in aligned:
                self.world.set_block_pose(name, lay.goal_poses[name])
            elif name not in through:
                x, y, a = lay.start_poses[name]
                noise = rng.uniform(-1.0, 1.0, size=3) * [
                    lay.start_noise_xy,
                    lay.start_noise_xy,
                    lay.start_noise_angle,
                ]
                self.world.set_block_pose(name, (x + noise[0], y + noise[1], a + noise[2]))
        for name in BLOCK_NAMES:
            if name in through and name not in aligned:
                self._place_through(name)
        self._place_agent()
        if barrier_open:
            self.world.open_barrier()
        return self._observation(), self._info(self.coverages())

    def step(self, action):
        action = np.asarray(action, dtype=np.float32)
        if action.shape != (2,):
            raise ValueError(f"action must have shape (2,) (target x, y), got {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action must be finite, got {action}")
        action = np.clip(action, self.action_space.low, self.action_space.high)
        self.world.step(action)
        coverage = self.coverages()
        info = self._info(coverage)
        return self._observation(), self.reward(coverage), info["success"], False, info

    def hold_action(self) -> np.ndarray:
        """The command that keeps the agent where it is."""
        return np.array(self.world.agent_position, dtype=np.float32)

    def observe(self):
        """The observation and info of the current state, e.g. right after a perturbation."""
        return self._observation(), self._info(self.coverages())

    def render(self) -> np.ndarray:
        return render_world(self.world, self.render_size)

    # ---- oracle and reward ---------------------------------------------------------------

    def predicates(self, coverage: dict[str, float] | None = None) -> np.ndarray:
        """The oracle, in predicate_names order; `coverage` saves recomputing coverages()."""
        w = self.world
        coverage = self.coverages() if coverage is None else coverage
        through = [w.through(b) for b in BLOCK_NAMES]
        aligned = [coverage[b] >= self.layout.success_coverage for b in BLOCK_NAMES]
        return np.array([w.barrier_open] + through + aligned, dtype=bool)

    def coverages(self) -> dict[str, float]:
        """Fraction of each block's goal polygon that the block covers."""
        return {b: self.world.coverage(b) for b in BLOCK_NAMES}

    def reward(self, coverage: dict[str, float] | None = None) -> float:
        """Mean over blocks of min(coverage / threshold, 1): 1.0 iff both blocks are aligned."""
        coverage = self.coverages() if coverage is None else coverage
        thr = self.layout.success_coverage
        return float(np.mean([min(c / thr, 1.0) for c in coverage.values()]))

    # ---- perturbations -------------------------------------------------------------------

    def perturb(self, kind: str) -> tuple[bool, str]:
        if not isinstance(kind, str):
            return False, f"perturbation must be a string, got {type(kind).__name__}"
        words = kind.split()
        if words == ["close_barrier"]:
            return self._close_barrier()
        if len(words) == 2 and words[0] == "nudge":
            if words[1] not in BLOCK_NAMES:
                return (
                    False,
                    f"unknown block {words[1]!r} to nudge; known: {', '.join(BLOCK_NAMES)}",
                )
            return self._nudge(words[1])
        return False, f"unknown perturbation {kind!r}; known: {', '.join(PERTURBATIONS)}"

    def _close_barrier(self) -> tuple[bool, str]:
        if not self.world.barrier_open:
            return False, "the barrier is already closed"
        blocking = [b for b in BLOCK_NAMES if self.world.in_gap(b)]
        if blocking:
            return False, f"cannot close the barrier: block {blocking[0]!r} is in the gap"
        self.world.close_barrier()
        return True, "barrier closed"

    def _nudge(self, name: str) -> tuple[bool, str]:
        rng = self.np_random
        pose = self.world.block_pose(name)
        through = self.world.through(name)
        for _ in range(PLACEMENT_TRIES):
            heading = rng.uniform(-np.pi, np.pi)
            dist = rng.uniform(*NUDGE_DISTANCE)
            turn = rng.uniform(-NUDGE_ANGLE, NUDGE_ANGLE)
            new = pose + [dist * np.cos(heading), dist * np.sin(heading), turn]
            if self._pose_is_free(name, new, clearance=0.0) and self._same_side(name, new, through):
                self.world.set_block_pose(name, new)
                return (
                    True,
                    f"nudged {name} by ({new[0] - pose[0]:+.0f}, {new[1] - pose[1]:+.0f}) px"
                    f" and {turn:+.2f} rad",
                )
        return False, f"no free pose to nudge {name!r} into"

    # ---- helpers -------------------------------------------------------------------------

    def _parse_options(self, options: dict | None) -> tuple[bool, set[str], set[str]]:
        options = {} if options is None else options
        if not isinstance(options, dict):
            raise ValueError(f"options must be a dict, got {type(options).__name__}")
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)}; known: {list(RESET_OPTIONS)}"
            )
        blocks = {}
        for key in ("aligned", "through"):
            value = options.get(key, [])
            if not isinstance(value, (list, tuple, set)) or not all(
                isinstance(b, str) for b in value
            ):
                raise ValueError(f"options[{key!r}] must be a list of block names, got {value!r}")
            bad = [b for b in value if b not in BLOCK_NAMES]
            if bad:
                raise ValueError(
                    f"unknown blocks in options[{key!r}]: {bad}; known: {list(BLOCK_NAMES)}"
                )
            blocks[key] = set(value)
        beyond = blocks["aligned"] | blocks["through"]
        # A block beyond the barrier got there through the open gate: default to that state.
        barrier_open = options.get("barrier_open", bool(beyond))
        if not isinstance(barrier_open, (bool, np.bool_)):
            raise ValueError(f"options['barrier_open'] must be a bool, got {barrier_open!r}")
        return bool(barrier_open), blocks["aligned"], blocks["through"]

    def _static_obstacles(self) -> shapely.Geometry:
        """What a placed block may not overlap: the border walls and the barrier with its gate."""
        lay = self.layout
        inner = lay.wall_inset + 3.0  # wall segments are 2 px thick
        outside = shapely.box(-lay.size, -lay.size, 2 * lay.size, 2 * lay.size).difference(
            shapely.box(inner, inner, lay.size - inner, lay.size - inner)
        )
        bx0, bx1 = lay.barrier_x
        return shapely.union_all([outside, shapely.Polygon(rect(bx0, 0.0, bx1, lay.size))])

    def _pose_is_free(self, name: str, pose, clearance: float) -> bool:
        poly = self.world.block_polygon(name, pose)
        if poly.intersects(self._static_keep_out):
            return False
        others = [self.world.block_polygon(b) for b in BLOCK_NAMES if b != name]
        if any(poly.distance(o) < max(clearance, 1.0) for o in others):
            return False
        agent = shapely.Point(self.world.agent_position).buffer(self.layout.agent_radius + 1.0)
        return not poly.intersects(agent)

    def goal_obstruction(self, name: str) -> str | None:
        """Why block `name` cannot be aligned from here (another block within GOAL_CLEARANCE px
        of its goal, where the agent could not get round), or None: an evaluation skips and
        reports such starts."""
        goal = self.world.goal_polygons[name]
        for other in BLOCK_NAMES:
            gap = self.world.block_polygon(other).distance(goal)
            if other != name and gap < GOAL_CLEARANCE:
                return f"block {other!r} lies {gap:.0f} px from the goal of {name!r}"
        return None

    def _clear_of_goals(self, name: str, pose) -> bool:
        """Whether block `name` at `pose` keeps GOAL_CLEARANCE px from the other blocks' goals."""
        poly = self.world.block_polygon(name, pose)
        return all(poly.distance(self.world.goal_polygons[b]) >= GOAL_CLEARANCE
                   for b in BLOCK_NAMES if b != name)

    def _same_side(self, name: str, pose, through: bool) -> bool:
        xs = self.world.block_vertices(name, pose)[:, 0]
        return (
            bool(xs.min() > self.layout.barrier_x[1])
            if through
            else bool(xs.max() < self.layout.barrier_x[0])
        )

    def _place_through(self, name: str) -> None:
        """A random pose beyond the barrier that is not aligned, clear of the other block and of
        its goal."""
        rng = self.np_random
        (x0, y0), (x1, y1) = THROUGH_REGION
        goal_angle = self.layout.goal_poses[name][2]
        for _ in range(PLACEMENT_TRIES):
            pose = np.array(
                [rng.uniform(x0, x1), rng.uniform(y0, y1), goal_angle + rng.uniform(-0.3, 0.3)]
            )
            if (
                self._pose_is_free(name, pose, clearance=CLEARANCE)
                and self._same_side(name, pose, through=True)
                and self._clear_of_goals(name, pose)
                and self.world.coverage(name, pose) < THROUGH_MAX_COVERAGE
            ):
                self.world.set_block_pose(name, pose)
                return
        raise RuntimeError(f"found no free pose beyond the barrier for block {name!r}")

    def _place_agent(self) -> None:
        lay = self.layout
        rng = self.np_random
        for _ in range(PLACEMENT_TRIES):
            xy = (
                np.asarray(lay.agent_start) + rng.uniform(-1.0, 1.0, size=2) * lay.agent_start_noise
            )
            disk = shapely.Point(xy).buffer(lay.agent_radius + 2.0)
            if not any(disk.intersects(self.world.block_polygon(b)) for b in BLOCK_NAMES):
                self.world.set_agent(xy)
                return
        raise RuntimeError("found no free start position for the agent")

    def _state(self) -> np.ndarray:
        parts = [self.world.agent_position]
        for b in BLOCK_NAMES:
            x, y, a = self.world.block_pose(b)
            parts.append([x, y, np.sin(a), np.cos(a)])
        parts.append([float(self.world.barrier_open)])
        return np.concatenate(parts).astype(np.float32)

    def _observation(self):
        state = self._state()
        if self.obs_type == "state":
            return state
        return {"state": state, "pixels": render_world(self.world, self.camera_size)}

    def _info(self, coverage: dict[str, float]) -> dict:
        n = len(BLOCK_NAMES)
        predicates = self.predicates(coverage)
        return {
            "predicates": predicates,
            "success": bool(predicates[1 + n :].all()),
            "coverage": coverage,
        }
