"""The one import node code makes: real rclpy when it imports, else pacts_ros.dds.

    from pacts_ros.backend import rclpy, Node, QoSProfile, qos_profile_latched, ...

PACTS_ROS_BACKEND=dds forces our layer even where rclpy exists (=rclpy makes its absence an
error); unset or `auto` picks rclpy when importable.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

_choice = os.environ.get("PACTS_ROS_BACKEND", "auto").strip().lower() or "auto"
if _choice not in ("auto", "rclpy", "dds"):
    raise ImportError(f"PACTS_ROS_BACKEND={_choice!r}: expected auto, rclpy or dds")


def _import_rclpy() -> ModuleType | None:
    if _choice == "dds":
        return None
    try:
        return importlib.import_module("rclpy")
    except ImportError:
        if _choice == "rclpy":
            raise
        return None


_rclpy = _import_rclpy()

if _rclpy is not None:
    BACKEND = "rclpy"
    rclpy = _rclpy
    from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
    from rclpy.clock import Clock
    from rclpy.duration import Duration
    from rclpy.executors import (
        ExternalShutdownException,
        MultiThreadedExecutor,
        SingleThreadedExecutor,
    )
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        QoSProfile,
        ReliabilityPolicy,
        qos_profile_sensor_data,
        qos_profile_services_default,
        qos_profile_system_default,
    )
    from rclpy.task import Future
    from rclpy.time import Time

    # rclpy has no name for latched state (e.g. /planner/status): reliable + transient_local.
    qos_profile_latched = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
else:
    BACKEND = "dds"
    from . import dds as rclpy
    from .dds.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
    from .dds.clock import Clock
    from .dds.duration import Duration
    from .dds.executors import (
        ExternalShutdownException,
        MultiThreadedExecutor,
        SingleThreadedExecutor,
    )
    from .dds.node import Node
    from .dds.parameter import Parameter
    from .dds.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        QoSProfile,
        ReliabilityPolicy,
        qos_profile_latched,
        qos_profile_sensor_data,
        qos_profile_services_default,
        qos_profile_system_default,
    )
    from .dds.task import Future
    from .dds.time import Time

__all__ = [
    "BACKEND",
    "Clock",
    "Duration",
    "DurabilityPolicy",
    "ExternalShutdownException",
    "Future",
    "HistoryPolicy",
    "MultiThreadedExecutor",
    "MutuallyExclusiveCallbackGroup",
    "Node",
    "Parameter",
    "QoSProfile",
    "ReentrantCallbackGroup",
    "ReliabilityPolicy",
    "SingleThreadedExecutor",
    "Time",
    "qos_profile_latched",
    "qos_profile_sensor_data",
    "qos_profile_services_default",
    "qos_profile_system_default",
    "rclpy",
]
