"""The node kinds as real processes: bad goals are refused while the planner keeps serving,
and a skill node killed with SIGKILL mid-plan is noticed by the planner."""

import os
import sys

import numpy as np
import pytest
from pacts_core.data.episodes import EpisodeSource
from pacts_core.data.windows import EpisodeArrays
from pacts_core.training.config import RunConfig, TrainConfig
from pacts_core.training.run import trainer_from_source
from ros_testing import Process, use_test_domain, wait_until

PREDICATES = ["(holding red)", "(holding green)", "(holding blue)", "(holding yellow)",
              "(packed red)", "(packed green)", "(packed blue)", "(packed yellow)",
              "(gripper_empty)"]


def untrained_cube_skill(tmp_path) -> str:
    """A one-step PACTS checkpoint with the cube-packing shapes: wiring only, it packs nothing."""
    rng = np.random.default_rng(0)
    episodes = [EpisodeArrays(state=rng.normal(size=(20, 24)).astype(np.float32),
                              action=rng.normal(size=(20, 4)).astype(np.float32),
                              predicates=np.zeros((20, 9), np.float32)) for _ in range(2)]
    source = EpisodeSource(episodes, [f"s{i}" for i in range(24)], ["x", "y", "z", "g"],
                           PREDICATES, ["pack_red"], 20.0)
    run = RunConfig(dataset="synthetic", output=str(tmp_path / "run"), skill="pack_red",
                    policy={"backbone": {"kind": "unet", "down_dims": [16, 32]},
                            "observation": {"state_hidden_dims": [16]}},
                    train=TrainConfig(steps=1, batch_size=4, warmup_steps=0))
    trainer = trainer_from_source(run, source)
    trainer.fit()
    return str(tmp_path / "run" / "last")


def node(*args: str) -> Process:
    return Process([sys.executable, "-P", "-m", "ros2_verbs.cli", "run", *args],
                   env={"OMP_NUM_THREADS": "1"})


@pytest.mark.slow
def test_planner_refuses_bad_goals_keeps_serving_and_notices_a_killed_skill(tmp_path):
    use_test_domain()
    checkpoint = untrained_cube_skill(tmp_path)
    skills = tmp_path / "skills.yaml"
    skills.write_text("pack_red: {action: '(pack red)', node: pack_red}\n")
    import rclpy
    from pacts_ros.graph_client import GraphClient

    processes = [
        node("pacts_ros", "sim_bridge_node", "--ros-args", "-p", "env:=cube_packing"),
        node("pacts_ros", "skill_node", "--ros-args", "-r", "__node:=pack_red",
             "-p", "skill:=pack_red", "-p", f"checkpoint:={checkpoint}"),
        node("pacts_ros", "planner_node", "--ros-args",
             "-p", f"skills:={skills}",
             "-p", "skill_timeout_s:=60.0", "-p", "skill_wait_s:=2.0"),
        node("pacts_ros", "lifecycle_manager", "--ros-args", "-p", "node_names:=[pack_red]"),
    ]
    rclpy.init()
    client = GraphClient(["pack_red"])
    try:
        try:
            client.wait_until_ready(timeout=180.0)
        except TimeoutError as exc:
            logs = "\n".join("\n".join(p.stderr[-20:]) for p in processes)
            raise AssertionError(f"{exc}\n{logs}") from None
        refused = client.set_goal("pack red please")
        assert not refused.accepted and "pack red please" in refused.message
        unknown = client.set_goal("(packed purple)")
        assert not unknown.accepted and "purple" in unknown.message
        run = client.set_goal("(packed red)")  # the planner still serves after bad input
        assert run.accepted and run.plan == ["(pack red)"]
        assert wait_until(lambda: client.status is not None
                          and client.status.active_skill == "pack_red", timeout=30.0)
        processes[1].proc.kill()  # SIGKILL the skill node mid-plan
        assert wait_until(lambda: run.ended_at is not None, timeout=30.0), run.message
        assert any("pack_red" in m and ("does not answer" in m or "no beliefs" in m)
                   for _, e, m in run.events if e == "skill_fault"), run.events
        assert run.state == 4  # FAILED, long before the 60 s skill timeout
        # Nothing respawns it here: the retry waits skill_wait_s for it, then names it.
        assert run.message == "skill pack_red never became active within 2 s", run.events
    finally:
        client.close()
        rclpy.try_shutdown()
        for process in processes:
            if process.proc.poll() is None:
                process.interrupt(timeout=30.0)
    assert all(p.proc.returncode == 0 for p in (processes[0], *processes[2:]))
    assert os.path.exists(checkpoint)


def test_a_graph_client_takes_no_remap_rules_from_its_launch_arguments(monkeypatch):
    """`pacts compose-eval ... models:=DIR` hands its NAME:=VALUE words to the launch file; rclpy
    reading them from sys.argv would remap the client's own names (here chatter -> elsewhere)."""
    use_test_domain()
    import rclpy
    from pacts_ros.graph_client import init_client_context
    from ros2_verbs.interfaces import msg_type

    monkeypatch.setattr(sys, "argv", ["pacts", "compose-eval", "chatter:=elsewhere"])
    init_client_context()
    try:
        probe = rclpy.create_node("argv_probe")
        publisher = probe.create_publisher(msg_type("std_msgs/msg/String"), "chatter", 1)
        assert publisher.topic_name == "/chatter"
        probe.destroy_node()
    finally:
        rclpy.shutdown()
