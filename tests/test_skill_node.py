"""Skill and planner nodes in this process: what they refuse (observations, parameter sets) and
what they take, and an image-conditioned skill running in the receding-horizon loop."""

import numpy as np
import pytest
import rclpy
from pacts_core.data.normalize import MinMaxNormalizer
from pacts_core.inference import SkillPolicy
from pacts_core.models.configs import (
    APPROACHES,
    DDPMConfig,
    ObservationConfig,
    UnetConfig,
)
from pacts_core.models.policies import make_policy
from pacts_ros.nodes.skill_runner import SkillRunner, check_state_names
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from ros_testing import use_test_domain


def camera_policy() -> SkillPolicy:
    config = APPROACHES["pacts"](
        horizon=8, action_dim=3, predicate_names=("(a)", "(b)"),
        observation=ObservationConfig(state_dim=5, n_obs_steps=2, state_hidden_dims=(16,),
                                      image_shape=(32, 32), crop_shape=(28, 28),
                                      image_feature_dim=8),
        backbone=UnetConfig(down_dims=(16, 32)), objective=DDPMConfig(num_inference_steps=2))
    return SkillPolicy(make_policy(config), MinMaxNormalizer(-np.ones(5), np.ones(5)),
                       MinMaxNormalizer(-np.ones(3), np.ones(3)),
                       {"skill": "cam", "state_names": [f"s{i}" for i in range(5)]})


def test_an_image_conditioned_skill_warms_up_and_samples_from_camera_frames():
    runner = SkillRunner(camera_policy(), execute_steps=4)
    runner.warm_up()  # with blank frames: the shape the checkpoint expects
    runner.enable(True)
    state = np.zeros(5, np.float32)
    with pytest.raises(ValueError, match="needs camera images; none yet"):
        runner.observe(state)
    with pytest.raises(ValueError, match=r"camera image has shape \(16, 16, 3\).*\(32, 32, 3\)"):
        runner.observe(state, np.zeros((16, 16, 3), np.uint8))
    frame = np.random.default_rng(0).integers(0, 256, (32, 32, 3), dtype=np.uint8)
    sample = runner.observe(state, frame)
    assert sample.actions.shape == (8, 3) and sample.beliefs.shape == (8, 2)
    assert len(runner.images) == 2  # the history is padded with the first frame


@pytest.mark.parametrize("names, problem", [
    (["s1", "s0", "s2"], "another order.*'s1' at position 0, expected 's0'"),
    (["s0", "s1", "sx"], r"missing \['s2'\], unexpected \['sx'\]"),
])
def test_state_names_must_be_the_checkpoints(names, problem):
    check_state_names(["s0", "s1", "s2"], ["s0", "s1", "s2"], "k")
    check_state_names([], ["s0", "s1", "s2"], "k")  # an unnamed state is checked by length
    with pytest.raises(ValueError, match=problem):
        check_state_names(names, ["s0", "s1", "s2"], "k")


@pytest.fixture()
def ros_context():
    use_test_domain()
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.shutdown(context=context)


def refused(node, name, value) -> str:
    result = node.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful, f"{name}={value!r} was taken"
    return result.reason


def test_skill_node_parameters_take_effect_or_are_refused_with_a_reason(ros_context):
    from pacts_ros.nodes.skill_node import SkillNode

    node = SkillNode(context=ros_context, cli_args=[
        "--ros-args", "-r", "__node:=pack_red", "-p", "checkpoint:=models/cube_packing/pack_red"])
    try:
        assert node.get_name() == "pack_red" and node.skill == "pack_red"
        assert node.runner is None  # the model loads on configure, not at construction
        assert node.set_parameters([Parameter("execute_steps", value=6)])[0].successful
        assert node.set_parameters([Parameter("belief_samples", value=4)])[0].successful
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
        assert node.runner.execute_steps == 6  # a value set before configure is what it uses
        assert node.runner.policy.belief_samples == 4
        assert node.set_parameters([Parameter("belief_samples", value=2)])[0].successful
        assert node.runner.policy.belief_samples == 2  # live
        assert refused(node, "belief_samples", 0)  # below the descriptor's range
        assert "read-only" in refused(node, "checkpoint", "models/cube_packing/pack_blue")
        assert "execute_steps must be in [1, 16], got 17" in refused(node, "execute_steps", 17)
        assert refused(node, "threshold", 1.5)  # outside the descriptor's range
        assert refused(node, "threshold", 1.0)  # 0 and 1 are outside it too
        assert node.set_parameters([Parameter("execute_steps", value=4)])[0].successful
        assert node.runner.execute_steps == 4
        assert node.get_parameter("execute_steps").value == 4
        descriptor = node.describe_parameter("threshold")
        assert descriptor.floating_point_range[0].to_value == 0.99 and descriptor.description
    finally:
        node.destroy_node()


@pytest.mark.parametrize("node_class", ["SkillNode", "PlannerNode"])
def test_a_threshold_outside_its_range_is_refused_at_start_up_as_it_is_live(ros_context,
                                                                            node_class):
    from pacts_ros.nodes import planner_node, skill_node
    from rclpy.exceptions import InvalidParameterValueException

    cls = {"SkillNode": skill_node.SkillNode, "PlannerNode": planner_node.PlannerNode}[node_class]
    args = ["--ros-args", "-p", "threshold:=1.0", "-p", "checkpoint:=models/cube_packing/pack_red"]
    with pytest.raises(InvalidParameterValueException, match="threshold"):
        cls(context=ros_context, cli_args=args)


def test_planner_parameters_take_effect_or_are_refused_with_a_reason(ros_context):
    from pacts_ros.nodes.planner_node import PlannerNode

    node = PlannerNode(context=ros_context)
    try:
        assert node.set_parameters([Parameter("threshold", value=0.7)])[0].successful
        assert node.executor_.config.threshold == 0.7
        assert refused(node, "threshold", 1.0)  # the descriptor's range: [0.01, 0.99]
        assert node.executor_.config.threshold == 0.7  # a refused set changes nothing
        assert "read-only" in refused(node, "domain", "pddl/push_barrier/domain.pddl")
        assert refused(node, "debounce", 0)  # below the descriptor's range
        assert refused(node, "max_replans", "many")  # wrong type
        assert node.describe_parameter("state_source").read_only
    finally:
        node.destroy_node()


def test_a_skill_samples_ahead_of_its_last_rows():
    runner = SkillRunner(camera_policy(), execute_steps=4, sample_ahead=1)
    runner.enable(True)
    frame = np.zeros((32, 32, 3), np.uint8)
    sampled = [runner.observe(np.zeros(5, np.float32), frame) is not None for _ in range(7)]
    assert sampled == [True, False, False, True, False, False, True]  # every 4 - 1 steps
    with pytest.raises(ValueError, match=r"sample_ahead_steps must be in \[0, 3\]"):
        SkillRunner(camera_policy(), execute_steps=4, sample_ahead=4)


def test_a_preempted_goal_ends_with_its_own_goal_and_plan_in_the_result(ros_context):
    """No skill node is up, so each goal waits for its skill: the first is preempted by the
    second, by the action and by the service."""
    from pacts_ros.nodes.planner_node import PlannerNode
    from pacts_ros.spin import BackgroundSpin
    from rclpy.action import ActionClient
    from rclpy.executors import SingleThreadedExecutor
    from ros2_verbs.interfaces import msg_type
    from ros_testing import wait_until

    ExecuteGoal = msg_type("pacts_interfaces/action/ExecuteGoal")
    SetGoal = msg_type("pacts_interfaces/srv/SetGoal")
    planner = PlannerNode(context=ros_context)
    client = rclpy.create_node("preempting_client", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(planner)
    executor.add_node(client)
    spinner = BackgroundSpin(executor)
    try:
        action = ActionClient(client, ExecuteGoal, "/planner/execute_goal")
        assert action.wait_for_server(timeout_sec=10.0)

        def send(goal):
            sent = action.send_goal_async(ExecuteGoal.Goal(goal=goal))
            assert wait_until(sent.done, 10.0) and sent.result().accepted
            return sent.result().get_result_async()

        first = send("(packed red)")
        assert wait_until(lambda: planner.executor_.plan == ("(pack red)",), 10.0)
        second = send("(packed blue)")  # preempts the first
        assert wait_until(first.done, 10.0)
        result = first.result().result
        assert not result.success and result.plan == ["(pack red)"]
        assert result.message == "goal (packed red) preempted by goal (packed blue)"
        set_goal = client.create_client(SetGoal, "/planner/set_goal")
        answer = set_goal.call_async(SetGoal.Request(goal="(packed green)"))
        assert wait_until(answer.done, 10.0) and answer.result().accepted
        assert wait_until(second.done, 10.0)
        result = second.result().result
        assert result.plan == ["(pack blue)"]
        assert result.message == "goal (packed blue) preempted by goal (packed green)"
    finally:
        spinner.stop()
        client.destroy_node()
        planner.destroy_node()
