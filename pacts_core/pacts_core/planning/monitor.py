"""Which atoms a plan still needs, step by step (the "expected atoms" monitor).

Regressing the goal through the plan gives, for each step k, the literals that must hold when
step k starts for the rest of the plan to reach the goal:

    needed[n] = goal,    needed[k] = pre(a_k) | (needed[k+1] minus what a_k establishes)

While step k runs, its own effects are in flux (a pack skill makes the gripper busy before it
empties it again), so the monitor protects only the literals over atoms a_k does not set. The
executor replans when a protected literal breaks, and never for atoms no remaining step needs.
"""

from collections.abc import Sequence
from dataclasses import dataclass

from pacts_core.planning.symbolic import Conditions, GroundAction


@dataclass(frozen=True)
class StepMonitor:
    """What step k of a plan needs from the state."""

    action: GroundAction
    before: Conditions  # must hold for the step to start (needed[k])
    during: Conditions  # must keep holding while it runs: the rest of the plan relies on them
    own: Conditions  # the part of `during` that the step itself needs (its untouched preconditions)


def monitor_plan(plan: Sequence[GroundAction], goal: Conditions) -> list[StepMonitor]:
    """One `StepMonitor` per step, computed by regressing `goal` through `plan`."""
    monitors: list[StepMonitor] = []
    after = goal
    for action in reversed(plan):
        established = Conditions(true=after.true & action.effect.true,
                                 false=after.false & action.effect.false)
        still_needed = Conditions(true=after.true - established.true,
                                  false=after.false - established.false)
        own = action.precondition.without_atoms(action.touched)
        monitors.append(StepMonitor(
            action=action,
            before=action.precondition.union(still_needed),
            during=own.union(after.without_atoms(action.touched)),
            own=own,
        ))
        after = monitors[-1].before
    monitors.reverse()
    return monitors


def still_needed(monitors: Sequence[StepMonitor], step: int, goal: Conditions) -> Conditions:
    """The literals needed when step `step` starts; the goal itself once the plan is done."""
    return monitors[step].before if step < len(monitors) else goal
