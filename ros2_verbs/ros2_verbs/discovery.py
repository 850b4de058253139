"""Safe network defaults: the stack stays on this machine, on a domain of its own, unless the
user says otherwise (ROS_AUTOMATIC_DISCOVERY_RANGE, ROS_DOMAIN_ID; docs/ros.md)."""

import os
from collections.abc import MutableMapping

# Not 0, Jazzy's default: a demo never shares its topics with another ROS 2 system by accident.
DEFAULT_DOMAIN_ID = "42"


def use_safe_defaults(environ: MutableMapping[str, str] = os.environ) -> None:
    """Loopback discovery and domain 42 where the user set neither; before rclpy.init, and
    inherited by every process started from here."""
    environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    environ.setdefault("ROS_DOMAIN_ID", DEFAULT_DOMAIN_ID)
