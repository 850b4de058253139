"""rclpy.qos: QoS profiles with rclpy's names and defaults, mapped onto Cyclone policies."""

from __future__ import annotations

from enum import Enum, IntEnum

from cyclonedds.core import Policy, Qos
from cyclonedds.internal import dds_infinity

from .duration import Duration


class _ShortKeys(IntEnum):
    @classmethod
    def short_keys(cls) -> list[str]:
        return [m.name.lower() for m in cls if m.name not in ("UNKNOWN",)]

    @classmethod
    def get_from_short_key(cls, name: str) -> _ShortKeys:
        try:
            return cls[name.upper()]
        except KeyError:
            raise ValueError(
                f"{name!r} is not a {cls.__name__}; choose one of {', '.join(cls.short_keys())}"
            ) from None

    @property
    def short_key(self) -> str:
        return self.name.lower()


class HistoryPolicy(_ShortKeys):
    SYSTEM_DEFAULT = 0
    KEEP_LAST = 1
    KEEP_ALL = 2
    UNKNOWN = 3


class ReliabilityPolicy(_ShortKeys):
    SYSTEM_DEFAULT = 0
    RELIABLE = 1
    BEST_EFFORT = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class DurabilityPolicy(_ShortKeys):
    SYSTEM_DEFAULT = 0
    TRANSIENT_LOCAL = 1
    VOLATILE = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class LivelinessPolicy(_ShortKeys):
    SYSTEM_DEFAULT = 0
    AUTOMATIC = 1
    MANUAL_BY_TOPIC = 3
    UNKNOWN = 4
    BEST_AVAILABLE = 5


QoSHistoryPolicy = HistoryPolicy
QoSReliabilityPolicy = ReliabilityPolicy
QoSDurabilityPolicy = DurabilityPolicy
QoSLivelinessPolicy = LivelinessPolicy

_INFINITE = Duration(seconds=0)  # rmw reads a zero duration as "unspecified" (infinite)


class QoSProfile:
    """rclpy.qos.QoSProfile; unset policies take rmw's defaults (reliable, volatile, depth 10)."""

    __slots__ = (
        "history", "depth", "reliability", "durability", "lifespan", "deadline",
        "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions",
    )

    def __init__(
        self,
        *,
        history: HistoryPolicy | int | None = None,
        depth: int | None = None,
        reliability: ReliabilityPolicy | int = ReliabilityPolicy.RELIABLE,
        durability: DurabilityPolicy | int = DurabilityPolicy.VOLATILE,
        lifespan: Duration = _INFINITE,
        deadline: Duration = _INFINITE,
        liveliness: LivelinessPolicy | int = LivelinessPolicy.SYSTEM_DEFAULT,
        liveliness_lease_duration: Duration = _INFINITE,
        avoid_ros_namespace_conventions: bool = False,
    ) -> None:
        if history is None and depth is None:
            raise ValueError("QoSProfile needs a history policy or a depth")
        self.history = HistoryPolicy(
            history if history is not None else HistoryPolicy.KEEP_LAST
        )
        if depth is not None and (not isinstance(depth, int) or depth < 0):
            raise ValueError(f"QoS depth must be a non-negative integer, got {depth!r}")
        self.depth = 10 if depth is None else depth
        if self.history == HistoryPolicy.KEEP_LAST and self.depth == 0:
            raise ValueError("keep_last history needs a depth of at least 1")
        self.reliability = ReliabilityPolicy(reliability)
        self.durability = DurabilityPolicy(durability)
        self.lifespan = lifespan
        self.deadline = deadline
        self.liveliness = LivelinessPolicy(liveliness)
        self.liveliness_lease_duration = liveliness_lease_duration
        self.avoid_ros_namespace_conventions = bool(avoid_ros_namespace_conventions)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, QoSProfile):
            return NotImplemented
        return all(getattr(self, s) == getattr(other, s) for s in self.__slots__)

    def __repr__(self) -> str:
        return (
            f"QoSProfile(history={self.history.name}, depth={self.depth}, "
            f"reliability={self.reliability.name}, durability={self.durability.name})"
        )


def as_profile(qos_or_depth: QoSProfile | int) -> QoSProfile:
    """What rclpy accepts where a QoS goes: a profile or a keep_last depth."""
    if isinstance(qos_or_depth, QoSProfile):
        return qos_or_depth
    if isinstance(qos_or_depth, int) and not isinstance(qos_or_depth, bool):
        return QoSProfile(depth=qos_or_depth)
    raise TypeError(f"expected a QoSProfile or a history depth, got {qos_or_depth!r}")


def dds_qos(profile: QoSProfile, *, writer: bool, user_data: bytes = b"") -> Qos:
    """Every Cyclone policy set explicitly (a bare Cyclone reader would be best effort)."""
    reliability = profile.reliability
    durability = profile.durability
    # BEST_AVAILABLE: writers offer the strongest policy, readers ask for the weakest.
    if reliability == ReliabilityPolicy.BEST_AVAILABLE:
        reliability = ReliabilityPolicy.RELIABLE if writer else ReliabilityPolicy.BEST_EFFORT
    if durability == DurabilityPolicy.BEST_AVAILABLE:
        durability = DurabilityPolicy.TRANSIENT_LOCAL if writer else DurabilityPolicy.VOLATILE
    policies = [
        Policy.Reliability.BestEffort
        if reliability == ReliabilityPolicy.BEST_EFFORT
        else Policy.Reliability.Reliable(max_blocking_time=dds_infinity),
        Policy.Durability.TransientLocal
        if durability == DurabilityPolicy.TRANSIENT_LOCAL
        else Policy.Durability.Volatile,
        Policy.History.KeepAll
        if profile.history == HistoryPolicy.KEEP_ALL
        else Policy.History.KeepLast(depth=profile.depth),
        Policy.DataRepresentation(use_cdrv0_representation=True),
        Policy.WriterDataLifecycle(autodispose=False),
    ]
    if profile.deadline.nanoseconds > 0:
        policies.append(Policy.Deadline(deadline=profile.deadline.nanoseconds))
    if profile.lifespan.nanoseconds > 0:
        policies.append(Policy.Lifespan(lifespan=profile.lifespan.nanoseconds))
    lease = profile.liveliness_lease_duration.nanoseconds or dds_infinity
    if profile.liveliness == LivelinessPolicy.MANUAL_BY_TOPIC:
        policies.append(Policy.Liveliness.ManualByTopic(lease_duration=lease))
    else:
        policies.append(Policy.Liveliness.Automatic(lease_duration=lease))
    if user_data:
        policies.append(Policy.Userdata(data=user_data))
    return Qos(*policies)


qos_profile_default = QoSProfile(depth=10)
qos_profile_system_default = QoSProfile(
    history=HistoryPolicy.SYSTEM_DEFAULT,
    depth=10,
    reliability=ReliabilityPolicy.SYSTEM_DEFAULT,
    durability=DurabilityPolicy.SYSTEM_DEFAULT,
)
qos_profile_sensor_data = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
qos_profile_services_default = QoSProfile(depth=10)
qos_profile_parameters = QoSProfile(depth=1000)
qos_profile_parameter_events = QoSProfile(depth=1000)
qos_profile_action_status_default = QoSProfile(
    depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
# Not in rclpy: latched state such as /planner/status (reliable + transient_local, last sample).
qos_profile_latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class QoSPresetProfiles(Enum):
    SYSTEM_DEFAULT = qos_profile_system_default
    SENSOR_DATA = qos_profile_sensor_data
    SERVICES_DEFAULT = qos_profile_services_default
    PARAMETERS = qos_profile_parameters
    PARAMETER_EVENTS = qos_profile_parameter_events
    ACTION_STATUS_DEFAULT = qos_profile_action_status_default

    @classmethod
    def get_from_short_key(cls, name: str) -> QoSProfile:
        return cls[name.upper()].value
