"""planner_node: plan-execute-check-replan over PDDL, with the skills' beliefs as its state.

ros2 run pacts_ros planner_node --ros-args --params-file config/cube_packing.yaml
ros2 service call /planner/set_goal pacts_interfaces/srv/SetGoal "{goal: '(packed red)'}"
ros2 action send_goal -f /planner/execute_goal pacts_interfaces/action/ExecuteGoal \
    "{goal: '(packed red)'}"

The planner is ready when its skills are active (their lifecycle state, polled): a goal that
comes earlier is accepted and its steps wait for their skills (`skill_wait_s`). While a skill
runs, the planner renews its lease on /planner/lease (`heartbeat_hz`); a planner that starts
disables every skill it finds active.

One goal runs at a time. A new goal, by service or action, preempts the running one: an
action goal that is preempted ends ABORTED with the message "preempted by goal ...". All
callbacks run on one thread (the action's is a coroutine), so the executor needs no lock.
"""

import time

import yaml
from pacts_core.planning import Executor, ExecutorConfig, PlanningError, PlanningProblem
from pacts_core.planning.events import EventKind, PlanState
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from pacts_interfaces.action import ExecuteGoal
from pacts_interfaces.msg import Lease, PlanStatus, PredicateState
from pacts_interfaces.srv import SetGoal
from pacts_ros.interfaces import MessageValidationError, validate_message
from pacts_ros.nodes.ros_skill_handle import RosSkillHandle
from pacts_ros.params import THRESHOLD_BOUNDS, apply_changes, declare
from pacts_ros.paths import shared_file
from pacts_ros.spin import spin_nodes

# Events after which the robot goes to its ready pose.
HOME_AFTER = (EventKind.STEP_SUCCEEDED, EventKind.SKILL_TIMEOUT, EventKind.SKILL_FAULT,
              EventKind.CANCELED)
# Parameters that take effect while running; the others are read-only.
LIVE = ("threshold", "debounce", "fall_hold_s", "skill_timeout_s", "max_replans",
        "max_step_failures", "step_pause_s", "skill_wait_s")


def parse_skills(text: str) -> dict[str, dict]:
    """The `skills` parameter: a YAML map (inline or a file path) skill -> {action, node,
    order}; `order` (optional, an int) ranks the skill where a plan's steps may run in either
    order, lowest first (`step_order`)."""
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
        order = spec.get("order")
        if order is not None and (isinstance(order, bool) or not isinstance(order, int)):
            raise ValueError(f"skill '{skill}': 'order' must be an integer, got {order!r}")
        skills[str(skill)] = {"action": str(spec["action"]), "node": str(spec.get("node", skill)),
                              "order": order}
    return skills


def step_order(skills: dict[str, dict]) -> tuple[str, ...]:
    """The skills that carry an `order`, lowest first: the executor's step_order."""
    ranked = [s for s, spec in skills.items() if spec["order"] is not None]
    return tuple(sorted(ranked, key=lambda s: skills[s]["order"]))


class ActionGoal:
    """An ExecuteGoal goal in progress; `ended` resolves to its result when it ends."""

    def __init__(self, handle, result):
        self.handle, self.result = handle, result
        self.ended = Future()

    def end(self, success: bool | None, message: str, result=None) -> None:
        """Succeed (True), abort (False) or, for a cancel it was asked for, cancel (None);
        `result` defaults to the executor's state now."""
        if self.ended.done():
            return
        {True: self.handle.succeed, False: self.handle.abort,
         None: self.handle.canceled}[success]()
        self.ended.set_result(result or self.result(bool(success), message))


class PlannerNode(Node):
    def __init__(self, **node_options):
        super().__init__("planner", **node_options)
        domain = declare(self, "domain", "pddl/cube_packing/domain.pddl", "PDDL domain file",
                         read_only=True)
        problem = declare(self, "problem", "pddl/cube_packing/problem.pddl",
                          "PDDL problem file (objects and initial state)", read_only=True)
        skills = parse_skills(declare(
            self, "skills", "config/cube_packing_skills.yaml",
            "YAML map (inline or file) skill -> {action: ground PDDL action, node}",
            read_only=True))
        config = ExecutorConfig(
            engine=declare(self, "engine", "pyperplan", "unified-planning engine",
                           read_only=True),
            threshold=declare(self, "threshold", 0.5, "a belief >= threshold makes an atom true",
                              bounds=THRESHOLD_BOUNDS),
            debounce=declare(self, "debounce", 2, "readings a new atom value needs",
                             bounds=(1, 100)),
            fall_hold_s=declare(self, "fall_hold_s", 0.0, "seconds a true atom must read "
                                "false before it is dropped (0: debounce alone)",
                                bounds=(0.0, 60.0)),
            skill_timeout_s=declare(self, "skill_timeout_s", 60.0,
                                    "a skill whose effects do not hold by then has failed",
                                    bounds=(0.1, 3600.0)),
            max_replans=declare(self, "max_replans", 10, "replans per goal before giving up",
                                bounds=(0, 1000)),
            max_step_failures=declare(self, "max_step_failures", 2,
                                      "failures of a step from one state before it is avoided",
                                      bounds=(1, 100)),
            state_source=declare(self, "state_source", "beliefs",
                                 "beliefs (the skills') or oracle (/oracle/predicates)",
                                 read_only=True),
            rollback_failed_steps=declare(self, "rollback_failed_steps", True,
                                          "a failed step leaves its atoms as they were",
                                          read_only=True),
            step_pause_s=declare(self, "step_pause_s", 0.0,
                                 "wait after a step ends (the motion home)", bounds=(0.0, 60.0)),
            skill_wait_s=declare(self, "skill_wait_s", 60.0,
                                 "a step waits this long for its skill to become active",
                                 bounds=(0.0, 3600.0)),
            step_order=step_order(skills),
        )
        home = declare(self, "home_service", "",
                       "std_srvs/Trigger of the robot driver called when a step ends, e.g. "
                       "/sim_bridge/home", read_only=True)
        tick_hz = declare(self, "tick_hz", 20.0, "monitoring rate", read_only=True,
                          bounds=(1.0, 1000.0))
        heartbeat_hz = declare(self, "heartbeat_hz", 5.0, "lease renewals per second (keep "
                               "well above 1 / the skills' lease_s)", read_only=True,
                               bounds=(1.0, 100.0))
        self.home_client = self.create_client(Trigger, home) if home else None
        self.problem = PlanningProblem.from_files(shared_file(domain), shared_file(problem))
        self.lease_pub = self.create_publisher(Lease, "/planner/lease", 10)
        self.lease_holder = ""
        self.handles = {s: RosSkillHandle(self, s, spec["node"], lease_heard=self.lease_heard)
                        for s, spec in skills.items()}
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
        self.action_goal: ActionGoal | None = None  # the ExecuteGoal goal running, if any
        # Latched, and deep enough that a burst of events in one tick reaches every reader.
        status_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.status_pub = self.create_publisher(PlanStatus, "/planner/status", status_qos)
        self.state_pub = self.create_publisher(PredicateState, "/planner/symbolic_state", 10)
        self.create_service(SetGoal, "/planner/set_goal", self.on_set_goal)
        self.create_service(Trigger, "/planner/cancel", self.on_cancel)
        self.create_service(Trigger, "/planner/reset_state", self.on_reset_state)
        self.action_server = ActionServer(
            self, ExecuteGoal, "/planner/execute_goal", execute_callback=self.execute_goal,
            goal_callback=lambda _goal: GoalResponse.ACCEPT,
            cancel_callback=lambda _goal: CancelResponse.ACCEPT)
        self.add_on_set_parameters_callback(
            lambda params: apply_changes(params, LIVE, self.reconfigure))
        self.create_timer(1.0 / tick_hz, self.on_tick)
        self.create_timer(1.0 / heartbeat_hz, self.renew_lease)
        self.create_timer(0.5, self.poll_skills)  # each skill's get_state, a bond of sorts
        self.all_active = False
        self.publish_status("up; waiting for skills to become active")
        self.get_logger().info(
            f"planner up: {len(skills)} skills, engine {config.engine}, "
            f"state from {config.state_source}"
            + (f", first where free: {', '.join(config.step_order)}" if config.step_order else "")
        )

    def reconfigure(self, changes: dict) -> None:
        self.executor_.reconfigure(**changes)
        self.get_logger().info(f"parameters changed: {changes}")

    def on_oracle(self, msg) -> None:
        try:
            validate_message(msg)
        except MessageValidationError as exc:
            self.get_logger().error(f"ignored oracle reading: {exc}")
            return
        self.oracle = dict(zip(msg.names, (bool(v) for v in msg.values), strict=True))

    def lease_heard(self) -> bool:
        """As many subscribers to the lease as skills: a skill samples only once it hears the
        lease, and discovery of the topic can lag seconds behind the skill's services."""
        return self.lease_pub.get_subscription_count() >= len(self.handles)

    def renew_lease(self) -> None:
        self.lease_holder = self.executor_.active_skill
        self.lease_pub.publish(Lease(header=Header(stamp=self.get_clock().now().to_msg()),
                                     holder=self.lease_holder))

    def poll_skills(self) -> None:
        for handle in self.handles.values():
            handle.poll()
        active = all(h.ready() for h in self.handles.values())
        if active != self.all_active:
            self.all_active = active
            if active:
                message = "ready: every skill is active"
                self.get_logger().info(f"planner {message}")
            else:
                message = "not ready: " + ", ".join(
                    s for s, h in self.handles.items() if not h.ready()) + \
                    " not active (or not hearing /planner/lease)"
                self.get_logger().warn(f"planner {message}")  # rclpy: one severity a call site
            self.publish_status(message)

    def start_goal(self, goal: str) -> list[str]:
        """Plan for `goal` and start it, preempting the running goal; raises PlanningError."""
        ex = self.executor_
        old_goal, old_result = ex.goal, None
        if self.action_goal is not None:
            old_result = self._result(False, "")  # taken before the new goal replaces its plan
        plan = ex.set_goal(goal, now=time.monotonic())
        if self.action_goal is not None:
            old_result.message = f"goal {old_goal} preempted by goal {ex.goal}"
            self.action_goal.end(False, old_result.message, old_result)
        self.get_logger().info(f"goal {goal}: plan {' '.join(plan) or '(holds already)'}")
        return plan

    def on_set_goal(self, request, response):
        try:
            plan = self.start_goal(request.goal)
        except PlanningError as exc:
            response.accepted, response.message, response.plan = False, str(exc), []
            self.get_logger().warn(f"refused goal {request.goal!r}: {exc}")
            return response
        self.flush(self.executor_.tick(time.monotonic()))
        response.accepted, response.plan = True, list(plan)
        response.message = f"plan of {len(plan)} steps"
        return response

    async def execute_goal(self, goal_handle):
        """The ExecuteGoal action. A coroutine: it waits for the goal's end without holding a
        thread; the tick publishes its feedback, honours its cancel and ends it."""
        goal = goal_handle.request.goal
        try:
            self.start_goal(goal)
        except PlanningError as exc:
            self.get_logger().warn(f"refused action goal {goal!r}: {exc}")
            goal_handle.abort()
            return ExecuteGoal.Result(success=False, message=str(exc))
        self.action_goal = ActionGoal(goal_handle, self._result)
        ended = self.action_goal.ended
        self.flush(self.executor_.tick(time.monotonic()))
        return await ended

    def _result(self, success: bool, message: str):
        ex = self.executor_
        return ExecuteGoal.Result(
            success=success, message=message, plan=list(ex.plan), replans=ex.replans,
            final_state=[atom for atom, holds in ex.symbolic_state.items() if holds])

    def on_cancel(self, request, response):
        response.success = self.executor_.cancel(now=time.monotonic())
        self.flush(self.executor_.tick(time.monotonic()))
        response.message = "canceled" if response.success else "nothing to cancel"
        return response

    def on_reset_state(self, request, response):
        """Forget what was sensed: back to the problem's initial state (after a world reset)."""
        self.executor_.cancel(now=time.monotonic())
        self.executor_.reset_state(self.problem.initial_state)
        self.flush(self.executor_.tick(time.monotonic()))
        response.success, response.message = True, "symbolic state reset to the problem's init"
        return response

    def on_tick(self) -> None:
        goal = self.action_goal
        if goal is not None and not goal.ended.done() and goal.handle.is_cancel_requested:
            self.executor_.cancel(now=time.monotonic())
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
            self.publish_status(event.message, event.kind)
            if event.kind in HOME_AFTER and self.home_client is not None:
                self.go_home()
        if self.lease_holder != self.executor_.active_skill:
            self.renew_lease()  # at once: the new commander's first chunk must not be dropped

    def go_home(self) -> None:
        """Ask the driver for its ready pose; the executor waits step_pause_s meanwhile."""
        if not self.home_client.service_is_ready():
            self.get_logger().warn(f"home service {self.home_client.srv_name} is not up")
            return
        self.home_client.call_async(Trigger.Request())

    def publish_status(self, message: str, event: str = "") -> None:
        """PlanStatus now (and the goal's feedback); `event` is the executor event kind it
        reports, empty for a status alone."""
        ex = self.executor_
        status = PlanStatus(
            header=Header(stamp=self.get_clock().now().to_msg(), frame_id=""),
            goal=ex.goal,
            state=int(ex.status),
            plan=list(ex.plan),
            step=min(ex.step, len(ex.plan)),
            active_skill=ex.active_skill,
            replans=ex.replans,
            message=message,
            event=str(event),
        )
        self.status_pub.publish(status)
        goal = self.action_goal
        if goal is None or goal.ended.done():
            return
        goal.handle.publish_feedback(ExecuteGoal.Feedback(
            state=status.state, plan=status.plan, step=status.step,
            active_skill=status.active_skill, replans=status.replans, message=message,
            event=status.event))
        if ex.status.terminal:
            if ex.status is PlanState.CANCELED and goal.handle.is_cancel_requested:
                goal.end(None, message)
            else:
                goal.end(ex.status is PlanState.SUCCEEDED, message)


def main(args=None):
    return spin_nodes([PlannerNode], args)
