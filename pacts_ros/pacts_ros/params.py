"""Declaring node parameters with descriptors, and the on-set answer, in one place.

    threshold = declare(node, "threshold", 0.5, "belief >= threshold is true", bounds=(0.0, 1.0))
    checkpoint = declare(node, "checkpoint", "", "skill checkpoint folder", read_only=True)

rclpy refuses a set outside `bounds` or of a read-only parameter with a reason of its own;
`apply_changes` turns a node's own validation (a ValueError) into a refused set.
"""

from collections.abc import Callable, Iterable
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

# A belief threshold must lie strictly inside (0, 1) (0 or 1 would make every atom, or none,
# true); a descriptor range is inclusive, so it advertises the closed range that is accepted.
THRESHOLD_BOUNDS = (0.01, 0.99)


def declare(node: Node, name: str, default: Any, description: str, *, read_only: bool = False,
            bounds: tuple[float, float] | None = None) -> Any:
    """Declare `name` with a typed descriptor and return its (possibly overridden) value."""
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if bounds is not None and isinstance(default, bool):
        raise TypeError(f"parameter {name!r}: a bool takes no bounds")
    if bounds is not None and isinstance(default, int):
        descriptor.integer_range = [IntegerRange(from_value=int(bounds[0]),
                                                 to_value=int(bounds[1]), step=1)]
    elif bounds is not None:
        descriptor.floating_point_range = [FloatingPointRange(from_value=float(bounds[0]),
                                                              to_value=float(bounds[1]), step=0.0)]
    if read_only:
        descriptor.additional_constraints = "read-only: takes effect at start-up only"
    return node.declare_parameter(name, default, descriptor).value


def apply_changes(parameters: Iterable[Parameter], live: Iterable[str],
                  apply: Callable[[dict[str, Any]], None]) -> SetParametersResult:
    """Hand the `live` parameters among `parameters` to `apply` as {name: value}; a ValueError it
    raises refuses the whole set with its message as the reason."""
    changes = {p.name: p.value for p in parameters if p.name in set(live)}
    if not changes:
        return SetParametersResult(successful=True)
    try:
        apply(changes)
    except ValueError as exc:
        return SetParametersResult(successful=False, reason=str(exc))
    return SetParametersResult(successful=True)
