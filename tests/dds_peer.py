"""The other process of the DDS tests: a node written against pacts_ros.backend, as nodes are.

    python tests/dds_peer.py --ros-args -r __node:=dds_peer --params-file p.yaml

- /echo_in/<Name> -> /echo_out/<Name> for every type of ECHO_TYPES (decoded, re-encoded)
- srv /peer/trigger (std_srvs/srv/Trigger): counts calls
- srv /peer/echo (pacts_interfaces/srv/Perturb): answers message=kind, after `delay_s`
- srv /peer/set_goal (SetGoal), /peer/set_flag (std_srvs/srv/SetBool)
- pub /peer/status (PlanStatus, latched) once at start
- sub /action (ActionChunk): validate_message; publishes the verdict on /peer/verdicts
- parameters: env, seed, threshold, names (+ whatever the files/overrides declare)
Prints PEER READY on stdout once everything exists.
"""

import sys
import time

from pacts_ros.backend import Node, qos_profile_latched, rclpy
from pacts_ros.interfaces import MessageValidationError, msg_type, validate_message

ECHO_TYPES = [
    "pacts_interfaces/msg/Observation",
    "pacts_interfaces/msg/ActionChunk",
    "pacts_interfaces/msg/PredicateState",
    "pacts_interfaces/msg/PredicateBeliefs",
    "pacts_interfaces/msg/PlanStatus",
    "std_msgs/msg/String",
    "sensor_msgs/msg/Image",
    "diagnostic_msgs/msg/DiagnosticArray",
]


class Peer(Node):
    def __init__(self) -> None:
        super().__init__("dds_peer")
        self.declare_parameter("env", "none")
        self.declare_parameter("seed", 0)
        self.declare_parameter("threshold", 0.5)
        self.declare_parameter("names", ["a"])
        self.declare_parameter("delay_s", 0.0)
        self._calls = 0
        self._echo_publishers = []
        for name in ECHO_TYPES:
            cls = msg_type(name)
            short = name.rsplit("/", 1)[1]
            publisher = self.create_publisher(cls, f"/echo_out/{short}", 10)
            self._echo_publishers.append(publisher)
            self.create_subscription(cls, f"/echo_in/{short}", publisher.publish, 10)
        self.create_service(msg_type("std_srvs/srv/Trigger"), "/peer/trigger", self.on_trigger)
        self.create_service(msg_type("pacts_interfaces/srv/Perturb"), "/peer/echo", self.on_echo)
        self.create_service(msg_type("pacts_interfaces/srv/SetGoal"), "/peer/set_goal",
                            self.on_set_goal)
        self.create_service(msg_type("std_srvs/srv/SetBool"), "/peer/set_flag", self.on_set_flag)
        status_cls = msg_type("pacts_interfaces/msg/PlanStatus")
        self.status = self.create_publisher(status_cls, "/peer/status", qos_profile_latched)
        self.status.publish(status_cls(goal="(packed red)", state=status_cls.EXECUTING,
                                       plan=["pack_red"], message="latched"))
        self._verdicts = self.create_publisher(msg_type("std_msgs/msg/String"),
                                               "/peer/verdicts", 10)
        self.create_subscription(msg_type("pacts_interfaces/msg/ActionChunk"), "/action",
                                 self.on_action, 10)

    def on_trigger(self, request, response):
        self._calls += 1
        response.success = True
        response.message = f"trigger {self._calls} env={self.get_parameter('env').value}"
        return response

    def on_echo(self, request, response):
        delay = self.get_parameter("delay_s").value
        if delay:
            time.sleep(delay)
        response.success = True
        response.message = request.kind
        return response

    def on_set_goal(self, request, response):
        response.accepted = request.goal.startswith("(")
        response.message = "ok" if response.accepted else f"not a PDDL formula: {request.goal}"
        response.plan = [request.goal, "done"] if response.accepted else []
        return response

    def on_set_flag(self, request, response):
        response.success = bool(request.data)
        response.message = f"flag={request.data}"
        return response

    def on_action(self, chunk):
        String = msg_type("std_msgs/msg/String")
        try:
            validate_message(chunk)
        except MessageValidationError as exc:
            self.get_logger().error(f"rejected an action chunk: {exc}")
            self._verdicts.publish(String(data=f"rejected: {exc}"))
            return
        self._verdicts.publish(String(data=f"accepted {chunk.skill}"))


def main() -> None:
    rclpy.init(args=sys.argv)
    node = Peer()
    print("PEER READY", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
