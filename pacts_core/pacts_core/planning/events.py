"""Executor status and the events it reports (one per transition; the planner node publishes
each as a pacts_interfaces/msg/PlanStatus)."""

from dataclasses import dataclass
from enum import IntEnum, StrEnum


class PlanState(IntEnum):
    """The `state` field of PlanStatus.msg, same numbering (DESIGN section 5)."""

    IDLE = 0
    PLANNING = 1
    EXECUTING = 2
    SUCCEEDED = 3
    FAILED = 4
    CANCELED = 5

    @property
    def terminal(self) -> bool:
        return self in (PlanState.SUCCEEDED, PlanState.FAILED, PlanState.CANCELED)


class EventKind(StrEnum):
    GOAL_ACCEPTED = "goal_accepted"  # a goal was parsed and planned for
    ATOMS_CHANGED = "atoms_changed"  # the (debounced) symbolic state changed
    WAITING = "waiting"  # a step waits for its skill to become ready (its node is not up)
    SKILL_STARTED = "skill_started"
    SKILL_STOPPED = "skill_stopped"
    STEP_SUCCEEDED = "step_succeeded"  # the active skill's effects hold
    VIOLATION = "violation"  # atoms the remaining plan needs no longer hold
    SKILL_TIMEOUT = "skill_timeout"
    SKILL_FAULT = "skill_fault"  # the skill reported it cannot run (e.g. its node is gone)
    REPLANNING = "replanning"
    REPLANNED = "replanned"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELED = "canceled"


@dataclass(frozen=True)
class Event:
    """One executor transition, with the fields of PlanStatus.msg at that moment."""

    kind: EventKind
    time: float
    goal: str
    state: PlanState
    plan: tuple[str, ...]
    step: int
    active_skill: str
    replans: int
    message: str
