"""Checks of PACTS messages.

rclpy passes any well-typed message; `validate_message` is what receiving nodes call
to reject one whose fields disagree (e.g. an ActionChunk whose horizon x action_dim is not
len(actions)) with an error that names the problem.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np


class MessageValidationError(ValueError):
    """A message whose fields are individually fine but inconsistent with each other."""


def _type_name(message: Any) -> str:
    """`pkg/msg/Name` of a rosidl message (the nodes do not need the ros2_verbs tooling)."""
    module = type(message).__module__.split(".")
    return f"{module[0]}/{module[1]}/{type(message).__name__}"


def validate_message(message: Any) -> None:
    """Raise MessageValidationError if the fields of a PACTS message disagree."""
    check = _CHECKS.get(_type_name(message))
    if check is not None:
        check(message)


def action_chunk_array(message: Any) -> np.ndarray:
    """The validated actions of an ActionChunk as a (horizon, action_dim) float32 array."""
    validate_message(message)
    return np.asarray(message.actions, np.float32).reshape(message.horizon, message.action_dim)


def beliefs_array(message: Any) -> np.ndarray:
    """The validated beliefs of a PredicateBeliefs as a (horizon, len(names)) float32 array."""
    validate_message(message)
    return np.asarray(message.beliefs, np.float32).reshape(message.horizon, len(message.names))


def _fail(message: Any, problem: str) -> None:
    raise MessageValidationError(f"{_type_name(message)}: {problem}")


def _check_action_chunk(m: Any) -> None:
    expected = m.horizon * m.action_dim
    if expected != len(m.actions):
        _fail(m, f"horizon ({m.horizon}) x action_dim ({m.action_dim}) = {expected}, but "
                 f"actions holds {len(m.actions)} values (skill {m.skill!r})")
    if m.execute_steps > m.horizon:
        _fail(m, f"execute_steps ({m.execute_steps}) exceeds horizon ({m.horizon})")
    if not np.all(np.isfinite(np.asarray(m.actions, np.float64))):
        _fail(m, f"actions of skill {m.skill!r} contain NaN or infinity")


def _check_predicate_beliefs(m: Any) -> None:
    expected = m.horizon * len(m.names)
    if expected != len(m.beliefs):
        _fail(m, f"horizon ({m.horizon}) x len(names) ({len(m.names)}) = {expected}, but "
                 f"beliefs holds {len(m.beliefs)} values (skill {m.skill!r})")
    if len(m.next_state) != len(m.names):
        _fail(m, f"next_state holds {len(m.next_state)} values for {len(m.names)} names")
    beliefs = np.asarray(m.beliefs, np.float64)
    if beliefs.size and not (np.all(beliefs >= 0.0) and np.all(beliefs <= 1.0)):
        _fail(m, "beliefs must lie in [0, 1]")


def _check_predicate_state(m: Any) -> None:
    if len(m.values) != len(m.names):
        _fail(m, f"{len(m.values)} values for {len(m.names)} names")


def _check_observation(m: Any) -> None:
    if len(m.state_names) not in (0, len(m.state)):
        _fail(m, f"{len(m.state_names)} state_names for {len(m.state)} state values")
    if not all(math.isfinite(float(v)) for v in m.state):
        _fail(m, "state contains NaN or infinity")


def _check_plan_status(m: Any) -> None:
    if not 0 <= m.state <= 5:
        _fail(m, f"state {m.state} is none of IDLE..CANCELED (0..5)")
    if m.step > len(m.plan):
        _fail(m, f"step {m.step} is past the end of a {len(m.plan)}-step plan")


_CHECKS: dict[str, Callable[[Any], None]] = {
    "pacts_interfaces/msg/ActionChunk": _check_action_chunk,
    "pacts_interfaces/msg/PredicateBeliefs": _check_predicate_beliefs,
    "pacts_interfaces/msg/PredicateState": _check_predicate_state,
    "pacts_interfaces/msg/Observation": _check_observation,
    "pacts_interfaces/msg/PlanStatus": _check_plan_status,
}
