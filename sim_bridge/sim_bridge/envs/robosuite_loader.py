"""Loads robosuite quietly and builds its environments the way the PACTS envs drive them:
a Panda on an OSC_POSE controller taking absolute world-frame poses, seeded replayably."""

import contextlib
import logging
import os
import sys
import types

# The GL backend is chosen when mujoco is imported; EGL renders headless.
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

CONTROL_HZ = 20
CAMERA = "agentview"

# robosuite reads `robosuite.macros_private` when it is imported; without one it warns at every
# import. Ours silences its console below errors and delivers images upright (OpenCV order).
_MACROS = types.ModuleType("robosuite.macros_private")
_MACROS.CONSOLE_LOGGING_LEVEL = "ERROR"
_MACROS.FILE_LOGGING_LEVEL = None
_MACROS.IMAGE_CONVENTION = "opencv"


def robosuite():
    """The robosuite module, imported once with our macros and nothing printed."""
    if "robosuite" not in sys.modules:
        sys.modules.setdefault("robosuite.macros_private", _MACROS)
        with contextlib.redirect_stdout(sys.stderr):  # robosuite prints its optional-model notes
            import robosuite as suite  # noqa: F401
        logging.getLogger("robosuite_logs").setLevel(logging.ERROR)
    return sys.modules["robosuite"]


def absolute_pose_controller() -> dict:
    """The Panda's BASIC composite controller with its arm on OSC_POSE taking absolute poses
    (position and rotation vector) in the world frame."""
    from robosuite.controllers import load_composite_controller_config

    robosuite()
    config = load_composite_controller_config(controller="BASIC", robot="Panda")
    arm = config["body_parts"]["right"]
    arm["input_type"] = "absolute"
    arm["input_ref_frame"] = "world"
    return config


def make(task: str, *, camera: bool, camera_size: int, horizon: int, **task_kwargs):
    """A robosuite task with the Panda, at CONTROL_HZ, never ending by itself (the gymnasium
    wrapper's time limit ends episodes)."""
    suite = robosuite()
    return suite.make(
        task,
        robots="Panda",
        controller_configs=absolute_pose_controller(),
        has_renderer=False,
        has_offscreen_renderer=camera,
        use_camera_obs=camera,
        camera_names=CAMERA,
        camera_heights=camera_size,
        camera_widths=camera_size,
        control_freq=CONTROL_HZ,
        horizon=horizon,
        ignore_done=True,
        reward_shaping=False,
        **task_kwargs,
    )


@contextlib.contextmanager
def seeded_global_numpy(seed: int | list[int] | None):
    """robosuite 1.5.1's placement samplers and initial joint noise draw from numpy's global
    generator and its tasks take no seed: seed it for the block, then give back its state."""
    if seed is None:
        yield
        return
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(saved)
