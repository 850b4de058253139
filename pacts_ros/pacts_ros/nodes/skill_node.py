"""skill_node: one learned PACTS skill on the ROS graph.

    ros2 run pacts_ros skill_node --ros-args -r __node:=pack_red \
        -p skill:=pack_red -p checkpoint:=models/cube_packing/pack_red
"""

import sys
import time

import numpy as np
from pacts_core.inference import load_policy

from pacts_ros.backend import ExternalShutdownException, Node, rclpy
from pacts_ros.interfaces import msg_type
from pacts_ros.nodes.skill_runner import SkillRunner
from pacts_ros.paths import shared_file

Observation = msg_type("pacts_interfaces/msg/Observation")
ActionChunk = msg_type("pacts_interfaces/msg/ActionChunk")
PredicateBeliefs = msg_type("pacts_interfaces/msg/PredicateBeliefs")
SetBool = msg_type("std_srvs/srv/SetBool")
DiagnosticArray = msg_type("diagnostic_msgs/msg/DiagnosticArray")
DiagnosticStatus = msg_type("diagnostic_msgs/msg/DiagnosticStatus")
KeyValue = msg_type("diagnostic_msgs/msg/KeyValue")
Header = msg_type("std_msgs/msg/Header")


class SkillNode(Node):
    def __init__(self):
        super().__init__("skill")
        self.skill = self.declare_parameter("skill", self.get_name()).value
        checkpoint = self.declare_parameter("checkpoint", "").value
        sampler_steps = self.declare_parameter("sampler_steps", 0).value
        execute_steps = self.declare_parameter("execute_steps", 8).value
        self.threshold = self.declare_parameter("threshold", 0.5).value
        device = self.declare_parameter("device", "cpu").value
        if not checkpoint:
            raise ValueError(f"skill_node {self.get_name()}: parameter 'checkpoint' is required")
        policy = load_policy(shared_file(checkpoint), device=device, compile="trace")
        if sampler_steps > 0:
            policy.set_sampler_steps(sampler_steps)
        if policy.predicate_names == [] or policy.config.approach not in ("pacts",):
            raise ValueError(
                f"checkpoint {checkpoint} is a '{policy.config.approach}' policy; "
                "skill_node runs PACTS skills (actions and beliefs)"
            )
        for _ in range(3):  # TorchScript optimises on its first calls: pay that before any goal
            policy.sample(np.zeros((policy.n_obs_steps, policy.state_dim), np.float32))
        self.runner = SkillRunner(policy, execute_steps=execute_steps)
        self.action_pub = self.create_publisher(ActionChunk, "/action", 10)
        self.beliefs_pub = self.create_publisher(PredicateBeliefs, "~/beliefs", 10)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        # Depth 1: a node that falls behind acts on the freshest state, never on a backlog.
        self.create_subscription(Observation, "/observation", self.on_observation, 1)
        self.create_service(SetBool, "~/enable", self.on_enable)
        self.create_timer(1.0, self.publish_diagnostics)
        self.latencies: list[float] = []
        self.sample_times: list[float] = []
        self.get_logger().info(
            f"skill {self.skill} from {checkpoint}: horizon {policy.horizon}, "
            f"{len(policy.predicate_names)} predicates, execute {execute_steps}"
        )

    def on_enable(self, request, response):
        self.runner.enable(bool(request.data))
        response.success = True
        response.message = f"{self.skill} {'enabled' if request.data else 'disabled'}"
        self.get_logger().info(response.message)
        return response

    def on_observation(self, msg) -> None:
        try:
            sample = self.runner.observe(np.asarray(msg.state, np.float32))
        except ValueError as exc:
            self.get_logger().error(f"{self.skill}: refused observation: {exc}")
            return
        if sample is None:
            return
        stamp = self.get_clock().now().to_msg()
        policy = self.runner.policy
        horizon, dim = sample.actions.shape
        self.action_pub.publish(
            ActionChunk(
                header=Header(stamp=stamp, frame_id="world"),
                skill=self.skill,
                horizon=horizon,
                action_dim=dim,
                actions=sample.actions.reshape(-1).astype(np.float32),
                execute_steps=self.runner.execute_steps,
            )
        )
        self.beliefs_pub.publish(
            PredicateBeliefs(
                header=Header(stamp=stamp, frame_id="world"),
                skill=self.skill,
                names=policy.predicate_names,
                horizon=horizon,
                beliefs=sample.beliefs.reshape(-1).astype(np.float32),
                next_state=[bool(b >= self.threshold) for b in sample.beliefs[0]],
            )
        )
        self.latencies.append(sample.latency_s)
        self.sample_times.append(time.monotonic())

    def publish_diagnostics(self) -> None:
        now = time.monotonic()
        recent = [t for t in self.sample_times if now - t <= 5.0]
        self.sample_times = recent
        latencies, self.latencies = self.latencies[-50:], []
        values = {
            "enabled": str(self.runner.enabled),
            "samples": str(self.runner.samples),
            "sample_rate_hz": f"{len(recent) / 5.0:.2f}",
            "control_rate_hz": f"{len(recent) * self.runner.execute_steps / 5.0:.2f}",
        }
        if latencies:
            values["inference_ms_median"] = f"{1000 * float(np.median(latencies)):.2f}"
            values["inference_ms_max"] = f"{1000 * max(latencies):.2f}"
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name=f"{self.get_name()}: skill {self.skill}",
            message="running" if self.runner.enabled else "idle",
            hardware_id=self.skill,
            values=[KeyValue(key=k, value=v) for k, v in values.items()],
        )
        self.diagnostics_pub.publish(
            DiagnosticArray(header=Header(stamp=self.get_clock().now().to_msg()), status=[status])
        )


def main(args=None):
    rclpy.init(args=args if args is not None else sys.argv)
    node = SkillNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
