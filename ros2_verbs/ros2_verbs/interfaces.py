"""Message, service and action classes by name, as the ros2 verbs take them on the command line.

    Observation = msg_type("pacts_interfaces/msg/Observation")   # fields as keyword arguments
    Trigger = msg_type("std_srvs/srv/Trigger")                    # .Request / .Response
"""

from __future__ import annotations

import importlib
from typing import Any


class UnknownInterfaceError(LookupError):
    """A type name that no installed interface package defines."""


def msg_type(name: str) -> Any:
    """The rosidl class of `pkg/msg/Name`, `pkg/srv/Name` or `pkg/action/Name` (`pkg/Name` tries
    msg, then srv, then action)."""
    parts = name.strip("/").split("/")
    kinds = ["msg", "srv", "action"] if len(parts) == 2 else parts[1:2]
    if len(parts) not in (2, 3) or not all(kinds) or kinds[0] not in ("msg", "srv", "action"):
        raise ValueError(f"malformed type name {name!r}: expected 'package/msg|srv|action/Name'")
    package, type_name = parts[0], parts[-1]
    for kind in kinds:
        # rosidl_runtime_py.utilities does this lookup, but it is not on the package index.
        try:
            module = importlib.import_module(f"{package}.{kind}")
        except ModuleNotFoundError:
            continue
        cls = getattr(module, type_name, None)
        if isinstance(cls, type):
            return cls
    raise UnknownInterfaceError(
        f"unknown type {name!r}: no interface package provides {package}/{'|'.join(kinds)}/"
        f"{type_name} (is it built and in AMENT_PREFIX_PATH?)")


def type_name_of(message_or_class: Any) -> str:
    """`pkg/msg/Name` of a rosidl message (or class)."""
    cls = message_or_class if isinstance(message_or_class, type) else type(message_or_class)
    module = cls.__module__.split(".")
    return f"{module[0]}/{module[1]}/{cls.__name__}"
