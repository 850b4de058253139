"""A skill node seen from the planner: its lifecycle state by ~/get_state, enable/disable by
service, beliefs by topic."""

import time
from collections.abc import Callable, Mapping

from std_srvs.srv import SetBool

from pacts_interfaces.msg import PredicateBeliefs
from pacts_ros.interfaces import MessageValidationError, beliefs_array
from pacts_ros.nodes.lifecycle_watch import UNKNOWN, LifecycleWatch


class RosSkillHandle:
    """Implements pacts_core.planning.SkillHandle over `/<node>/enable`, `/<node>/beliefs` and
    the node's lifecycle services: ready() while the node answers that it is active."""

    def __init__(self, node, skill: str, skill_node: str, stall_s: float = 3.0,
                 bond_timeout_s: float = 2.0, lease_heard: Callable[[], bool] = lambda: True):
        self.node, self.skill = node, skill
        self.lease_heard = lease_heard  # whether the skills can hear the planner's lease yet
        name = skill_node.lstrip("/")
        self.client = node.create_client(SetBool, f"/{name}/enable")
        node.create_subscription(PredicateBeliefs, f"/{name}/beliefs", self._on_beliefs, 10)
        self.watch = LifecycleWatch(node, name, timeout_s=bond_timeout_s)
        self.node_name = f"/{name}"
        self.stall_s = stall_s
        self.running = False
        self.disabled_once = False  # a new planner disables every skill it finds active
        self._beliefs: dict[str, float] | None = None
        self._last_beliefs_at = 0.0
        self._call_error: str | None = None

    def poll(self) -> None:
        """Follow the node's lifecycle state (the planner calls this a few times a second)."""
        self.watch.poll()
        if self.watch.active and not self.disabled_once and not self.running:
            self.disabled_once = True
            self._enable(False)

    def _on_beliefs(self, msg) -> None:
        try:
            beliefs = beliefs_array(msg)
        except MessageValidationError as exc:
            self.node.get_logger().error(f"ignored beliefs from {self.node_name}: {exc}")
            return
        if self.running:
            self._beliefs = dict(zip(msg.names, (float(b) for b in beliefs[0]), strict=True))
            self._last_beliefs_at = time.monotonic()

    def _enable(self, on: bool) -> None:
        if not self.client.service_is_ready():
            self._call_error = f"{self.node_name}/enable is not available (is the node running?)"
            return
        request = SetBool.Request(data=on)
        self.client.call_async(request).add_done_callback(self._on_enabled)

    def _on_enabled(self, future) -> None:
        if future.exception() is not None:
            self._call_error = f"{self.node_name}/enable failed: {future.exception()}"

    def ready(self) -> bool:
        return self.watch.active and self.client.service_is_ready() and self.lease_heard()

    def start(self) -> None:
        self.running, self._beliefs, self._call_error = True, None, None
        self.disabled_once = True
        self._last_beliefs_at = time.monotonic()
        self._enable(True)

    def stop(self) -> None:
        if self.running:
            self.running = False
            self._enable(False)

    def beliefs(self) -> Mapping[str, float] | None:
        """The newest sample's next-step beliefs, once: None until another sample arrives, so
        the executor's debounce counts samples rather than its own ticks."""
        beliefs, self._beliefs = self._beliefs, None
        return beliefs

    def fault(self) -> str | None:
        if self._call_error:
            return self._call_error
        if self.running and self.watch.state == UNKNOWN:
            return (f"{self.node_name} does not answer (no lifecycle state for "
                    f"{self.watch.timeout_s:g} s: did the node die?)")
        if self.running and not self.watch.active:
            return f"{self.node_name} is {self.watch.state}, no longer active"
        silent = time.monotonic() - self._last_beliefs_at
        if self.running and silent > self.stall_s:
            return f"no beliefs from {self.node_name} for {silent:.1f} s (did the node die?)"
        return None
