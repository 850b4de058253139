"""A skill node seen from the planner: enable/disable by service, beliefs by topic."""

import time
from collections.abc import Mapping

from pacts_ros.interfaces import MessageValidationError, beliefs_array, msg_type

SetBool = msg_type("std_srvs/srv/SetBool")
PredicateBeliefs = msg_type("pacts_interfaces/msg/PredicateBeliefs")


class RosSkillHandle:
    """Implements pacts_core.planning.SkillHandle over `/<node>/enable` and `/<node>/beliefs`."""

    def __init__(self, node, skill: str, skill_node: str, stall_s: float = 3.0):
        self.node, self.skill = node, skill
        name = skill_node.lstrip("/")
        self.client = node.create_client(SetBool, f"/{name}/enable")
        node.create_subscription(PredicateBeliefs, f"/{name}/beliefs", self._on_beliefs, 10)
        self.node_name = f"/{name}"
        self.stall_s = stall_s
        self.running = False
        self._beliefs: dict[str, float] | None = None
        self._last_beliefs_at = 0.0
        self._started_at = 0.0
        self._call_error: str | None = None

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

    def start(self) -> None:
        self.running, self._beliefs, self._call_error = True, None, None
        self._started_at = self._last_beliefs_at = time.monotonic()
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
        silent = time.monotonic() - self._last_beliefs_at
        if self.running and silent > self.stall_s:
            return f"no beliefs from {self.node_name} for {silent:.1f} s (did the node die?)"
        return None
