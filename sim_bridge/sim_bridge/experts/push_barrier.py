"""Scripted expert for PushBarrier and its demonstration recorder.

PushBarrierExpert is a state-feedback policy: every control step it decides afresh from the
world state alone (no queue, no memory of its own choices), so that a policy that sees the
state can imitate it. Each step: the pending blocks are those not aligned, in `order`; if the
barrier is closed while the first of them still has to pass it, the agent heads for the button
(skill open_barrier); otherwise the first pending block is pushed toward a pose chosen from its
pose alone: in front of the gap or through it (push_through_t, push_through_l), then its goal
(align_t, align_l). The pushing
itself is PushAligner's (push_barrier_feedback).
"""

from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import shapely
import shapely.ops

from sim_bridge.envs.push_barrier import through_start_options, transit_start_options
from sim_bridge.envs.push_barrier_layout import BLOCK_NAMES
from sim_bridge.experts.demo_writer import CAMERA_KEY, demo_features, write_demos
from sim_bridge.experts.push_barrier_feedback import PushAligner, PushAlignerConfig, PushProfile

SKILLS = ("open_barrier", "push_through_t", "push_through_l", "align_t", "align_l")
STARTS = ("scene", "through", "transit", "transit_align")
TASK = "open the barrier and align both blocks"


@dataclass(frozen=True)
class PushBarrierExpertConfig:
    gap_clearance: float = 10.0
    """px between the block and the barrier's near face at the pose in front of the gap."""
    gap_edge_margin: float = 20.0
    """px between the block and the gap's edge on its own side at the pose in front of it."""
    past_clearance: float = 20.0
    """px between the barrier's far face and the block at the pose beyond the gap."""
    transit_edge_margin: float = 8.0
    """px kept between the block and the gap's edges at the pose beyond the gap."""
    corridor_margin: float = 4.0
    """px inside the gap that a block's y-extent must lie to be pushed straight through."""
    corridor_angle: float = 0.25
    """rad from the goal angle within which a block in the corridor is pushed straight through."""
    press_depth: float = 5.0
    """px by which the agent's disc is sent onto the button."""
    fine_error: float = 40.0
    """px of pose error (the aligner's weighted norm) below which a block nears its goal."""
    fine_push: PushProfile = field(
        default_factory=lambda: PushProfile(lead=10.0, reach=30.0, travel_lead=16.0))
    """How to push a block near its goal: short, slow pushes and slow moves for the last px."""
    coarse_push: PushProfile = field(
        default_factory=lambda: PushProfile(lead=30.0, reach=60.0, travel_lead=40.0))
    """How to push anywhere else (gap poses, the way to the goal), and to go to the button."""
    aligner: PushAlignerConfig = field(default_factory=PushAlignerConfig)
    """The pushing itself."""

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float | int) and value < 0:
                raise ValueError(f"{f.name} must be >= 0, got {value}")
        if self.press_depth <= 0 or self.corridor_angle <= 0:
            raise ValueError("press_depth and corridor_angle must be positive")

    @property
    def farthest_target(self) -> float:
        """px: no target lies farther than this from the agent."""
        return max(max(p.lead, p.travel_lead) for p in (self.fine_push, self.coarse_push))

    @classmethod
    def from_dict(cls, values: dict) -> "PushBarrierExpertConfig":
        """The config from plain values, nested ones as dicts (--expert-arg aligner.standoff=3)."""
        nested = {"fine_push": PushProfile, "coarse_push": PushProfile,
                  "aligner": PushAlignerConfig}
        values = {k: nested[k](**v) if k in nested and isinstance(v, dict) else v
                  for k, v in values.items()}
        return cls(**values)


class PushBarrierExpert:
    """Opens the barrier, then pushes the blocks in `order` through it and onto their goals;
    `skill` names the current skill.
    Deterministic: the action is a function of the world state and `order` (`seed` is
    accepted for the recorders' interface and draws nothing)."""

    def __init__(self, *, seed: int | None = None, config: PushBarrierExpertConfig | None = None):
        self.config = config or PushBarrierExpertConfig()
        self.skill: str | None = None
        self.done = True
        self.env = None

    def reset(self, env, order: list[str] | None = None) -> None:
        """Act on `env` (already reset); blocks in `order`, by default the T first."""
        order = list(BLOCK_NAMES if order is None else order)
        if sorted(order) != sorted(BLOCK_NAMES):
            raise ValueError(
                f"order must list each block once, from {list(BLOCK_NAMES)}; got {order}"
            )
        self.env = env.unwrapped
        self.order = order
        self.aligner = PushAligner(self.env.world, self.config.aligner)
        self.done = False
        self.skill = None

    def act(self, obs) -> np.ndarray:
        """The agent target of this step, from the current world state alone."""
        if self.env is None:
            raise RuntimeError("call reset(env) before act(obs)")
        world, lay = self.env.world, self.env.layout
        pending = [b for b in self.order if world.coverage(b) < lay.success_coverage]
        self.done = not pending  # a block knocked off its goal later makes it pending again
        if not pending:
            self.skill = f"align_{self.order[-1]}"
            return world.agent_position.astype(np.float32)
        if not world.barrier_open and not world.through(pending[0]):
            self.skill = "open_barrier"  # the same rule re-opens a barrier closed mid-task
            return self._to_button().astype(np.float32)
        block = pending[0]
        self.skill = f"align_{block}" if world.through(block) else f"push_through_{block}"
        pose, profile = self.pose_target(block)
        return self.aligner.target(world, block, pose, profile).astype(np.float32)

    def pose_target(self, block: str) -> tuple[np.ndarray, PushProfile]:
        """Where to push `block` next, from its pose alone: a block through the barrier to its
        goal; one in the corridor (or touching the gap) beyond the gap; any other in front of
        the gap on its own side."""
        world, lay, cfg = self.env.world, self.env.layout, self.config
        goal = np.asarray(lay.goal_poses[block], float)
        if world.through(block):
            near = self.aligner.pose_error(world, block, goal) <= cfg.fine_error
            return goal, cfg.fine_push if near else cfg.coarse_push
        (xmin, ymin), (xmax, ymax) = self._extent(block, goal[2])
        gy0, gy1 = lay.gap_y
        vertices = world.block_vertices(block)
        angle_error = abs((world.block_pose(block)[2] - goal[2] + np.pi) % (2 * np.pi) - np.pi)
        in_corridor = (vertices[:, 1].min() >= gy0 + cfg.corridor_margin
                       and vertices[:, 1].max() <= gy1 - cfg.corridor_margin
                       and angle_error <= cfg.corridor_angle)
        if in_corridor or world.in_gap(block):
            low = gy0 + cfg.transit_edge_margin - ymin
            high = gy1 - cfg.transit_edge_margin - ymax
            y = float(np.clip(world.block_pose(block)[1], low, high))
            past = lay.barrier_x[1] + cfg.past_clearance - xmin
            return np.array([past, y, goal[2]]), cfg.coarse_push
        below = lay.start_poses[block][1] > (gy0 + gy1) / 2.0  # the block's own side of the gap
        y = gy1 - cfg.gap_edge_margin - ymax if below else gy0 + cfg.gap_edge_margin - ymin
        before = lay.barrier_x[0] - cfg.gap_clearance - xmax
        return np.array([before, y, goal[2]]), cfg.coarse_push

    def _extent(self, block: str, angle: float) -> np.ndarray:
        """[[xmin, ymin], [xmax, ymax]] of the block's outline about its centre at `angle`."""
        outline = self.env.world.block_vertices(block, (0.0, 0.0, angle))
        return np.array([outline.min(axis=0), outline.max(axis=0)])

    def _to_button(self) -> np.ndarray:
        """A target along the shortest path round the blocks to where the agent's disc lies
        press_depth px onto the button."""
        world, lay, aligner = self.env.world, self.env.layout, self.aligner
        path = aligner.route(world, world.agent_position, np.asarray(lay.button_center))
        line = shapely.LineString(path)
        zone = shapely.box(*world.button_box).buffer(lay.agent_radius - self.config.press_depth)
        inside = shapely.get_coordinates(line.intersection(zone))
        if len(inside):  # stop where the path enters the zone
            entry = min(line.project(shapely.Point(c)) for c in inside)
            path = list(shapely.get_coordinates(shapely.ops.substring(line, 0.0, entry)))
        return aligner.path_target(path, self.config.coarse_push.travel_lead)


def record_push_barrier(
    out,
    episodes: int,
    seed: int,
    camera: bool,
    *,
    expert: dict | None = None,
    env_kwargs: dict | None = None,
    close_barrier_late: float = 0.0,
    close_barrier_early: float = 0.0,
    start: str = "scene",
    after: int = 0,
    through_closed: float = 0.0,
) -> Path:
    """Write `episodes` successful monolithic demonstrations (open the barrier, then the T and the
    L in an order drawn by `scene_order`) as a LeRobot v3 dataset at `out`. Attempt k resets
    the env, and draws its order, with `seed + k` (so each episode replays from its seed
    alone); failed attempts are skipped. Features: state, action, the oracle's dense predicates
    (observation.predicates), the executing skill (skill_index, names = SKILLS) and, when
    `camera`, the 96 x 96 camera as video. `expert` holds PushBarrierExpertConfig fields.
    `close_barrier_late`: the fraction of episodes (drawn from each episode's seed) in which the
    barrier is closed once both blocks are through, so that align segments also show a closed
    barrier. `close_barrier_early`: the fraction in which it is closed in front of a block
    being pushed through, 5-60 steps into that push_through (drawn from the seed too); the
    expert goes back to the button, so the toolkit cuts an interrupted push_through attempt and
    a second open_barrier segment from the episode. `start`: "scene" (the task from its start)
    or "through" (alignment demonstrations: a block just through the open gap, the other placed as
    `through_start_options` draws it, the episode ending once the block is aligned; cheap data
    for the hard phase) or "transit" (transit demonstrations from the skill evaluation's
    `transit_start_options`: the barrier open, the episode ending once the block is through) or
    "transit_align" (the same starts, the episode ending once the block is aligned: align
    segments that begin where a transit leaves the agent, not where `through` starts put it).
    `after`: with a "through" or "transit" start, the expert goes on this many steps once the
    episode's atom holds (`pacts segment --keep-after` then has frames past the skill's end).
    `through_closed`: the fraction of "through" starts (drawn from each episode's seed) with
    the barrier closed, as a closing during a plan leaves it for the align skill.
    `env_kwargs` go to gym.make."""
    for name, value in (("close_barrier_late", close_barrier_late),
                        ("close_barrier_early", close_barrier_early),
                        ("through_closed", through_closed)):
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"{name} must lie in [0, 1], got {value}")
    if start not in STARTS:
        raise ValueError(f"start must be one of {STARTS}, got {start!r}")
    if through_closed and start != "through":
        raise ValueError("through_closed needs start=through")
    if after and start == "scene":
        raise ValueError("after needs a through or transit start (a scene episode ends when "
                         "the task is done)")
    config = PushBarrierExpertConfig.from_dict(dict(expert or {}))
    skill_index = {"skill_index": {"dtype": "int64", "shape": [1], "names": list(SKILLS)}}
    return write_demos(
        out, env_id="PACTS/PushBarrier-v0", name="push_barrier", task=TASK, episodes=episodes,
        seed=seed, camera=camera,
        features=lambda u: demo_features(u, "observation.predicates", camera, skill_index),
        episode=lambda env, s: demonstration(
            env, PushBarrierExpert(seed=s, config=config), seed=s,
            **_closings(s, close_barrier_late, close_barrier_early),
            **(_block_start(start, s, through_closed) | {"after": after} if start != "scene"
               else {"order": scene_order(s)}),
        ),
        env_kwargs=env_kwargs,
    )


def _block_start(start: str, seed: int, closed: float = 0.0) -> dict:
    """Which block episode `seed` of a one-block start is about, how the scene lies (the skill
    evaluation's start options; the barrier closed in a fraction `closed`) and when the
    episode ends."""
    block = BLOCK_NAMES[int(np.random.default_rng(seed + 7_777).integers(len(BLOCK_NAMES)))]
    others = [b for b in BLOCK_NAMES if b != block]
    options, until = {"through": (through_start_options, f"(aligned {block})"),
                      "transit": (transit_start_options, f"(through {block})"),
                      "transit_align": (transit_start_options, f"(aligned {block})")}[start]
    reset_options = options(block, seed)
    if np.random.default_rng(seed + 3_333).random() < closed:
        reset_options["barrier_open"] = False
    return {"reset_options": reset_options, "order": [block, *others], "until": until}


def scene_order(seed: int) -> list[str]:
    """The block order of scene episode `seed`, drawn from it: either, so that each align
    skill is shown from a scene where the other block is still to be done."""
    return [BLOCK_NAMES[i] for i in np.random.default_rng(seed).permutation(len(BLOCK_NAMES))]


def _closings(seed: int, late: float, early: float) -> dict:
    """Which closings episode `seed` gets; the late draw comes first, as before early existed."""
    rng = np.random.default_rng(seed)
    close_late = bool(rng.random() < late)
    delay = int(rng.integers(5, 61))
    return {"close_barrier_late": close_late,
            "close_barrier_early_after": delay if rng.random() < early else None}


def demonstration(
    env,
    expert: PushBarrierExpert,
    *,
    seed: int,
    order: list[str] | None = None,
    close_barrier_late: bool = False,
    close_barrier_early_after: int | None = None,
    reset_options: dict | None = None,
    lead_in: Callable | None = None,
    until: str | None = None,
    after: int = 0,
):
    """One expert episode as LeRobot columns [T, ...], or None if it misses success within the
    time limit. Frame t holds observation t and the action taken from it; the last frame is
    the successful observation with the previous action repeated, so the final predicate
    configuration (both blocks aligned) is in the data. `close_barrier_late`: close the barrier
    (the env's perturbation) as soon as both blocks and the agent are beyond it; the expert
    goes on aligning, since only a block still to pass needs the barrier open.
    `close_barrier_early_after`: close it once that many steps of push_through have passed,
    with no block in the gap; the expert then goes
    back to the button. `reset_options` go to env.reset. `lead_in(env, obs)` drives the env
    first, unrecorded, and returns the (obs, info) the expert takes over from, or None to
    drop the episode: a learned policy there gives DAgger-style corrections from the states
    that policy reaches. `until`: an atom of the oracle, e.g. "(aligned t)": end the
    episode (a success) once it holds, whatever the rest of the scene, or `after` steps later
    (the expert going on; the time limit then cuts it short, still a success)."""
    u = env.unwrapped
    if after < 0:
        raise ValueError(f"after must be >= 0 steps, got {after}")
    if until is not None and until not in u.predicate_names:
        raise ValueError(f"until: unknown atom {until!r}; known: {list(u.predicate_names)}")
    until_index = None if until is None else list(u.predicate_names).index(until)
    obs, info = env.reset(seed=seed, options=reset_options)
    if lead_in is not None:
        handed_over = lead_in(env, obs)
        if handed_over is None:
            return None
        obs, info = handed_over
    expert.reset(env, order=order)
    pixels = isinstance(obs, dict)
    columns: dict[str, list] = {
        k: [] for k in ("observation.state", "action", "observation.predicates", "skill_index")
    }
    if pixels:
        columns[CAMERA_KEY] = []

    def add(action, skill):
        columns["observation.state"].append(obs["state"] if pixels else obs)
        columns["action"].append(action)
        columns["observation.predicates"].append(info["predicates"])
        columns["skill_index"].append(SKILLS.index(skill))
        if pixels:
            columns[CAMERA_KEY].append(obs["pixels"])

    transiting = 0
    left = None  # steps still to record once `until` holds
    while True:
        action = expert.act(obs)
        skill = expert.skill
        add(action, skill)
        obs, _, terminated, truncated, info = env.step(action)
        if left is None and until_index is not None and info["predicates"][until_index]:
            left = after
        if terminated or left == 0 or (truncated and left is not None):
            add(action, skill)
            break
        if truncated:
            return None
        if left is not None:
            left -= 1
        transiting += skill.startswith("push_through_")
        if (close_barrier_early_after is not None and transiting >= close_barrier_early_after
                and skill.startswith("push_through_")
                and u.perturb("close_barrier")[0]):
            close_barrier_early_after = None
            obs, info = u.observe()
        if close_barrier_late and _all_beyond_barrier(u) and u.perturb("close_barrier")[0]:
            close_barrier_late = False
            obs, info = u.observe()
    return {key: np.stack(values) for key, values in columns.items()}


def _all_beyond_barrier(env) -> bool:
    """Both blocks through, and the agent's disc clear of the barrier on the far side."""
    world, lay = env.world, env.layout
    agent_clear = world.agent_position[0] - lay.agent_radius > lay.barrier_x[1]
    return agent_clear and all(world.through(b) for b in BLOCK_NAMES)
