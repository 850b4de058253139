"""When a run's progress is undone: one rule per env, read by the demo and by compose-eval.

A rule is armed once its trigger atom holds for one of the run's objects in both the
simulator's oracle and the planner's state (the planner has taken it as done), sends its undo
command `delay_s` later, and is dropped once `unless` holds for one of the objects (too late
for the perturbation the rule stands for). The schedule is plain Python: tests drive it with
dicts and a function, no graph.
"""

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Perturbation:
    undo: str
    """sim_bridge's ~/perturb command; `{}` is the object it undoes"""
    trigger: str
    """the atom whose truth arms the rule; `{}` is a run's object"""
    flips: str
    """the atom the command makes false (the report checks the beliefs saw it)"""
    delay_s: float = 0.0
    """seconds from armed to sent"""
    unless: str | None = None
    """the rule is dropped once this atom holds for one of the run's objects"""
    retry_refused: bool = False
    """a refused command (PushBarrier: a block in the gap) is sent again until it lands"""

    def __post_init__(self):
        if self.delay_s < 0:
            raise ValueError(f"delay_s must be >= 0, got {self.delay_s}")

    def describe(self) -> str:
        """One sentence for reports, `o` standing for the object."""
        when = f"{self.delay_s:g} s after " if self.delay_s else "once "
        unless = f", unless {self.unless.format('o')} holds for one already" if self.unless \
            else ""
        return (f"`{self.undo.format('o')}`, sent {when}{self.trigger.format('o')} holds for a "
                f"goal object{unless}.")


PERTURBATIONS = {
    "cube_packing": Perturbation(undo="unpack {}", trigger="(packed {})", flips="(packed {})"),
    "robosuite_pick_place": Perturbation(undo="knock {}", trigger="(in_bin {})",
                                         flips="(in_bin {})"),
    # closed 2 s into the first transit, as the whole-scene demonstrations' early closings are:
    # the planner must open it again; dropped once a goal block is through (a closing there,
    # the other block still to pass, is in no demonstration)
    "push_barrier": Perturbation(undo="close_barrier", trigger="(barrier_open)",
                                 flips="(barrier_open)", delay_s=2.0, unless="(through {})",
                                 retry_refused=True),
}


class PerturbationSchedule:
    """One run's perturbation: call step() at every look at the run; it sends at most one
    command that lands."""

    def __init__(self, rule: Perturbation, objects: Sequence[str],
                 rng: random.Random | None = None, command: str | None = None):
        self.rule = rule
        self.objects = tuple(objects)
        self.rng = rng or random.Random(0)
        self.command = command  # sent instead of the rule's undo (the demo's --perturb)
        self.armed_at: float | None = None
        self.state = "pending"  # then "sent", "refused" or "dropped"
        self.flipped: str | None = None  # the atom the landed command made false
        self.last_refusal = ""

    def step(self, oracle: dict, symbolic: dict, perturb: Callable[[str], tuple[bool, str]],
             now: float) -> str | None:
        """perturb(command) -> (landed, message). Returns what is worth printing, or None."""
        rule = self.rule
        if self.state != "pending":
            return None
        if rule.unless and any(oracle.get(rule.unless.format(o)) for o in self.objects):
            self.state = "dropped"
            return (f"dropped, {rule.unless.format('o')} holds for a goal object (last refusal: "
                    f"{self.last_refusal or 'none'})")
        done = [o for o in self.objects if oracle.get(rule.trigger.format(o))
                and symbolic.get(rule.trigger.format(o))]
        if self.armed_at is None and done:
            self.armed_at = now
        if not done or now - self.armed_at < rule.delay_s:
            return None
        target = self.rng.choice(done)
        landed, message = perturb(self.command or rule.undo.format(target))
        if landed:
            self.state, self.flipped = "sent", rule.flips.format(target)
            return message
        if not rule.retry_refused:
            self.state = "refused"
            return message
        repeated, self.last_refusal = message == self.last_refusal, message
        return None if repeated else message  # a refusal is retried, but printed once
