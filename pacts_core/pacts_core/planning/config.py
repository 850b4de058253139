"""Settings of the plan executor; the same names as the planner node's ROS parameters."""

from dataclasses import dataclass

STATE_SOURCES = ("beliefs", "oracle")


@dataclass(frozen=True)
class ExecutorConfig:
    """How the executor plans, senses and gives up.

    engine: unified-planning one-shot engine ("pyperplan" in process, "fast-downward").
    threshold: a belief >= threshold makes an atom true.
    debounce: consecutive readings an atom's new value must show before the state takes it.
    fall_hold_s: a true atom is dropped only once its consecutive false readings also span
        this many seconds (0: debounce alone). A skill's beliefs flicker false about atoms it
        does not act on, and each fall of an atom the plan needs costs a replan; seconds, not
        readings, since skills read at different rates (scripts/eval_belief_debounce.py).
    skill_timeout_s: a skill whose effects do not hold after this long is stopped (a failure).
    max_replans: replans allowed per goal before the executor gives up.
    max_step_failures: failures of one step from one state before no plan may use it there.
    state_source: "beliefs" (the active skill's beliefs over the last known state) or
        "oracle" (a ground-truth reader, for evaluation and debugging).
    belief_scope: "effects" (a skill's beliefs may make true only the atoms its action
        changes; any atom may be reported false) or "all" (every belief is taken).
    rollback_failed_steps: a step that fails (timeout, fault) is taken to have left the atoms
        its action changes as they were when it started, so the plan can retry it; without
        this, a skill that stops half-way (gripper closed, nothing packed) may leave a state
        from which no action applies.
    step_pause_s: after a step ends (its effects hold, or it failed), wait this long before
        the next starts: the time the robot's motion to its ready pose takes.
    skill_wait_s: a step whose skill is not ready (a handle's ready() says so: its node not
        yet up, or respawning) waits this long for it before the goal fails, naming it.
    step_order: skills that run first, in this order, wherever a plan's steps may run in
        either order (e.g. tall objects before short ones, whose grasp can topple a tall
        neighbour); the others after them, as planned.
    """

    engine: str = "pyperplan"
    threshold: float = 0.5
    debounce: int = 2
    fall_hold_s: float = 0.0
    skill_timeout_s: float = 60.0
    max_replans: int = 10
    max_step_failures: int = 2
    state_source: str = "beliefs"
    belief_scope: str = "effects"
    rollback_failed_steps: bool = True
    step_pause_s: float = 0.0
    skill_wait_s: float = 60.0
    step_order: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.engine:
            raise ValueError("engine must name a planning engine, e.g. 'pyperplan'")
        if not 0.0 < self.threshold < 1.0:
            raise ValueError(f"threshold must lie in (0, 1), got {self.threshold}")
        if self.debounce < 1:
            raise ValueError(f"debounce must be >= 1 reading, got {self.debounce}")
        if not self.fall_hold_s >= 0.0:  # also refuses NaN
            raise ValueError(f"fall_hold_s must be >= 0 s, got {self.fall_hold_s}")
        if not self.skill_timeout_s > 0.0:
            raise ValueError(f"skill_timeout_s must be > 0, got {self.skill_timeout_s}")
        if self.max_replans < 0:
            raise ValueError(f"max_replans must be >= 0, got {self.max_replans}")
        if self.max_step_failures < 1:
            raise ValueError(f"max_step_failures must be >= 1, got {self.max_step_failures}")
        if self.step_pause_s < 0.0:
            raise ValueError(f"step_pause_s must be >= 0, got {self.step_pause_s}")
        if self.skill_wait_s < 0.0:
            raise ValueError(f"skill_wait_s must be >= 0, got {self.skill_wait_s}")
        if self.belief_scope not in ("effects", "all"):
            raise ValueError(f"belief_scope must be 'effects' or 'all', got '{self.belief_scope}'")
        if not all(isinstance(s, str) and s for s in self.step_order):
            raise ValueError(f"step_order must list skill names, got {self.step_order!r}")
        if self.state_source not in STATE_SOURCES:
            raise ValueError(f"state_source must be one of {STATE_SOURCES}, got "
                             f"'{self.state_source}'")
