"""A ROS 2 user's client of the running cube-packing stack, written only against rclpy and the
generated interfaces (no project imports): what a stock Jazzy machine would run.

Prints one JSON object of what it saw; tests/test_ros_external_client.py judges it.
"""

import json
import sys
import time

import rclpy
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import SetBool

from pacts_interfaces.action import ExecuteGoal
from pacts_interfaces.msg import ActionChunk, Observation, PlanStatus
from pacts_interfaces.srv import SetGoal

TERMINAL = (PlanStatus.SUCCEEDED, PlanStatus.FAILED, PlanStatus.CANCELED)


class Client(Node):
    def __init__(self):
        super().__init__("external_client")
        self.observations = 0
        self.actions: list[float] = []
        self.status = None
        self.create_subscription(Observation, "/observation", self.on_observation, 10)
        self.create_subscription(ActionChunk, "/action", self.on_action, 10)
        latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.create_subscription(PlanStatus, "/planner/status", self.on_status, latched)
        self.set_goal = self.create_client(SetGoal, "/planner/set_goal")
        self.execute = ActionClient(self, ExecuteGoal, "/planner/execute_goal")

    def on_observation(self, msg):
        self.observations += 1

    def on_action(self, msg):
        self.actions.append(time.monotonic())

    def on_status(self, msg):
        self.status = msg

    def spin_until(self, done, timeout):
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            rclpy.spin_once(self, timeout_sec=0.05)
        return done()

    def call(self, goal, timeout=10.0):
        future = self.set_goal.call_async(SetGoal.Request(goal=goal))
        self.spin_until(future.done, timeout)
        return future.result()

    def wait_goal_end(self, goal_text, timeout):
        """Until /planner/status reports a terminal state for the running goal."""
        self.spin_until(lambda: self.status is not None and self.status.state in TERMINAL
                        and goal_text in self.status.goal, timeout)
        return self.status

    def send(self, goal, feedback):
        future = self.execute.send_goal_async(ExecuteGoal.Goal(goal=goal),
                                              feedback_callback=feedback.append)
        self.spin_until(future.done, 10.0)
        return future.result()


def main():
    rclpy.init()
    node = Client()
    seen = {}
    try:
        skills = [node.create_client(SetBool, f"/pack_{c}/enable")
                  for c in ("red", "green", "blue", "yellow")]
        node.spin_until(lambda: node.set_goal.service_is_ready()
                        and node.execute.server_is_ready() and node.observations > 0
                        and all(s.service_is_ready() for s in skills), 120.0)
        seen["nodes"] = sorted(f"{ns.rstrip('/')}/{name}"
                               for name, ns in node.get_node_names_and_namespaces())
        seen["observations"] = node.observations

        response = node.call("(packed red)")
        seen["service_goal"] = {"accepted": response.accepted, "plan": list(response.plan)}
        status = node.wait_goal_end("packed red", 60.0)
        seen["service_goal"]["state"] = int(status.state)

        feedback = []
        handle = node.send("(packed green)", feedback)
        seen["action_goal"] = {"accepted": handle.accepted}
        result_future = handle.get_result_async()
        node.spin_until(result_future.done, 60.0)
        result = result_future.result()
        seen["action_goal"].update(
            status=result.status, success=result.result.success, message=result.result.message,
            plan=list(result.result.plan), final_state=list(result.result.final_state),
            feedback_states=[int(f.feedback.state) for f in feedback],
            feedback_skills=sorted({f.feedback.active_skill for f in feedback} - {""}))

        feedback = []
        handle = node.send("(packed blue)", feedback)
        node.spin_until(lambda: any(f.feedback.active_skill == "pack_blue" for f in feedback)
                        and node.actions and time.monotonic() - node.actions[-1] < 0.5, 30.0)
        asked = time.monotonic()
        cancel_future = handle.cancel_goal_async()
        result_future = handle.get_result_async()
        node.spin_until(result_future.done, 10.0)
        canceled_after = time.monotonic() - asked
        node.spin_until(lambda: False, 1.5)  # actions still arriving would show here
        late = [t for t in node.actions if t > asked + 0.5]
        seen["cancel"] = {
            "cancel_accepted": bool(cancel_future.done()
                                    and cancel_future.result().goals_canceling),
            "status": result_future.result().status,
            "seconds": round(canceled_after, 3),
            "actions_after_cancel": len(late),
            "message": result_future.result().result.message,
        }

        bad = node.call("(packed purple)")
        seen["bad_service_goal"] = {"accepted": bad.accepted, "message": bad.message}
        handle = node.send("pack red please", [])
        result_future = handle.get_result_async()
        node.spin_until(result_future.done, 10.0)
        seen["bad_action_goal"] = {"status": result_future.result().status,
                                   "success": result_future.result().result.success,
                                   "message": result_future.result().result.message}

        again = node.call("(packed red)")  # still serving, and red is still packed
        seen["after"] = {"accepted": again.accepted, "plan": list(again.plan),
                         "message": again.message}
    finally:
        print(json.dumps(seen), flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
