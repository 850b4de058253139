"""Which package may import which (docs/design.md section 2): no circle, and no import from
a lower layer to a higher one."""

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
OURS = ("pacts_core", "sim_bridge", "pacts_ros", "ros2_verbs")
# package -> packages of ours it must never import (module-level or inside functions)
FORBIDDEN = {
    "pacts_core": {"sim_bridge", "pacts_ros", "ros2_verbs"},
    "sim_bridge": {"pacts_ros", "ros2_verbs"},  # simulators: no ROS
    "pacts_ros": set(),
    "ros2_verbs": {"pacts_core", "sim_bridge", "pacts_ros"},
}
# pacts_ros modules that are clients of the stack, not nodes: they may use the tooling
PACTS_ROS_CLIENTS = {"demo.py", "graph_client.py", "compose_eval.py", "recording.py"}


def imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names & set(OURS)


def sources(package: str) -> list[Path]:
    return sorted((REPO / package / package).rglob("*.py"))


@pytest.mark.parametrize("package", OURS)
def test_no_package_imports_a_layer_it_must_not(package):
    """Also: nothing in sim_bridge imports rclpy (its node is pacts_ros sim_bridge_node)."""
    wrong = []
    for path in sources(package):
        forbidden = set(FORBIDDEN[package])
        if package == "pacts_ros" and path.name not in PACTS_ROS_CLIENTS:
            forbidden.add("ros2_verbs")
        wrong += [f"{path.relative_to(REPO)} imports {p}"
                  for p in sorted(imported_packages(path) & forbidden)]
        if package == "sim_bridge" and "rclpy" in path.read_text():
            wrong.append(f"{path.relative_to(REPO)} uses rclpy")
    assert not wrong, wrong


def test_the_package_graph_has_no_cycle():
    edges = {p: set().union(*(imported_packages(s) for s in sources(p))) - {p} for p in OURS}
    visiting, done = set(), set()

    def visit(package, trail):
        assert package not in visiting, f"import cycle: {' -> '.join(trail + [package])}"
        if package in done:
            return
        visiting.add(package)
        for target in sorted(edges[package]):
            visit(target, trail + [package])
        visiting.discard(package)
        done.add(package)

    for package in OURS:
        visit(package, [])
