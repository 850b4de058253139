"""sim_bridge_node with env:=robosuite_pick_place as a real process on the ROS graph: it publishes
the Panda's state and the oracle at 20 Hz, and answers /sim_bridge/perturb and /sim_bridge/home."""

import pytest
from ros_testing import Process, cli, use_test_domain

use_test_domain()


@pytest.fixture(scope="module")
def bridge():
    process = Process([__import__("sys").executable, "-P", "-m", "ros2_verbs.cli", "run",
                       "pacts_ros", "sim_bridge_node", "--ros-args", "-p",
                       "env:=robosuite_pick_place", "-p", "seed:=3"],
                      env={"OMP_NUM_THREADS": "1"})
    process.wait_for_line("robosuite_pick_place at 20 Hz", timeout=120, stream="stderr")
    yield process
    assert process.interrupt(timeout=30) == 0


@pytest.mark.slow
def test_the_bridge_publishes_the_panda_state_and_the_oracle(bridge):
    once = ("--once", "--timeout", "30")
    out = cli("topic", "echo", "/observation", *once, "--field", "state_names").stdout
    assert "'eef_x', 'eef_y', 'eef_z', 'eef_yaw', 'finger_opening', 'milk_x'" in out
    out = cli("topic", "echo", "/oracle/predicates", *once, "--field", "names").stdout
    assert "'(grasped milk)'" in out and "'(in_bin can)'" in out and "'(gripper_empty)'" in out
    for _ in range(2):  # a fresh CLI node on a loaded machine may not discover it in time
        hz = cli("topic", "hz", "/observation", "--window", "20", "--duration", "3").stdout
        if "average rate:" in hz:
            break
    assert "average rate:" in hz, hz
    rate = float(hz.split("average rate:")[-1].split()[0])
    assert 15.0 < rate < 25.0, hz  # 20 Hz; a loaded CI machine may run a little behind


@pytest.mark.slow
def test_perturb_and_home_answer_over_the_graph(bridge):
    call = ("service", "call", "/sim_bridge/perturb", "pacts_interfaces/srv/Perturb")
    out = cli(*call, "{kind: drop}").stdout
    assert "success=False" in out and "holds nothing to drop" in out
    out = cli(*call, "{kind: knock toast}").stdout
    assert "success=False" in out and "unknown object 'toast'" in out
    out = cli("service", "call", "/sim_bridge/home", "std_srvs/srv/Trigger").stdout
    assert "success=True" in out and "going home in 40 steps" in out
