"""sim_bridge_node: the simulator standing in for the robot on the ROS graph.

ros2 run pacts_ros sim_bridge_node --ros-args -p env:=cube_packing -p camera:=true

One commander: the robot applies only chunks from the skill that the planner's lease names
(/planner/lease), and only while the lease is renewed; others are dropped and counted in
/diagnostics. When the lease lapses or passes to another skill, the queued rows are dropped
and the robot holds where it is (the home motion runs on).
"""

import time
from collections import Counter, OrderedDict

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image
from sim_bridge.bridge import SimBridge
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from pacts_interfaces.msg import ActionChunk, Lease, Observation, PredicateState
from pacts_interfaces.srv import Perturb
from pacts_ros.interfaces import MessageValidationError, action_chunk_array
from pacts_ros.params import declare
from pacts_ros.spin import spin_nodes


class SimBridgeNode(Node):
    def __init__(self, **node_options):
        super().__init__("sim_bridge", **node_options)
        env = declare(self, "env", "cube_packing", "simulator: cube_packing | push_barrier | "
                      "robosuite_pick_place | robosuite_stack", read_only=True)
        seed = declare(self, "seed", 0, "seed of the first episode", read_only=True)
        camera = declare(self, "camera", False, "publish /camera/image_raw", read_only=True)
        rate = declare(self, "rate_hz", 0.0, "control rate (0: the env's own)", read_only=True,
                       bounds=(0.0, 1000.0))
        self.lease_s = declare(self, "lease_s", 1.0, "chunks are applied only from the holder "
                               "of a planner lease renewed within this long (0: from anyone, "
                               "no planner needed)", read_only=True, bounds=(0.0, 60.0))
        self.bridge = SimBridge(env, seed=seed, camera=camera)
        self.holder, self.lease_at = "", -1e9
        self.sent_home = False  # home was asked for while the current holder held the lease
        self.dropped: Counter[str] = Counter()  # chunks refused, by their skill field
        self.observation_pub = self.create_publisher(Observation, "/observation", 10)
        self.oracle_pub = self.create_publisher(PredicateState, "/oracle/predicates", 10)
        self.image_pub = (
            self.create_publisher(Image, "/camera/image_raw", qos_profile_sensor_data)
            if camera
            else None
        )
        self.create_subscription(ActionChunk, "/action", self.on_action, 10)
        self.create_subscription(Lease, "/planner/lease", self.on_lease, 10)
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

    def commander(self) -> str | None:
        """The skill that may command the robot now; None while no lease holds."""
        if self.lease_s == 0.0:
            return ""
        fresh = time.monotonic() - self.lease_at <= self.lease_s
        return self.holder if fresh and self.holder else None

    def on_lease(self, msg) -> None:
        if msg.holder != self.holder:
            self.sent_home = False
            if self.bridge.hold():
                self.get_logger().info(f"commander {self.holder or '(none)'} -> "
                                       f"{msg.holder or '(none)'}: its queued rows dropped")
        self.holder, self.lease_at = msg.holder, time.monotonic()

    def on_action(self, msg) -> None:
        commander = self.commander()
        # After a home request, the commander's late chunks would cut the home motion short.
        if commander is None or (commander and msg.skill != commander) or (
                self.sent_home and msg.skill == self.holder):
            self.dropped[msg.skill] += 1
            self.get_logger().warn(f"dropped a chunk from {msg.skill!r}: the commander is "
                                   f"{commander or '(none)'}", throttle_duration_sec=2.0)
            return
        try:
            stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
            self.bridge.apply_chunk(action_chunk_array(msg), int(msg.execute_steps),
                                    observed_step=self.observed_steps.get(stamp),
                                    skill=msg.skill)
        except (MessageValidationError, ValueError) as exc:
            self.get_logger().error(f"ignored action chunk: {exc}")

    def on_timer(self) -> None:
        if self.commander() is None and self.bridge.hold():
            self.get_logger().warn(f"lease of {self.holder or '(none)'} lapsed: holding")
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
                  "queued_rows": str(len(self.bridge.queue)),
                  "commander": self.commander() or "(none)",
                  "dropped_chunks": str(sum(self.dropped.values())),
                  "dropped_from": ", ".join(f"{s or '(unnamed)'}: {n}"
                                            for s, n in sorted(self.dropped.items()))}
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
        self.sent_home = response.success and self.lease_s > 0.0
        self.get_logger().info(f"home: {response.message}")
        return response

    def on_perturb(self, request, response):
        response.success, response.message = self.bridge.perturb(request.kind)
        # One severity per call site: rclpy raises when a site's severity changes.
        if response.success:
            self.get_logger().info(f"perturb {request.kind!r}: {response.message}")
        else:
            self.get_logger().warn(f"perturb {request.kind!r}: {response.message}")
        return response

    def close(self) -> None:
        self.bridge.close()


def header(stamp, frame_id: str):
    return Header(stamp=stamp, frame_id=frame_id)


def main(args=None):
    return spin_nodes([SimBridgeNode], args)
