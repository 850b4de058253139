"""MJCF of the cube-packing scene and the layout constants the env, oracle and expert share."""

COLORS = ("red", "green", "blue", "yellow")
RGBA = {
    "red": "0.85 0.15 0.15 1",
    "green": "0.15 0.7 0.2 1",
    "blue": "0.15 0.3 0.85 1",
    "yellow": "0.9 0.8 0.1 1",
}

CUBE_HALF = 0.02  # 4 cm cubes
CUBE_MASS = 0.05
# Start region centres (x, y); the fingers close along y, so neighbours in y sit 20 cm apart.
START_XY = {
    "red": (-0.05, 0.10),
    "green": (-0.05, -0.10),
    "blue": (-0.17, 0.10),
    "yellow": (-0.17, -0.10),
}
CONTAINER_XY = (0.14, 0.0)
CONTAINER_INNER_HALF = 0.07  # 14 cm open container
CONTAINER_WALL = 0.01
CONTAINER_RIM_Z = 0.05
# One slot per colour in the 2 x 2 container layout; 3 cm between cubes leaves room for a finger.
SLOT_OFFSET = 0.035
SLOT_XY = {
    "red": (CONTAINER_XY[0] - SLOT_OFFSET, CONTAINER_XY[1] + SLOT_OFFSET),
    "green": (CONTAINER_XY[0] - SLOT_OFFSET, CONTAINER_XY[1] - SLOT_OFFSET),
    "blue": (CONTAINER_XY[0] + SLOT_OFFSET, CONTAINER_XY[1] + SLOT_OFFSET),
    "yellow": (CONTAINER_XY[0] + SLOT_OFFSET, CONTAINER_XY[1] - SLOT_OFFSET),
}

GRIPPER_START = (0.0, 0.0, 0.14)
FINGER_OPEN = 0.04  # half-gap of the open gripper: an 8 cm gap takes a cube yawed by 17 deg
FINGER_HALF_THICKNESS = 0.004
WORKSPACE_LOW = (-0.30, -0.25, 0.005)
WORKSPACE_HIGH = (0.30, 0.25, 0.25)

SUBSTEPS = 25
TIMESTEP = 0.002
CAMERA = "front"


def _cube(color: str) -> str:
    x, y = START_XY[color]
    return f"""
    <body name="{color}" pos="{x} {y} {CUBE_HALF}">
      <freejoint name="{color}_joint"/>
      <geom name="{color}_geom" type="box" size="{CUBE_HALF} {CUBE_HALF} {CUBE_HALF}"
            mass="{CUBE_MASS}" rgba="{RGBA[color]}" friction="1 0.005 0.0001"/>
    </body>"""


def _container() -> str:
    cx, cy = CONTAINER_XY
    h = CONTAINER_RIM_Z / 2
    off = CONTAINER_INNER_HALF + CONTAINER_WALL / 2
    long_half = CONTAINER_INNER_HALF + CONTAINER_WALL
    walls = [
        ("container_wall_px", cx + off, cy, CONTAINER_WALL / 2, long_half),
        ("container_wall_nx", cx - off, cy, CONTAINER_WALL / 2, long_half),
        ("container_wall_py", cx, cy + off, long_half, CONTAINER_WALL / 2),
        ("container_wall_ny", cx, cy - off, long_half, CONTAINER_WALL / 2),
    ]
    return "".join(
        f'\n    <geom name="{name}" type="box" pos="{x} {y} {h}" size="{sx} {sy} {h}"'
        ' rgba="0.55 0.4 0.25 1"/>'
        for name, x, y, sx, sy in walls
    )


def _finger(side: str, sign: int) -> str:
    # The finger body slides along +-y; its inner face sits at the joint position (the half-gap).
    t = FINGER_HALF_THICKNESS
    return f"""
      <body name="{side}_finger" gravcomp="1">
        <joint name="{side}_finger_joint" type="slide" axis="0 {sign} 0" range="0 {FINGER_OPEN}"
               armature="0.001" damping="0.5"/>
        <geom name="{side}_pad" type="box" pos="0 {sign * t} 0.004" size="0.01 {t} 0.022"
              mass="0.02" rgba="0.2 0.2 0.2 1" friction="1.5 0.02 0.001" condim="4"/>
      </body>"""


def scene_xml() -> str:
    gx, gy, gz = GRIPPER_START
    cubes = "".join(_cube(c) for c in COLORS)
    # A box table (a plane is drawn as a subdivided grid) and no MSAA: 96 x 96 frames ~4x faster
    # on Mesa llvmpipe.
    return f"""<mujoco model="cube_packing">
  <compiler angle="radian"/>
  <option timestep="{TIMESTEP}" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="640" offheight="480"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.82 0.8" rgb2="0.74 0.74 0.72"
             width="256" height="256"/>
    <material name="table" texture="grid" texrepeat="12 12"/>
  </asset>
  <worldbody>
    <light pos="0 -0.3 1.2" dir="0 0.2 -1" castshadow="false" diffuse="0.8 0.8 0.8"/>
    <light pos="0 0.5 0.8" dir="0 -0.5 -1" castshadow="false" diffuse="0.3 0.3 0.3"/>
    <camera name="{CAMERA}" pos="-0.01 -0.36 0.56" xyaxes="1 0 0 0 0.56 0.36" fovy="45"/>
    <geom name="table" type="box" pos="0 0 -0.01" size="0.8 0.8 0.01" material="table"/>
    {_container()}{cubes}
    <body name="target" mocap="true" pos="{gx} {gy} {gz}"/>
    <body name="gripper" pos="{gx} {gy} {gz}" gravcomp="1">
      <freejoint name="gripper_joint"/>
      <geom name="palm" type="box" pos="0 0 0.031" size="0.012 0.052 0.005" mass="0.3"
            rgba="0.3 0.3 0.35 1"/>{_finger("left", 1)}{_finger("right", -1)}
    </body>
  </worldbody>
  <contact>
    <exclude body1="left_finger" body2="right_finger"/>
  </contact>
  <equality>
    <weld body1="target" body2="gripper" solref="0.01 1"/>
  </equality>
  <actuator>
    <position name="left_finger_act" joint="left_finger_joint" kp="300" dampratio="1"
              ctrlrange="0 {FINGER_OPEN}"/>
    <position name="right_finger_act" joint="right_finger_joint" kp="300" dampratio="1"
              ctrlrange="0 {FINGER_OPEN}"/>
  </actuator>
</mujoco>
"""
