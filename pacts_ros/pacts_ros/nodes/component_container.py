"""component_container: several nodes in one process on one multi-threaded executor, the rclpy
counterpart of rclcpp_components' container (what launch files' `node_container` starts).

    ros2 run pacts_ros component_container \
        --load pacts_ros::SkillNode "--ros-args -r __node:=pack_red -p checkpoint:=..." \
        --load pacts_ros::PlannerNode "--ros-args --params-file planner.yaml" \
        --ros-args -r __node:=pacts_container

A plugin `<package>::<Class>` names an entry point `Class` in the `rclpy_components` group of
the distribution `<package>`. Each node takes only its own arguments (use_global_arguments is
off), so the container's `-r __node:=` renames no component.
"""

import functools
import shlex
import sys
from importlib.metadata import PackageNotFoundError, distribution

from pacts_ros.spin import spin_nodes

COMPONENT_GROUP = "rclpy_components"


def find_component(plugin: str) -> type:
    """The node class a `<package>::<Class>` plugin name stands for."""
    package, sep, name = plugin.partition("::")
    if not sep or not package or not name:
        raise ValueError(f"plugin {plugin!r}: expected '<package>::<Class>'")
    try:
        entries = [e for e in distribution(package).entry_points if e.group == COMPONENT_GROUP]
    except PackageNotFoundError:
        raise ValueError(f"plugin {plugin!r}: package {package!r} is not installed") from None
    for entry in entries:
        if entry.name == name:
            return entry.load()
    known = ", ".join(sorted(f"{package}::{e.name}" for e in entries)) or "none"
    raise ValueError(f"plugin {plugin!r} not found; {package} offers: {known}")


def parse_loads(argv: list[str]) -> tuple[list[tuple[str, list[str]]], list[str]]:
    """Split `--load PLUGIN ARGS` pairs from the container's own arguments."""
    loads, rest, index = [], [], 0
    while index < len(argv):
        if argv[index] == "--load":
            if index + 2 >= len(argv):
                raise ValueError("--load takes a plugin and its node arguments (one string)")
            loads.append((argv[index + 1], shlex.split(argv[index + 2])))
            index += 3
        else:
            rest.append(argv[index])
            index += 1
    return loads, rest


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    loads, rest = parse_loads(argv[1:])
    if not loads:
        print("component_container: nothing to load (give --load PLUGIN ARGS)", file=sys.stderr)
        return 1
    factories = [functools.partial(find_component(plugin), cli_args=args,
                                   use_global_arguments=False) for plugin, args in loads]
    return spin_nodes(factories, [argv[0], *rest])
