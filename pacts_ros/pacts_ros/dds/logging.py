"""rclpy.logging: named loggers that print the way rcutils does, to stderr.

Line format: `[INFO] [1717000000.123456789] [node_name]: message`. Levels come from
`--ros-args --log-level [name:=]level` or set_logger_level(); the default is INFO.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from enum import IntEnum
from typing import Any


class LoggingSeverity(IntEnum):
    UNSET = 0
    DEBUG = 10
    INFO = 20
    WARN = 30
    ERROR = 40
    FATAL = 50


_levels: dict[str, LoggingSeverity] = {}
_default_level = LoggingSeverity.INFO
_output_lock = threading.Lock()


def get_logging_severity_from_string(name: str) -> LoggingSeverity:
    try:
        return LoggingSeverity[name.strip().upper().replace("WARNING", "WARN")]
    except KeyError:
        choices = ", ".join(s.name.lower() for s in LoggingSeverity if s != LoggingSeverity.UNSET)
        raise ValueError(f"unknown log level {name!r}; choose one of {choices}") from None


def set_logger_level(name: str, level: LoggingSeverity | int | str) -> None:
    """Set the level of one logger (and its children); name '' sets the default level."""
    global _default_level
    if isinstance(level, str):
        severity = get_logging_severity_from_string(level)
    else:
        severity = LoggingSeverity(level)
    if name:
        _levels[name] = severity
    else:
        _default_level = severity


def get_logger_effective_level(name: str) -> LoggingSeverity:
    while name:
        level = _levels.get(name)
        if level is not None and level != LoggingSeverity.UNSET:
            return level
        name = name.rpartition(".")[0]
    return _default_level


class RcutilsLogger:
    """rclpy's logger type; `once`, `skip_first` and `throttle_duration_sec` are per call site."""

    def __init__(self, name: str = "") -> None:
        self.name = name
        self._call_sites: dict[tuple[str, int], list[float]] = {}

    def get_child(self, name: str) -> RcutilsLogger:
        if not name:
            raise ValueError("a child logger needs a name")
        return RcutilsLogger(f"{self.name}.{name}" if self.name else name)

    def set_level(self, level: LoggingSeverity | int | str) -> None:
        set_logger_level(self.name, level)

    def get_effective_level(self) -> LoggingSeverity:
        return get_logger_effective_level(self.name)

    def is_enabled_for(self, severity: LoggingSeverity | int) -> bool:
        return severity >= self.get_effective_level()

    def log(self, message: Any, severity: LoggingSeverity | int, **options: Any) -> bool:
        return self._emit(str(message), LoggingSeverity(severity), options, depth=2)

    def debug(self, message: Any, **options: Any) -> bool:
        return self._emit(str(message), LoggingSeverity.DEBUG, options, depth=2)

    def info(self, message: Any, **options: Any) -> bool:
        return self._emit(str(message), LoggingSeverity.INFO, options, depth=2)

    def warning(self, message: Any, **options: Any) -> bool:
        return self._emit(str(message), LoggingSeverity.WARN, options, depth=2)

    warn = warning

    def error(self, message: Any, **options: Any) -> bool:
        return self._emit(str(message), LoggingSeverity.ERROR, options, depth=2)

    def fatal(self, message: Any, **options: Any) -> bool:
        return self._emit(str(message), LoggingSeverity.FATAL, options, depth=2)

    def _emit(
        self, message: str, severity: LoggingSeverity, options: dict[str, Any], depth: int
    ) -> bool:
        if not self.is_enabled_for(severity):
            return False
        unknown = set(options) - {"once", "skip_first", "throttle_duration_sec",
                                  "throttle_time_source_type"}
        if unknown:
            raise TypeError(f"unknown logging option(s): {', '.join(sorted(unknown))}")
        if options and not self._passes_filters(options, depth + 1):
            return False
        now = time.time_ns()
        line = f"[{severity.name}] [{now // 1_000_000_000}.{now % 1_000_000_000:09d}] " \
               f"[{self.name}]: {message}\n"
        stream = sys.stdout if os.environ.get("RCUTILS_LOGGING_USE_STDOUT") == "1" else sys.stderr
        with _output_lock:
            stream.write(line)
            stream.flush()
        return True

    def _passes_filters(self, options: dict[str, Any], depth: int) -> bool:
        frame = sys._getframe(depth)
        site = (frame.f_code.co_filename, frame.f_lineno)
        state = self._call_sites.setdefault(site, [0.0, -1.0])  # [calls so far, last emitted]
        state[0] += 1
        if options.get("once") and state[0] > 1:
            return False
        if options.get("skip_first") and state[0] == 1:
            return False
        period = options.get("throttle_duration_sec")
        if period:
            now = time.monotonic()
            if state[1] >= 0 and now - state[1] < float(period):
                return False
            state[1] = now
        return True


def get_logger(name: str) -> RcutilsLogger:
    return RcutilsLogger(name)
