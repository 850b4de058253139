"""The stack driven by a stock rclpy client in a process of its own (tests/ros_external_client.py,
no project imports): node list, /observation, a goal by SetGoal, one by the ExecuteGoal action
(feedback, result), a cancel honoured, bad goals refused with a reason, the node still serving."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from ros_testing import Process, use_test_domain

TESTS = Path(__file__).resolve().parent
SUCCEEDED, CANCELED, ABORTED = 4, 5, 6  # action_msgs/msg/GoalStatus


@pytest.mark.slow
def test_a_stock_rclpy_client_drives_the_stack(tmp_path):
    use_test_domain()
    stack = Process([sys.executable, "-P", "-m", "ros2_verbs.cli", "launch", "pacts_ros",
                     "cube_packing.launch.yaml", "container:=true", "camera:=false"],
                    env={"OMP_NUM_THREADS": "1", "ROS_LOG_DIR": str(tmp_path / "log")})
    try:
        client = subprocess.run([sys.executable, "-P", str(TESTS / "ros_external_client.py")],
                                capture_output=True, text=True, timeout=400, cwd=tmp_path)
    finally:
        code = stack.interrupt(timeout=60.0)
    log = "\n".join(stack.stdout[-40:])
    assert client.stdout.strip(), client.stderr[-3000:] + log
    seen = json.loads(client.stdout.strip().splitlines()[-1])
    assert {"/sim_bridge", "/planner", "/pack_red", "/pack_green", "/pack_blue",
            "/pack_yellow"} <= set(seen["nodes"]), seen
    assert seen["observations"] > 0

    assert seen["service_goal"] == {"accepted": True, "plan": ["(pack red)"], "state": 3}, \
        (seen, log)

    action = seen["action_goal"]
    assert action["accepted"] and action["status"] == SUCCEEDED and action["success"], action
    assert action["plan"] == ["(pack green)"] and "(packed green)" in action["final_state"]
    assert "pack_green" in action["feedback_skills"] and 3 in action["feedback_states"], action

    cancel = seen["cancel"]
    assert cancel["cancel_accepted"] and cancel["status"] == CANCELED, cancel
    assert cancel["seconds"] < 0.5, cancel  # the planner ticks at 20 Hz: a period is 50 ms
    assert cancel["actions_after_cancel"] == 0, cancel  # the skill was stopped

    assert not seen["bad_service_goal"]["accepted"]
    assert "purple" in seen["bad_service_goal"]["message"], seen["bad_service_goal"]
    bad = seen["bad_action_goal"]
    assert bad["status"] == ABORTED and not bad["success"] and bad["message"], bad

    assert seen["after"]["accepted"] and seen["after"]["plan"] == [], seen["after"]
    assert code == 0, log  # Ctrl-C brought both containers down cleanly
