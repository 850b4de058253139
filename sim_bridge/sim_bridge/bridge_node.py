"""sim_bridge_node: the simulator standing in for the robot on the ROS graph.

ros2 run sim_bridge sim_bridge_node --ros-args -p env:=cube_packing -p camera:=true
"""

from collections import OrderedDict

import numpy as np
from pacts_ros.interfaces import MessageValidationError, action_chunk_array, msg_type
from pacts_ros.params import declare
from pacts_ros.spin import spin_nodes
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data

from sim_bridge.bridge import SimBridge

Observation = msg_type("pacts_interfaces/msg/Observation")
PredicateState = msg_type("pacts_interfaces/msg/PredicateState")
ActionChunk = msg_type("pacts_interfaces/msg/ActionChunk")
Perturb = msg_type("pacts_interfaces/srv/Perturb")
Image = msg_type("sensor_msgs/msg/Image")
Trigger = msg_type("std_srvs/srv/Trigger")
DiagnosticArray = msg_type("diagnostic_msgs/msg/DiagnosticArray")
DiagnosticStatus = msg_type("diagnostic_msgs/msg/DiagnosticStatus")
KeyValue = msg_type("diagnostic_msgs/msg/KeyValue")


class SimBridgeNode(Node):
    def __init__(self, **node_options):
        super().__init__("sim_bridge", **node_options)
        env = declare(self, "env", "cube_packing", "simulator: cube_packing | push_barrier | "
                      "robosuite_pick_place | robosuite_stack", read_only=True)
        seed = declare(self, "seed", 0, "seed of the first episode", read_only=True)
        camera = declare(self, "camera", False, "publish /camera/image_raw", read_only=True)
        rate = declare(self, "rate_hz", 0.0, "control rate (0: the env's own)", read_only=True,
                       bounds=(0.0, 1000.0))
        self.bridge = SimBridge(env, seed=seed, camera=camera)
        self.observation_pub = self.create_publisher(Observation, "/observation", 10)
        self.oracle_pub = self.create_publisher(PredicateState, "/oracle/predicates", 10)
        self.image_pub = (
            self.create_publisher(Image, "/camera/image_raw", qos_profile_sensor_data)
            if camera
            else None
        )
        self.create_subscription(ActionChunk, "/action", self.on_action, 10)
        self.create_service(Trigger, "/sim_bridge/reset", self.on_reset)
        self.create_service(Perturb, "/sim_bridge/perturb", self.on_perturb)
        self.create_service(Trigger, "/sim_bridge/home", self.on_home)
        # Stamps of recent observations -> their step, to line up chunks sampled from them.
        self.observed_steps: OrderedDict[tuple[int, int], int] = OrderedDict()
        period = 1.0 / (rate if rate > 0 else self.bridge.control_hz)
        self.create_timer(period, self.on_timer)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.ticks = 0
        self.counted = (0, 0)  # (ticks, commanded steps) at the last diagnostics
        self.create_timer(1.0, self.publish_diagnostics)
        self.get_logger().info(f"{env} at {1.0 / period:.0f} Hz, seed {seed}, camera {camera}")

    def on_action(self, msg) -> None:
        try:
            stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
            self.bridge.apply_chunk(action_chunk_array(msg), int(msg.execute_steps),
                                    observed_step=self.observed_steps.get(stamp))
        except (MessageValidationError, ValueError) as exc:
            self.get_logger().error(f"ignored action chunk: {exc}")

    def on_timer(self) -> None:
        self.ticks += 1
        self.publish(self.bridge.tick())

    def publish(self, tick) -> None:
        stamp = self.get_clock().now().to_msg()
        self.observed_steps[(stamp.sec, stamp.nanosec)] = tick.step
        while len(self.observed_steps) > 100:
            self.observed_steps.popitem(last=False)
        self.observation_pub.publish(
            Observation(
                header=header(stamp, "world"),
                state=tick.state.astype(np.float32),
                state_names=self.bridge.state_names,
            )
        )
        self.oracle_pub.publish(
            PredicateState(
                header=header(stamp, "world"),
                names=self.bridge.predicate_names,
                values=[bool(v) for v in tick.predicates],
            )
        )
        if self.image_pub is not None and tick.image is not None:
            h, w = tick.image.shape[:2]
            self.image_pub.publish(
                Image(
                    header=header(stamp, "camera"),
                    height=h,
                    width=w,
                    encoding="rgb8",
                    is_bigendian=0,
                    step=w * 3,
                    data=np.ascontiguousarray(tick.image).reshape(-1),
                )
            )

    def publish_diagnostics(self) -> None:
        """Control steps per second, and how many of them ran a chunk's row (the rest held
        the last command: no skill running, or its chunk came late)."""
        steps, commanded = self.ticks, self.bridge.commanded_steps
        values = {"control_rate_hz": str(steps - self.counted[0]),
                  "commanded_rate_hz": str(commanded - self.counted[1]),
                  "queued_rows": str(len(self.bridge.queue))}
        self.counted = (steps, commanded)
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name="sim_bridge: robot",
                                  message=self.bridge.env_name, hardware_id="sim_bridge",
                                  values=[KeyValue(key=k, value=v) for k, v in values.items()])
        self.diagnostics_pub.publish(DiagnosticArray(
            header=header(self.get_clock().now().to_msg(), ""), status=[status]))

    def on_reset(self, request, response):
        self.bridge.reset()
        response.success, response.message = True, f"reset (episode {self.bridge.episode})"
        return response

    def on_home(self, request, response):
        response.success, response.message = self.bridge.home()
        self.get_logger().info(f"home: {response.message}")
        return response

    def on_perturb(self, request, response):
        response.success, response.message = self.bridge.perturb(request.kind)
        log = self.get_logger().info if response.success else self.get_logger().warn
        log(f"perturb {request.kind!r}: {response.message}")
        return response

    def close(self) -> None:
        self.bridge.close()


def header(stamp, frame_id: str):
    return msg_type("std_msgs/msg/Header")(stamp=stamp, frame_id=frame_id)


def main(args=None):
    return spin_nodes([SimBridgeNode], args)
