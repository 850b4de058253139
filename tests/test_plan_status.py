"""PlanStatus on the wire and the executor's numbers and event kinds are one vocabulary."""

from pacts_core.planning.events import EventKind, PlanState
from pacts_ros.graph_client import STATE_NAMES, TERMINAL

from pacts_interfaces.action import ExecuteGoal
from pacts_interfaces.msg import PlanStatus


def test_plan_states_and_event_kinds_match_the_message_constants():
    assert {s.name: int(s) for s in PlanState} == {
        name: getattr(PlanStatus, name) for name in
        ("IDLE", "PLANNING", "EXECUTING", "SUCCEEDED", "FAILED", "CANCELED")}
    constants = {n.removeprefix("EVENT_"): getattr(PlanStatus, n)
                 for n in dir(PlanStatus) if n.startswith("EVENT_")}
    assert constants == {k.name: k.value for k in EventKind}
    assert STATE_NAMES[PlanStatus.SUCCEEDED] == "SUCCEEDED"
    assert TERMINAL == {PlanStatus.SUCCEEDED, PlanStatus.FAILED, PlanStatus.CANCELED}
    assert "event" in ExecuteGoal.Feedback.get_fields_and_field_types()
