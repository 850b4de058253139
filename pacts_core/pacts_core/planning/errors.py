"""Errors of the planning layer: each names what was wrong so a user can fix the input."""


class PlanningError(ValueError):
    """Base class: bad PDDL, bad names, unsolvable goals, engine failures."""


class PddlError(PlanningError):
    """A domain, problem, goal or action string that is not valid PDDL (or not supported)."""


class UnknownNameError(PlanningError):
    """A predicate, object, type, action or skill name that the problem does not declare."""


class UnsolvableGoalError(PlanningError):
    """No plan reaches the goal from the given state with the available actions."""
