"""CubePacking: a MuJoCo table with four cubes, an open container and a mocap-driven gripper.

Action: absolute gripper target xyz (m) and a gripper command in [0, 1] (0 = open, 1 = closed)
at 20 Hz. Predicates (the oracle): (holding c), (packed c), (gripper_empty).
"""

import os

# The GL backend is chosen when mujoco is imported; EGL renders headless.
os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from sim_bridge.envs import cube_packing_scene as scene  # noqa: E402

OBS_TYPES = ("state", "pixels_state")
START_NOISE_XY = 0.015  # +-1.5 cm
MAX_START_NOISE_XY = 0.035  # start regions 12 cm apart in x keep 4 cm cubes 1 cm apart
START_NOISE_YAW = np.deg2rad(17.0)
SLOT_NOISE_XY = 0.005  # cubes that start packed vary a little around their slot
SLOT_NOISE_YAW = np.deg2rad(10.0)
LIFT_MARGIN = 0.01  # a cube counts as lifted once its centre is 1 cm above its resting height


def _yaw(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


class CubePackingEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        obs_type: str = "state",
        render_mode: str | None = None,
        camera_size: int = 96,
        render_size: tuple[int, int] = (240, 320),
        start_noise_xy: float = START_NOISE_XY,
    ):
        if obs_type not in OBS_TYPES:
            raise ValueError(f"obs_type must be one of {OBS_TYPES}, got {obs_type!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        if camera_size <= 0 or min(render_size) <= 0:
            raise ValueError(f"image sizes must be positive: {camera_size}, {render_size}")
        if not 0.0 <= start_noise_xy <= MAX_START_NOISE_XY:
            raise ValueError(f"start_noise_xy must lie in [0, {MAX_START_NOISE_XY}] m (more lets "
                             f"neighbouring cubes overlap), got {start_noise_xy}")
        self.start_noise_xy = float(start_noise_xy)
        self.obs_type = obs_type
        self.render_mode = render_mode
        self.camera_size = camera_size
        self.render_size = tuple(render_size)
        self.control_hz = 1.0 / (scene.SUBSTEPS * scene.TIMESTEP)

        self.model = mujoco.MjModel.from_xml_string(scene.scene_xml())
        self.data = mujoco.MjData(self.model)
        self._index_model()

        self.colors = list(scene.COLORS)
        self.state_names = ["gripper_x", "gripper_y", "gripper_z", "finger_opening"] + [
            f"{c}_{k}" for c in self.colors for k in ("x", "y", "z", "yaw_sin", "yaw_cos")
        ]
        self.action_names = ["target_x", "target_y", "target_z", "gripper_command"]
        self.predicate_names = (
            [f"(holding {c})" for c in self.colors]
            + [f"(packed {c})" for c in self.colors]
            + ["(gripper_empty)"]
        )
        self.action_space = gym.spaces.Box(
            low=np.array([*scene.WORKSPACE_LOW, 0.0], dtype=np.float32),
            high=np.array([*scene.WORKSPACE_HIGH, 1.0], dtype=np.float32),
        )
        state_space = gym.spaces.Box(-np.inf, np.inf, (len(self.state_names),), np.float32)
        if obs_type == "state":
            self.observation_space = state_space
        else:
            pixels = gym.spaces.Box(0, 255, (camera_size, camera_size, 3), np.uint8)
            self.observation_space = gym.spaces.Dict({"state": state_space, "pixels": pixels})
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}

    def _index_model(self) -> None:
        m = self.model
        name = mujoco.mj_name2id
        self._mocap = m.body_mocapid[name(m, mujoco.mjtObj.mjOBJ_BODY, "target")]
        self._gripper_body = name(m, mujoco.mjtObj.mjOBJ_BODY, "gripper")
        self._gripper_qadr = m.jnt_qposadr[name(m, mujoco.mjtObj.mjOBJ_JOINT, "gripper_joint")]
        self._finger_qadr = [
            m.jnt_qposadr[name(m, mujoco.mjtObj.mjOBJ_JOINT, f"{s}_finger_joint")]
            for s in ("left", "right")
        ]
        # Per-geom lookups for the oracle: which cube a geom is (-1: none) and which part of the
        # gripper (0 left pad, 1 right pad, 2 any other gripper geom, -1 not the gripper).
        self._cube_of_geom = np.full(m.ngeom, -1)
        for i, c in enumerate(scene.COLORS):
            self._cube_of_geom[name(m, mujoco.mjtObj.mjOBJ_GEOM, f"{c}_geom")] = i
        gripper_bodies = [self._gripper_body] + [
            name(m, mujoco.mjtObj.mjOBJ_BODY, f"{s}_finger") for s in ("left", "right")
        ]
        self._gripper_part_of_geom = np.where(np.isin(m.geom_bodyid, gripper_bodies), 2, -1)
        for part, side in enumerate(("left", "right")):
            self._gripper_part_of_geom[name(m, mujoco.mjtObj.mjOBJ_GEOM, f"{side}_pad")] = part
        self._cube_body = {c: name(m, mujoco.mjtObj.mjOBJ_BODY, c) for c in scene.COLORS}
        self._cube_qadr = {
            c: m.jnt_qposadr[name(m, mujoco.mjtObj.mjOBJ_JOINT, f"{c}_joint")] for c in scene.COLORS
        }
        self._cube_dadr = {
            c: m.jnt_dofadr[name(m, mujoco.mjtObj.mjOBJ_JOINT, f"{c}_joint")] for c in scene.COLORS
        }

    # ---- gymnasium API -------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        packed = self._packed_option(options)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.mocap_pos[self._mocap] = scene.GRIPPER_START
        d.qpos[self._gripper_qadr : self._gripper_qadr + 3] = scene.GRIPPER_START
        d.qpos[self._finger_qadr] = scene.FINGER_OPEN
        d.ctrl[:] = scene.FINGER_OPEN
        for c in self.colors:
            if c in packed:
                self._place_cube(c, scene.SLOT_XY[c], SLOT_NOISE_XY, SLOT_NOISE_YAW)
            else:
                self._place_cube(c, scene.START_XY[c], self.start_noise_xy, START_NOISE_YAW)
        mujoco.mj_forward(m, d)
        return self._observation(), self._info(self.predicates())

    def step(self, action):
        action = np.clip(
            np.asarray(action, dtype=np.float32), self.action_space.low, self.action_space.high
        )
        self.data.mocap_pos[self._mocap] = action[:3]
        self.data.ctrl[:] = scene.FINGER_OPEN * (1.0 - float(action[3]))
        mujoco.mj_step(self.model, self.data, nstep=scene.SUBSTEPS)
        # mj_step leaves the contacts of the pre-step positions: refresh them for the oracle.
        mujoco.mj_forward(self.model, self.data)
        predicates = self.predicates()
        info = self._info(predicates)
        reward = info["packed_count"] / len(self.colors)
        return self._observation(), reward, info["success"], False, info

    def render(self) -> np.ndarray:
        height, width = self.render_size
        return self._render(height, width)

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()

    # ---- oracle --------------------------------------------------------------------------

    def predicates(self) -> np.ndarray:
        d = self.data
        geoms = np.stack([d.contact.geom1[: d.ncon], d.contact.geom2[: d.ncon]])
        # touch[i, k]: cube i is in contact with gripper part k, found from either contact side.
        touch = np.zeros((len(self.colors), 3), dtype=bool)
        for a, b in ((0, 1), (1, 0)):
            cube, part = self._cube_of_geom[geoms[a]], self._gripper_part_of_geom[geoms[b]]
            hit = (cube >= 0) & (part >= 0)
            touch[cube[hit], part[hit]] = True
        xyz = np.array([d.xpos[self._cube_body[c]] for c in self.colors])
        lifted = xyz[:, 2] > scene.CUBE_HALF + LIFT_MARGIN
        offset = np.abs(xyz[:, :2] - scene.CONTAINER_XY).max(axis=1)
        inside = offset < scene.CONTAINER_INNER_HALF
        holding = touch[:, 0] & touch[:, 1] & lifted
        packed = inside & (xyz[:, 2] < scene.CONTAINER_RIM_Z) & ~touch.any(axis=1)
        return np.concatenate([holding, packed, [not holding.any()]])

    # ---- perturbations -------------------------------------------------------------------

    def perturb(self, kind: str) -> tuple[bool, str]:
        if not isinstance(kind, str):
            return False, f"perturbation must be a string, got {type(kind).__name__}"
        words = kind.split()
        if len(words) != 2 or words[0] != "unpack":
            return False, f"unknown perturbation {kind!r}; known: 'unpack <color>'"
        color = words[1]
        if color not in self.colors:
            return False, f"unknown colour {color!r}; known: {', '.join(self.colors)}"
        j = self.colors.index(color)
        predicates = self.predicates()
        if not (predicates[j] or predicates[len(self.colors) + j]):
            return False, f"{color} is neither packed nor held"
        self._place_cube(color, scene.START_XY[color], self.start_noise_xy, START_NOISE_YAW)
        mujoco.mj_forward(self.model, self.data)
        return True, f"{color} moved back to its start region"

    def home_path(self, open_steps: int = 5, lift_steps: int = 10, move_steps: int = 15):
        """Actions that open the gripper where it is, lift it and carry it to its start pose:
        the safe stop after a failed skill, and where the next skill expects the arm."""
        x, y, z = self.data.mocap_pos[self._mocap]
        home = np.array(scene.GRIPPER_START)
        opening = [[x, y, z, 0.0]] * open_steps
        lift = [[x, y, z + (home[2] - z) * (i + 1) / lift_steps, 0.0] for i in range(lift_steps)]
        move = [[*(np.array([x, y]) + (home[:2] - [x, y]) * (i + 1) / move_steps), home[2], 0.0]
                for i in range(move_steps)]
        return np.asarray(opening + lift + move, dtype=np.float32)

    # ---- helpers -------------------------------------------------------------------------

    def _packed_option(self, options: dict | None) -> set[str]:
        if not options:
            return set()
        unknown_keys = set(options) - {"packed"}
        if unknown_keys:
            raise ValueError(f"unknown reset options {sorted(unknown_keys)}; known: ['packed']")
        packed = options["packed"]
        if isinstance(packed, str):
            raise ValueError(
                f"options['packed'] must be a list of colours, got the string {packed!r}"
            )
        unknown = [c for c in packed if c not in self.colors]
        if unknown:
            raise ValueError(
                f"unknown colours in options['packed']: {unknown}; known: {self.colors}"
            )
        return set(packed)

    def _place_cube(self, color: str, center_xy, noise_xy: float, noise_yaw: float) -> None:
        rng = self.np_random
        x, y = np.asarray(center_xy) + rng.uniform(-noise_xy, noise_xy, size=2)
        yaw = rng.uniform(-noise_yaw, noise_yaw)
        qadr, dadr = self._cube_qadr[color], self._cube_dadr[color]
        self.data.qpos[qadr : qadr + 7] = [
            x,
            y,
            scene.CUBE_HALF,
            np.cos(yaw / 2),
            0,
            0,
            np.sin(yaw / 2),
        ]
        self.data.qvel[dadr : dadr + 6] = 0.0

    def _state(self) -> np.ndarray:
        d = self.data
        parts = [d.xpos[self._gripper_body], [d.qpos[self._finger_qadr].sum()]]
        for c in self.colors:
            yaw = _yaw(d.xquat[self._cube_body[c]])
            parts.append(d.xpos[self._cube_body[c]])
            parts.append([np.sin(yaw), np.cos(yaw)])
        return np.concatenate(parts).astype(np.float32)

    def hold_action(self) -> np.ndarray:
        """The command that keeps the gripper where it is, open."""
        return np.array([*self.data.xpos[self._gripper_body], 0.0], dtype=np.float32)

    def observe(self):
        """The observation and info of the current state, e.g. right after a perturbation."""
        return self._observation(), self._info(self.predicates())

    def _observation(self):
        state = self._state()
        if self.obs_type == "state":
            return state
        return {"state": state, "pixels": self._render(self.camera_size, self.camera_size)}

    def _info(self, predicates: np.ndarray) -> dict:
        n = len(self.colors)
        packed_count = int(predicates[n : 2 * n].sum())
        return {
            "predicates": predicates,
            "success": packed_count == n,
            "packed_count": packed_count,
        }

    def _render(self, height: int, width: int) -> np.ndarray:
        renderer = self._renderers.get((height, width))
        if renderer is None:
            renderer = mujoco.Renderer(self.model, height, width)
            self._renderers[(height, width)] = renderer
        renderer.update_scene(self.data, camera=scene.CAMERA)
        return renderer.render()
