"""PDDL problems, a unified-planning planner adapter, and the plan executor (Algorithm 1).

Importing this package imports unified-planning (~1 s): do it at start-up, not per request.
"""

from pacts_core.planning.config import ExecutorConfig
from pacts_core.planning.errors import (
    PddlError,
    PlanningError,
    UnknownNameError,
    UnsolvableGoalError,
)
from pacts_core.planning.events import Event, EventKind, PlanState
from pacts_core.planning.executor import Executor
from pacts_core.planning.planner import Planner
from pacts_core.planning.problem import PlanningProblem
from pacts_core.planning.skills import SkillHandle
from pacts_core.planning.symbolic import Conditions, GroundAction, State

__all__ = [
    "Conditions", "Event", "EventKind", "Executor", "ExecutorConfig", "GroundAction",
    "PddlError", "PlanState", "Planner", "PlanningError", "PlanningProblem", "SkillHandle",
    "State", "UnknownNameError", "UnsolvableGoalError",
]
