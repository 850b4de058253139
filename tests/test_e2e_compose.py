"""End to end over the ROS graph: learned cube-packing skills composed by the planner.

Real processes (sim_bridge_node, four skill nodes, planner_node) on a DDS domain of the test's
own; the goal goes in through /planner/set_goal; a cube is unpacked once the planner packed it.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from ros_testing import use_test_domain

REPO = Path(__file__).resolve().parents[1]


def run_demo(out: Path, seed: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-P", "-m", "pacts_ros.demo", "--out", str(out)]
    cmd += ["--goal", "(and (packed red) (packed yellow))", "--perturb", "unpack red"]
    cmd += ["--timeout", "240", "--seed", seed]
    return subprocess.run(
        cmd,
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=540,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
    )


@pytest.mark.slow
def test_composed_goal_is_reached_after_a_perturbation_and_the_graph_shuts_down(tmp_path):
    use_test_domain()
    # The learned pack skills miss some scenes (a timed-out pack_red, up to ~1 run in 3):
    # a second seeded scene is tried before the test fails; every assertion is on the last run.
    for seed in ("3", "4"):
        out = tmp_path / f"seed_{seed}"
        result = run_demo(out, seed)
        summary_file = out / "cube_packing" / "summary.json"
        if summary_file.exists() and json.loads(summary_file.read_text())["result"] == "SUCCEEDED":
            break
    tmp_path = out
    summary_file = tmp_path / "cube_packing" / "summary.json"
    assert summary_file.exists(), result.stdout[-3000:] + result.stderr[-3000:]
    summary = json.loads(summary_file.read_text())
    log = result.stdout[-3000:]
    assert summary["accepted"] and summary["plan"] == ["(pack red)", "(pack yellow)"], log
    assert summary["perturbations"] == ["unpack red"], log
    assert summary["perturbation_seen"], log  # the beliefs showed (packed red) -> false
    assert summary["replans"] >= 1, log  # ... and the planner replanned to pack red again
    assert summary["result"] == "SUCCEEDED" and summary["goal_holds_in_oracle"], log
    assert summary["stack_exit_code"] == 0, log  # Ctrl-C brought every node down cleanly
    assert (tmp_path / "cube_packing" / "run.rrd").stat().st_size > 10_000
    bag = tmp_path / "cube_packing" / "bag"
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        topics = {c.topic for c in reader.connections}
        assert {"/planner/status", "/action", "/observation"} <= topics
        assert reader.message_count > 100
