"""robosuite tasks as PACTS envs: a Panda arm driven through its OSC_POSE controller.

Action (5): the absolute end-effector target x, y, z (m, world frame), its yaw (rad, about the
vertical, the gripper pointing down) and a gripper command in [0, 1] (0 open, 1 closed), at
20 Hz. A top-down yaw instead of a full rotation: no rotation-vector wrap for a policy to learn.
State: end-effector xyz, yaw and finger opening, then each object's position and quaternion
(w, x, y, z; w >= 0). Predicates from simulator state: (grasped o) both finger pads touch o,
(in_bin o) / (on a b) released in place, (gripper_empty).
"""

import gymnasium as gym
import numpy as np
from scipy.spatial.transform import Rotation

from sim_bridge.envs import robosuite_loader as loader

OBS_TYPES = ("state", "pixels_state")
DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # gripper down, yaw 0
YAW_LIMIT = np.pi / 2 + 0.3  # a two-finger grasp repeats every pi; a margin to turn past it
MAX_TARGET_STEP = 0.08  # m: a target further from the hand is pulled in (no torque spikes)
# robosuite's bins sit 10 cm further out (x = 0.1): their far corners are where a top-down
# Panda grasp straightens its elbow into a singularity the OSC does not leave.
BIN1_POS = (0.0, -0.25, 0.8)
BIN2_POS = (0.0, 0.28, 0.8)
PLACE_REACH = 0.65  # m from the robot's base: the furthest the expert puts an object down
DROP_STEPS = 10  # control steps the gripper is held open by a `drop` perturbation
# robosuite's samplers space objects by a bounding radius the box meshes exceed: 5 of 100
# full start bins begin interpenetrating and push an object away or over on the first step.
OVERLAP_M = 0.002  # deeper than this between two objects, a placement is drawn again
MAX_PLACEMENTS = 20
# m between a knocked object's new spot and every other object, the hand and its home pose
KNOCK_CLEARANCE = 0.1
KNOCK_DRAWS = 200


def _yaw_of(rotation: np.ndarray) -> float:
    """Yaw of a downward gripper frame (DOWN rotated about the world vertical)."""
    return float(np.arctan2(-rotation[0, 0], rotation[1, 0]))


def free_spot(rng: np.random.Generator, low, high, clear_of, clearance: float) -> np.ndarray:
    """A uniform xy in [low, high] at least `clearance` from every point of `clear_of`; when
    none of KNOCK_DRAWS draws is, the draw furthest from its nearest point."""
    best, best_gap = None, -1.0
    for _ in range(KNOCK_DRAWS):
        xy = rng.uniform(low, high)
        gap = min((float(np.linalg.norm(xy - np.asarray(p))) for p in clear_of), default=np.inf)
        if gap >= clearance:
            return xy
        if gap > best_gap:
            best, best_gap = xy, gap
    return best


def gripper_rotation(yaw: float) -> np.ndarray:
    return Rotation.from_euler("z", yaw).as_matrix() @ DOWN


class RobosuiteTaskEnv(gym.Env):
    """What PickPlace and Stack share; a subclass names its task, objects and oracle."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": loader.CONTROL_HZ}
    task = ""
    objects: list[str] = []
    workspace_low = np.zeros(3)
    workspace_high = np.ones(3)
    horizon = 1000

    def __init__(self, obs_type: str = "state", render_mode: str | None = None,
                 camera_size: int = 84, render_size: tuple[int, int] = (240, 320)):
        if obs_type not in OBS_TYPES:
            raise ValueError(f"obs_type must be one of {OBS_TYPES}, got {obs_type!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        if camera_size <= 0 or min(render_size) <= 0:
            raise ValueError(f"image sizes must be positive: {camera_size}, {render_size}")
        self.obs_type, self.render_mode = obs_type, render_mode
        self.camera_size, self.render_size = camera_size, tuple(render_size)
        self.control_hz = float(loader.CONTROL_HZ)
        self.suite = loader.make(
            self.task, camera=obs_type == "pixels_state" or render_mode is not None,
            camera_size=camera_size, horizon=self.horizon, **self._task_kwargs(),
        )
        self.state_names = ["eef_x", "eef_y", "eef_z", "eef_yaw", "finger_opening"] + [
            f"{o}_{k}" for o in self.objects for k in ("x", "y", "z", "qw", "qx", "qy", "qz")
        ]
        self.action_names = ["target_x", "target_y", "target_z", "target_yaw", "gripper_command"]
        self.action_space = gym.spaces.Box(
            low=np.array([*self.workspace_low, -YAW_LIMIT, 0.0], dtype=np.float32),
            high=np.array([*self.workspace_high, YAW_LIMIT, 1.0], dtype=np.float32),
        )
        state_space = gym.spaces.Box(-np.inf, np.inf, (len(self.state_names),), np.float32)
        if obs_type == "state":
            self.observation_space = state_space
        else:
            pixels = gym.spaces.Box(0, 255, (camera_size, camera_size, 3), np.uint8)
            self.observation_space = gym.spaces.Dict({"state": state_space, "pixels": pixels})
        self._raw: dict = {}
        self._drop_left = 0

    # ---- what a task defines -------------------------------------------------------------

    def _task_kwargs(self) -> dict:
        return {}

    def _object_model(self, name: str):
        """robosuite's MujocoObject of `name`."""
        raise NotImplementedError

    def _object_body(self, name: str) -> int:
        raise NotImplementedError

    def predicates(self) -> np.ndarray:
        raise NotImplementedError

    def _place_start(self, options: dict) -> None:
        """Applies reset options after robosuite's own placement."""

    def knock_region(self, name: str) -> tuple[np.ndarray, np.ndarray, float]:
        """(xy low, xy high, surface z) where a knocked object is put back."""
        raise NotImplementedError

    def _knockable(self, name: str, predicates: dict[str, bool]) -> bool:
        raise NotImplementedError

    def _info(self, predicates: np.ndarray) -> dict:
        raise NotImplementedError

    # ---- gymnasium API -------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:  # replay needs a seed; draw one from the env's generator otherwise
            seed = int(self.np_random.integers(2**31))
        for attempt in range(MAX_PLACEMENTS):  # attempt 0 is the seed's own draw
            with loader.seeded_global_numpy(seed if attempt == 0 else [seed, attempt]):
                self._raw = self.suite.reset()
            self._drop_left = 0
            self._rest_z = {o: self._standing_height(o) for o in self.objects}
            self._place_start(dict(options or {}))
            self.suite.sim.forward()
            if self.deepest_overlap() <= OVERLAP_M:
                break
        else:
            raise RuntimeError(f"{self.task}: no placement without overlapping objects in "
                               f"{MAX_PLACEMENTS} draws from seed {seed}")
        self._raw = self.suite._get_observations(force_update=True)
        # Where every demonstration starts, and where home_path() brings the arm back.
        self.home_pose = np.array([*self.eef_position(), self.eef_yaw()])
        return self._observation(), self._info(self.predicates())

    def step(self, action):
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(
                f"action must have shape {self.action_space.shape}, got {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action contains NaN or infinity: {action}")
        action = np.clip(action, self.action_space.low, self.action_space.high)
        eef = self.eef_position()
        offset = action[:3] - eef
        distance = np.linalg.norm(offset)
        target = eef + offset * min(1.0, MAX_TARGET_STEP / distance) if distance > 0 else eef
        rotvec = Rotation.from_matrix(gripper_rotation(action[3])).as_rotvec()
        grip = 2.0 * action[4] - 1.0
        if self._drop_left > 0:
            grip, self._drop_left = -1.0, self._drop_left - 1
        self._raw, _, _, _ = self.suite.step(np.concatenate([target, rotvec, [grip]]))
        predicates = self.predicates()
        info = self._info(predicates)
        return self._observation(), info["reward"], info["success"], False, info

    def render(self) -> np.ndarray:
        if self.render_mode is None:
            raise RuntimeError("render() needs render_mode='rgb_array'")
        height, width = self.render_size
        image = self.suite.sim.render(camera_name=loader.CAMERA, width=width, height=height)
        return np.ascontiguousarray(image[::-1])  # MuJoCo's rows run bottom-up

    def close(self) -> None:
        self.suite.close()

    def observe(self):
        """The observation and info of the current state, e.g. right after a perturbation."""
        self._raw = self.suite._get_observations(force_update=True)
        return self._observation(), self._info(self.predicates())

    # ---- state ---------------------------------------------------------------------------

    @property
    def surface_z(self) -> float:
        return float(self.suite.table_offset[2])

    def eef_position(self) -> np.ndarray:
        return np.array(self._raw["robot0_eef_pos"], dtype=np.float64)

    def eef_yaw(self) -> float:
        return _yaw_of(Rotation.from_quat(self._raw["robot0_eef_quat_site"]).as_matrix())

    def finger_opening(self) -> float:
        left, right = self._raw["robot0_gripper_qpos"]
        return float(left - right)

    def object_position(self, name: str) -> np.ndarray:
        return np.array(self.suite.sim.data.body_xpos[self._object_body(name)])

    def object_quat(self, name: str) -> np.ndarray:
        quat = np.array(self.suite.sim.data.body_xquat[self._object_body(name)])
        return -quat if quat[0] < 0 else quat

    def object_yaw(self, name: str) -> float:
        w, x, y, z = self.object_quat(name)
        return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))

    def _geom(self, name: str) -> int:
        return self.suite.sim.model.geom_name2id(self._object_model(name).contact_geoms[0])

    def object_half_extents(self, name: str) -> np.ndarray:
        """Half sizes of the object's collision box along its geom's axes (m)."""
        return np.array(self.suite.sim.model.geom_size[self._geom(name)])

    def object_footprint_yaw(self, name: str) -> float:
        """Yaw of the axis of object_half_extents()[0] (meshes sit rotated in their bodies)."""
        xmat = self.suite.sim.data.geom_xmat[self._geom(name)].reshape(3, 3)
        return float(np.arctan2(xmat[1, 0], xmat[0, 0]))

    def _standing_height(self, name: str) -> float:
        """Body-origin height above a surface at which the object stands upright, 3 mm clear."""
        geom_above_body = (self.suite.sim.data.geom_xpos[self._geom(name)][2]
                           - self.object_position(name)[2])
        return float(self.object_half_extents(name)[2] - geom_above_body + 0.003)

    def deepest_overlap(self) -> float:
        """How far (m) two objects interpenetrate at most, from the simulator's contacts."""
        data, model = self.suite.sim.data, self.suite.sim.model
        owner = {model.geom_name2id(g): o for o in self.objects
                 for g in self._object_model(o).contact_geoms}
        depth = 0.0
        for contact in data.contact[:data.ncon]:
            a, b = owner.get(contact.geom1), owner.get(contact.geom2)
            if a is not None and b is not None and a != b:
                depth = max(depth, -float(contact.dist))
        return depth

    def grasped(self, name: str) -> bool:
        return bool(self.suite._check_grasp(gripper=self.suite.robots[0].gripper,
                                            object_geoms=self._object_model(name)))

    def _state(self) -> np.ndarray:
        parts = [self.eef_position(), [self.eef_yaw(), self.finger_opening()]]
        for name in self.objects:
            parts += [self.object_position(name), self.object_quat(name)]
        return np.concatenate(parts).astype(np.float32)

    def _observation(self):
        state = self._state()
        if self.obs_type == "state":
            return state
        image = np.asarray(self._raw[f"{loader.CAMERA}_image"], dtype=np.uint8)
        return {"state": state, "pixels": np.ascontiguousarray(image)}

    # ---- the robot's own motions ---------------------------------------------------------

    def hold_action(self) -> np.ndarray:
        """The command that keeps the arm where it is, gripper open (the state after reset)."""
        return np.array([*self.eef_position(), self.eef_yaw(), 0.0], dtype=np.float32)

    def home_path(self, open_steps: int = 5, lift_steps: int = 10, move_steps: int = 25):
        """Open where it is, lift to the travel height and go to the start pose: the safe stop
        after a failed skill, and where the next skill expects the arm."""
        x, y, z = self.eef_position()
        yaw = np.clip(self.eef_yaw(), -YAW_LIMIT, YAW_LIMIT)
        home = self.home_pose
        travel = max(z, home[2])
        opening = [[x, y, z, yaw, 0.0]] * open_steps
        lift = [[x, y, z + (travel - z) * (i + 1) / lift_steps, yaw, 0.0]
                for i in range(lift_steps)]
        move = []
        for i in range(move_steps):
            f = (i + 1) / move_steps
            move.append([x + (home[0] - x) * f, y + (home[1] - y) * f,
                         travel + (home[2] - travel) * f, yaw + (home[3] - yaw) * f, 0.0])
        return np.asarray(opening + lift + move, dtype=np.float32)

    # ---- perturbations -------------------------------------------------------------------

    def perturb(self, kind: str) -> tuple[bool, str]:
        if not isinstance(kind, str):
            return False, f"perturbation must be a string, got {type(kind).__name__}"
        words = kind.split()
        known = "'knock <object>', 'drop'"
        holding = [o for o in self.objects if self.grasped(o)]
        if words == ["drop"]:
            if not holding:
                return False, "the gripper holds nothing to drop"
            self._drop_left = DROP_STEPS
            return True, f"the gripper opens for {DROP_STEPS} steps, dropping {holding[0]}"
        if len(words) != 2 or words[0] != "knock":
            return False, f"unknown perturbation {kind!r}; known: {known}"
        name = words[1]
        if name not in self.objects:
            return False, f"unknown object {name!r}; known: {', '.join(self.objects)}"
        state = dict(zip(self.predicate_names, self.predicates(), strict=True))
        if not self._knockable(name, state):
            return False, f"{name} is not in place or held; nothing to knock"
        self._put_back(name)
        self._raw = self.suite._get_observations(force_update=True)
        return True, f"{name} knocked back to its start region"

    def _put_back(self, name: str) -> None:
        """Stands `name` upright at a free random spot of its knock region, clear of the hand
        and of its home pose, where the arm goes next (the planner homes after every step)."""
        low, high, surface = self.knock_region(name)
        clear_of = [self.object_position(o)[:2] for o in self.objects if o != name]
        clear_of += [self.eef_position()[:2], self.home_pose[:2]]
        xy = free_spot(self.np_random, low, high, clear_of, KNOCK_CLEARANCE)
        yaw = self.np_random.uniform(-np.pi, np.pi)
        self._set_object_pose(name, [*xy, surface + self._rest_z[name]], yaw)

    def _set_object_pose(self, name: str, position, yaw: float) -> None:
        joint = self._object_model(name).joints[0]
        quat = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        self.suite.sim.data.set_joint_qpos(joint, np.concatenate([position, quat]))
        self.suite.sim.data.set_joint_qvel(joint, np.zeros(6))
        self.suite.sim.forward()


class PickPlaceEnv(RobosuiteTaskEnv):
    """robosuite PickPlace with all four objects, each into its own bin (the long task)."""

    task = "PickPlace"
    objects = ["milk", "bread", "cereal", "can"]
    workspace_low = np.array([-0.25, -0.55, 0.8])
    workspace_high = np.array([0.45, 0.65, 1.3])
    horizon = 1500

    def __init__(self, bin1_pos=BIN1_POS, bin2_pos=BIN2_POS, **kwargs):
        self.bin_positions = (tuple(bin1_pos), tuple(bin2_pos))
        super().__init__(**kwargs)
        self.predicate_names = (
            [f"(grasped {o})" for o in self.objects]
            + [f"(in_bin {o})" for o in self.objects]
            + ["(gripper_empty)"]
        )

    def _task_kwargs(self) -> dict:
        bin1, bin2 = self.bin_positions
        return {"single_object_mode": 0, "bin1_pos": bin1, "bin2_pos": bin2}

    def _object_model(self, name: str):
        return self.suite.objects[self.objects.index(name)]

    def _object_body(self, name: str) -> int:
        return self.suite.obj_body_id[self._object_model(name).name]

    def bin_center(self, name: str) -> np.ndarray:
        """Centre of `name`'s target bin on its floor (x, y, z)."""
        return np.array(self.suite.target_bin_placements[self.objects.index(name)])

    def skill_of(self, name: str) -> str:
        return f"pick_place_{name}"

    def pending_objects(self) -> list[str]:
        return [o for o in self.objects if not self.placed(o)]

    def placed(self, name: str) -> bool:
        return bool(self.predicates()[len(self.objects) + self.objects.index(name)])

    def place_goal(self, name: str) -> np.ndarray:
        """Where the object's bottom should come to rest: its bin's centre, or where that lies
        beyond PLACE_REACH of the robot's base, the point toward the base at that reach, kept a
        margin inside the bin's walls (so the can's bin, wholly beyond that reach, gets its
        point nearest the base; a top-down Panda straightens its elbow further out)."""
        center = self.bin_center(name)
        base = self.suite.sim.data.body_xpos[self.suite.sim.model.body_name2id("robot0_base")]
        offset = center[:2] - base[:2]
        xy = base[:2] + offset * min(1.0, PLACE_REACH / np.linalg.norm(offset))
        margin = self.object_half_extents(name)[:2].max() + 0.03
        half = np.array(self.suite.bin_size[:2]) / 4.0 - margin
        return np.array([*np.clip(xy, center[:2] - half, center[:2] + half), center[2]])

    def in_bin_region(self, name: str) -> bool:
        return not self.suite.not_in_bin(self.object_position(name), self.objects.index(name))

    def predicates(self) -> np.ndarray:
        grasped = [self.grasped(o) for o in self.objects]
        in_bin = [self.in_bin_region(o) and not g
                  for o, g in zip(self.objects, grasped, strict=True)]
        return np.array(grasped + in_bin + [not any(grasped)], dtype=bool)

    def _place_start(self, options: dict) -> None:
        unknown = set(options) - {"in_bin"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; known: ['in_bin']")
        placed = options.get("in_bin", [])
        if isinstance(placed, str):
            raise ValueError(
                f"options['in_bin'] must be a list of objects, got the string {placed!r}")
        bad = [o for o in placed if o not in self.objects]
        if bad:
            raise ValueError(f"unknown objects in options['in_bin']: {bad}; known: {self.objects}")
        for name in placed:
            x, y, z = self.bin_center(name)
            self._set_object_pose(name, [x, y, z + self._rest_z[name]],
                                  self.np_random.uniform(-np.pi, np.pi))

    def knock_region(self, name: str):
        # robosuite's own start placement: 5 cm inside the bin, the object's radius further
        radius = self._object_model(name).horizontal_radius
        half = np.array(self.suite.bin_size[:2]) / 2 - 0.05 - radius
        center = np.array(self.suite.bin1_pos[:2])
        return center - half, center + half, float(self.suite.bin1_pos[2])

    @property
    def surface_z(self) -> float:
        return float(self.suite.bin1_pos[2])

    def _knockable(self, name: str, predicates: dict[str, bool]) -> bool:
        return predicates[f"(in_bin {name})"] or predicates[f"(grasped {name})"]

    def _info(self, predicates: np.ndarray) -> dict:
        n = len(self.objects)
        placed = int(predicates[n:2 * n].sum())
        return {"predicates": predicates, "success": placed == n, "in_bin_count": placed,
                "reward": placed / n}


class StackEnv(RobosuiteTaskEnv):
    """robosuite Stack: cube A (4 cm) onto cube B (5 cm) (the short task)."""

    task = "Stack"
    objects = ["cube_a", "cube_b"]
    workspace_low = np.array([-0.3, -0.3, 0.8])
    workspace_high = np.array([0.3, 0.3, 1.2])
    horizon = 400

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.predicate_names = [f"(grasped {o})" for o in self.objects] + [
            "(on cube_a cube_b)", "(gripper_empty)"]

    def _object_model(self, name: str):
        return self.suite.cubeA if name == "cube_a" else self.suite.cubeB

    def _object_body(self, name: str) -> int:
        return self.suite.cubeA_body_id if name == "cube_a" else self.suite.cubeB_body_id

    def skill_of(self, name: str) -> str:
        return "stack"

    def pending_objects(self) -> list[str]:
        return [] if self.placed("cube_a") else ["cube_a"]

    def placed(self, name: str) -> bool:
        return name == "cube_a" and bool(self.predicates()[2])

    def place_goal(self, name: str) -> np.ndarray:
        """The top face of cube B."""
        b = self.object_position("cube_b")
        return np.array([b[0], b[1], b[2] + self.object_half_extents("cube_b")[2]])

    def predicates(self) -> np.ndarray:
        grasped = [self.grasped(o) for o in self.objects]
        a, b = self.object_position("cube_a"), self.object_position("cube_b")
        above = a[2] > b[2] + self.object_half_extents("cube_b")[2]
        touching = self.suite.check_contact(self.suite.cubeA, self.suite.cubeB)
        on = above and not grasped[0] and touching
        return np.array(grasped + [bool(on), not any(grasped)], dtype=bool)

    def _place_start(self, options: dict) -> None:
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; Stack takes none")

    def knock_region(self, name: str):
        return np.array([-0.08, -0.08]), np.array([0.08, 0.08]), self.surface_z

    def _knockable(self, name: str, predicates: dict[str, bool]) -> bool:
        return name == "cube_a" and (predicates["(on cube_a cube_b)"]
                                     or predicates["(grasped cube_a)"])

    def _info(self, predicates: np.ndarray) -> dict:
        on = bool(predicates[self.predicate_names.index("(on cube_a cube_b)")])
        return {"predicates": predicates, "success": on, "reward": float(on)}
