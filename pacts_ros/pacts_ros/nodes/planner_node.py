"""planner_node: plan-execute-check-replan over PDDL, with the skills' beliefs as its state.

ros2 run pacts_ros planner_node --ros-args --params-file config/cube_packing.yaml
ros2 service call /planner/set_goal pacts_interfaces/srv/SetGoal "{goal: '(packed red)'}"
"""

import sys
import time

import yaml
from pacts_core.planning import Executor, ExecutorConfig, PlanningError, PlanningProblem
from pacts_core.planning.events import EventKind

from pacts_ros.backend import (
    DurabilityPolicy,
    ExternalShutdownException,
    Node,
    QoSProfile,
    ReliabilityPolicy,
    rclpy,
)
from pacts_ros.interfaces import MessageValidationError, msg_type, validate_message
from pacts_ros.nodes.ros_skill_handle import RosSkillHandle
from pacts_ros.paths import shared_file

SetGoal = msg_type("pacts_interfaces/srv/SetGoal")
Trigger = msg_type("std_srvs/srv/Trigger")
PlanStatus = msg_type("pacts_interfaces/msg/PlanStatus")
PredicateState = msg_type("pacts_interfaces/msg/PredicateState")
Header = msg_type("std_msgs/msg/Header")
STEP_ENDS = (EventKind.STEP_SUCCEEDED, EventKind.SKILL_TIMEOUT, EventKind.SKILL_FAULT)


def parse_skills(text: str) -> dict[str, dict[str, str]]:
    """The `skills` parameter: a YAML map (inline or a file path) skill -> {action, node}."""
    source = text
    if text and not text.lstrip().startswith("{") and "\n" not in text:
        source = shared_file(text).read_text()
    data = yaml.safe_load(source) if source else None
    if not isinstance(data, dict) or not data:
        raise ValueError("parameter 'skills' must map skill names to {action, node}")
    skills = {}
    for skill, spec in data.items():
        spec = {"action": spec} if isinstance(spec, str) else dict(spec or {})
        if "action" not in spec:
            raise ValueError(f"skill '{skill}' has no 'action' (a ground PDDL action)")
        skills[str(skill)] = {"action": str(spec["action"]), "node": str(spec.get("node", skill))}
    return skills


class PlannerNode(Node):
    def __init__(self):
        super().__init__("planner")
        domain = self.declare_parameter("domain", "pddl/cube_packing/domain.pddl").value
        problem = self.declare_parameter("problem", "pddl/cube_packing/problem.pddl").value
        skills = parse_skills(
            self.declare_parameter("skills", "config/cube_packing_skills.yaml").value
        )
        config = ExecutorConfig(
            engine=self.declare_parameter("engine", "pyperplan").value,
            threshold=self.declare_parameter("threshold", 0.5).value,
            debounce=self.declare_parameter("debounce", 2).value,
            skill_timeout_s=self.declare_parameter("skill_timeout_s", 60.0).value,
            max_replans=self.declare_parameter("max_replans", 10).value,
            max_step_failures=self.declare_parameter("max_step_failures", 2).value,
            state_source=self.declare_parameter("state_source", "beliefs").value,
            rollback_failed_steps=self.declare_parameter("rollback_failed_steps", True).value,
            step_pause_s=self.declare_parameter("step_pause_s", 0.0).value,
        )
        # A std_srvs/Trigger of the robot driver, called when a step ends: its safe stop and
        # ready pose, e.g. /sim_bridge/home.
        home = self.declare_parameter("home_service", "").value
        self.home_client = self.create_client(Trigger, home) if home else None
        tick_hz = self.declare_parameter("tick_hz", 20.0).value
        self.problem = PlanningProblem.from_files(shared_file(domain), shared_file(problem))
        self.handles = {s: RosSkillHandle(self, s, spec["node"]) for s, spec in skills.items()}
        self.oracle: dict[str, bool] = {}
        if config.state_source == "oracle":
            self.create_subscription(PredicateState, "/oracle/predicates", self.on_oracle, 10)
        self.executor_ = Executor(
            problem=self.problem,
            skills={s: spec["action"] for s, spec in skills.items()},
            handles=self.handles,
            config=config,
            oracle=(lambda: self.oracle) if config.state_source == "oracle" else None,
        )
        # Latched, and deep enough that a burst of events in one tick reaches every reader.
        status_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.status_pub = self.create_publisher(PlanStatus, "/planner/status", status_qos)
        self.state_pub = self.create_publisher(PredicateState, "/planner/symbolic_state", 10)
        self.create_service(SetGoal, "/planner/set_goal", self.on_set_goal)
        self.create_service(Trigger, "/planner/cancel", self.on_cancel)
        self.create_service(Trigger, "/planner/reset_state", self.on_reset_state)
        self.create_timer(1.0 / tick_hz, self.on_tick)
        self.publish_status("ready")
        self.get_logger().info(
            f"planner ready: {len(skills)} skills, engine {config.engine}, "
            f"state from {config.state_source}"
        )

    def on_oracle(self, msg) -> None:
        try:
            validate_message(msg)
        except MessageValidationError as exc:
            self.get_logger().error(f"ignored oracle reading: {exc}")
            return
        self.oracle = dict(zip(msg.names, (bool(v) for v in msg.values), strict=True))

    def on_set_goal(self, request, response):
        try:
            plan = self.executor_.set_goal(request.goal, now=time.monotonic())
        except PlanningError as exc:
            response.accepted, response.message, response.plan = False, str(exc), []
            self.get_logger().warn(f"refused goal {request.goal!r}: {exc}")
            return response
        response.accepted, response.plan = True, list(plan)
        response.message = f"plan of {len(plan)} steps"
        self.get_logger().info(f"goal {request.goal}: plan {' '.join(plan) or '(holds already)'}")
        self.flush(self.executor_.tick(time.monotonic()))
        return response

    def on_cancel(self, request, response):
        response.success = self.executor_.cancel(now=time.monotonic())
        response.message = "canceled" if response.success else "nothing to cancel"
        self.flush(self.executor_.tick(time.monotonic()))
        return response

    def on_reset_state(self, request, response):
        """Forget what was sensed: back to the problem's initial state (after a world reset)."""
        self.executor_.cancel(now=time.monotonic())
        self.executor_.reset_state(self.problem.initial_state)
        self.flush(self.executor_.tick(time.monotonic()))
        response.success, response.message = True, "symbolic state reset to the problem's init"
        return response

    def on_tick(self) -> None:
        self.flush(self.executor_.tick(time.monotonic()))
        state = self.executor_.symbolic_state
        self.state_pub.publish(
            PredicateState(
                header=Header(stamp=self.get_clock().now().to_msg(), frame_id="world"),
                names=list(state),
                values=[bool(v) for v in state.values()],
            )
        )

    def flush(self, events) -> None:
        for event in events:
            self.get_logger().info(f"[{event.kind}] {event.message}")
            self.publish_status(event.message)
            if event.kind in STEP_ENDS and self.home_client is not None:
                self.go_home()

    def go_home(self) -> None:
        """Ask the driver for its ready pose; the executor waits step_pause_s meanwhile."""
        if not self.home_client.service_is_ready():
            self.get_logger().warn(f"home service {self.home_client.srv_name} is not up")
            return
        self.home_client.call_async(Trigger.Request())

    def publish_status(self, message: str) -> None:
        ex = self.executor_
        self.status_pub.publish(
            PlanStatus(
                header=Header(stamp=self.get_clock().now().to_msg(), frame_id=""),
                goal=ex.goal,
                state=int(ex.status),
                plan=list(ex.plan),
                step=min(ex.step, len(ex.plan)),
                active_skill=ex.active_skill,
                replans=ex.replans,
                message=message,
            )
        )


def main(args=None):
    rclpy.init(args=args if args is not None else sys.argv)
    node = PlannerNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
