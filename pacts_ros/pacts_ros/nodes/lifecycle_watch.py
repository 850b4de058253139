"""One managed node's lifecycle state as another node sees it, by polling its ~/get_state: a
bond of sorts, since a node that stops answering (killed, hung) shows as "unknown"."""

import math
import time

from lifecycle_msgs.srv import GetState

UNKNOWN = "unknown"


class LifecycleWatch:
    def __init__(self, node, target: str, timeout_s: float = 2.0):
        self.target = "/" + target.lstrip("/")
        self.client = node.create_client(GetState, f"{self.target}/get_state")
        self.timeout_s = timeout_s
        self.state = UNKNOWN
        self.answered_at = -math.inf
        self._pending = None
        self._sent_at = 0.0

    @property
    def active(self) -> bool:
        return self.state == "active"

    def poll(self) -> None:
        """Ask again unless a question is out and not yet overdue; forget an old answer."""
        now = time.monotonic()
        if self._pending is not None:
            if not self._pending.done() and now - self._sent_at < self.timeout_s:
                return
            if not self._pending.done():
                self.client.remove_pending_request(self._pending)
            self._pending = None
        if now - self.answered_at > self.timeout_s:
            self.state = UNKNOWN
        if not self.client.service_is_ready():
            return
        self._sent_at = now
        self._pending = self.client.call_async(GetState.Request())
        self._pending.add_done_callback(self._on_state)

    def _on_state(self, future) -> None:
        if future.cancelled() or future.exception() is not None:
            return
        self.state = future.result().current_state.label
        self.answered_at = time.monotonic()

    def set_state(self, label: str) -> None:
        """What a transition's answer told us, without waiting for the next poll."""
        self.state, self.answered_at = label, time.monotonic()
