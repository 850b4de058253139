"""lifecycle_manager: brings managed nodes up in order, and up again when one comes back.

    ros2 run pacts_ros lifecycle_manager --ros-args -p node_names:="[pack_red, pack_green]"

As Nav2's lifecycle_manager: node i is configured, then activated, once nodes 0..i-1 are
active. Each node's ~/get_state is polled (a bond): a node that stops answering shows as
"unknown", and one that answers "unconfigured" again (respawned) is brought up again by itself.
Publishes /lifecycle_manager/managed_nodes (latched) whenever a state changes.
"""

import time

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header

from pacts_interfaces.msg import ManagedNodes
from pacts_ros.nodes.lifecycle_watch import LifecycleWatch
from pacts_ros.params import declare
from pacts_ros.spin import spin_nodes

# The transition that moves a node in each primary state one step towards active.
NEXT_TRANSITION = {"unconfigured": ("configure", Transition.TRANSITION_CONFIGURE),
                   "inactive": ("activate", Transition.TRANSITION_ACTIVATE)}


def next_transition(states: list[str], index: int) -> tuple[str, int] | None:
    """The transition node `index` needs now: none until every node before it is active."""
    if any(state != "active" for state in states[:index]):
        return None
    return NEXT_TRANSITION.get(states[index])


class ManagedNode:
    """A node under management: its watch and the transition it is making, if any."""

    def __init__(self, node: Node, name: str, bond_timeout_s: float):
        self.watch = LifecycleWatch(node, name, timeout_s=bond_timeout_s)
        self.change = node.create_client(ChangeState, f"{self.watch.target}/change_state")
        self.transition: str | None = None  # the label of the transition in flight
        self.failures = 0


class LifecycleManager(Node):
    def __init__(self, **node_options):
        super().__init__("lifecycle_manager", **node_options)
        names = declare(self, "node_names", [""], "managed nodes, in bring-up order",
                        read_only=True)
        self.autostart = declare(self, "autostart", True, "bring the nodes up (configure, "
                                 "activate) without being asked", read_only=True)
        bond_timeout_s = declare(self, "bond_timeout_s", 2.0, "a node whose get_state goes "
                                 "unanswered this long shows as unknown", read_only=True,
                                 bounds=(0.1, 60.0))
        self.max_failures = declare(self, "max_failures", 3, "failed transitions of a node "
                                    "before it is left as it is", read_only=True,
                                    bounds=(1, 100))
        names = [n for n in names if n]
        if not names:
            raise ValueError("lifecycle_manager: parameter 'node_names' lists no node")
        self.nodes = [ManagedNode(self, name, bond_timeout_s) for name in names]
        self.status_pub = self.create_publisher(
            ManagedNodes, "~/managed_nodes",
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.published: list[str] | None = None
        self.create_timer(0.25, self.on_tick)
        self.get_logger().info(f"managing {', '.join(n.watch.target for n in self.nodes)}")

    def on_tick(self) -> None:
        for managed in self.nodes:
            if managed.transition is None:
                managed.watch.poll()
        self.advance()

    def advance(self) -> None:
        """Start the transitions that are due and publish the states."""
        states = [n.watch.state for n in self.nodes]
        if self.autostart:
            for index, managed in enumerate(self.nodes):
                step = next_transition(states, index)
                if step is not None and managed.transition is None \
                        and managed.failures < self.max_failures:
                    self.start_transition(managed, *step)
        self.publish(states)

    def start_transition(self, managed: ManagedNode, label: str, transition_id: int) -> None:
        if not managed.change.service_is_ready():
            return
        managed.transition = label
        started = time.monotonic()
        request = ChangeState.Request(transition=Transition(id=transition_id, label=label))
        future = managed.change.call_async(request)
        future.add_done_callback(lambda f: self.on_transition(managed, label, started, f))
        self.get_logger().info(f"{managed.watch.target}: {label}")

    def on_transition(self, managed: ManagedNode, label: str, started: float, future) -> None:
        managed.transition = None
        ok = future.exception() is None and future.result().success
        if ok:
            managed.failures = 0
            managed.watch.set_state({"configure": "inactive", "activate": "active"}[label])
            self.get_logger().info(f"{managed.watch.target}: {label}d in "
                                   f"{time.monotonic() - started:.1f} s")
            self.advance()  # the next transition at once, not at the next tick
            return
        managed.failures += 1
        managed.watch.state = "unknown"  # asked again at the next tick
        given_up = "; left as it is" if managed.failures >= self.max_failures else ""
        self.get_logger().error(f"{managed.watch.target}: {label} failed ({managed.failures} "
                                f"of {self.max_failures}{given_up})")

    def publish(self, states: list[str]) -> None:
        if states == self.published:
            return
        self.published = states
        self.status_pub.publish(ManagedNodes(
            header=Header(stamp=self.get_clock().now().to_msg()),
            nodes=[n.watch.target for n in self.nodes], states=states,
            all_active=all(s == "active" for s in states)))
        self.get_logger().info("states: " + ", ".join(
            f"{n.watch.target} {s}" for n, s in zip(self.nodes, states, strict=True)))


def main(args=None):
    return spin_nodes([LifecycleManager], args)
