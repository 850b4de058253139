"""rclpy.utilities."""

from .arguments import remove_ros_args
from .context import get_default_context


def ok(context=None) -> bool:  # noqa: ANN001 - rclpy's signature
    return (context or get_default_context()).ok()


__all__ = ["get_default_context", "ok", "remove_ros_args"]
