"""QoS profiles as rosbag2 stores them (metadata version 9: policy names, durations as sec/nsec).

The same list of profiles appears twice in a bag: as a YAML *string* in each MCAP channel's
``offered_qos_profiles`` metadata and as a YAML *list* under ``topic_metadata`` in
``metadata.yaml``. Durations use rmw's infinite value ``{sec: 9223372036, nsec: 854775807}``
for "no deadline" the way DDS reports it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Iterable

import yaml

from vibro_ros.exceptions import RecordingError

INFINITE_NS = 2**63 - 1
_POLICIES = {
    "history": ("system_default", "keep_last", "keep_all", "unknown"),
    "reliability": ("system_default", "reliable", "best_effort", "unknown", "best_available"),
    "durability": ("system_default", "transient_local", "volatile", "unknown", "best_available"),
    # rmw's enum order; index 2 (manual_by_node) is deprecated and never written.
    "liveliness": ("system_default", "automatic", "manual_by_node", "manual_by_topic", "unknown",
                   "best_available"),
}
_DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")


@dataclass(frozen=True)
class QosProfile:
    """An offered QoS profile; durations in nanoseconds (INFINITE_NS = none)."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline: int = INFINITE_NS
    lifespan: int = INFINITE_NS
    liveliness: str = "automatic"
    liveliness_lease_duration: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        for policy, names in _POLICIES.items():
            if getattr(self, policy) not in names:
                raise RecordingError(f"QoS {policy} must be one of {names}, got {getattr(self, policy)!r}")
        for name in ("depth",) + _DURATIONS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise RecordingError(f"QoS {name} must be an integer >= 0, got {value!r}")

    def to_dict(self) -> dict[str, Any]:
        """The profile as rosbag2 writes it in metadata version 9."""
        data = asdict(self)
        for name in _DURATIONS:
            data[name] = {"sec": data[name] // 1_000_000_000, "nsec": data[name] % 1_000_000_000}
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "QosProfile":
        """Parse a profile from metadata version 9 (names) or 4..8 (enum integers)."""
        try:
            values: dict[str, Any] = {}
            for policy, names in _POLICIES.items():
                raw = data[policy]
                values[policy] = names[raw] if isinstance(raw, int) and 0 <= raw < len(names) else str(raw)
            for name in _DURATIONS:
                ns = int(data[name]["sec"]) * 1_000_000_000 + int(data[name]["nsec"])
                values[name] = min(ns, INFINITE_NS)
            values["depth"] = int(data["depth"])
            values["avoid_ros_namespace_conventions"] = bool(data["avoid_ros_namespace_conventions"])
        except (KeyError, TypeError, ValueError) as err:
            raise RecordingError(f"invalid QoS profile {data!r}: {err!r}") from err
        return cls(**values)

    @classmethod
    def from_rclpy(cls, profile: Any) -> "QosProfile":
        """Convert an ``rclpy.qos.QoSProfile`` (e.g. from ``get_publishers_info_by_topic``)."""
        def policy(value: Any, names: tuple[str, ...]) -> str:
            index = int(getattr(value, "value", value))
            return names[index] if 0 <= index < len(names) else "unknown"

        def duration(value: Any) -> int:
            ns = int(getattr(value, "nanoseconds", value))
            return INFINITE_NS if ns <= 0 or ns >= INFINITE_NS else ns

        return cls(
            history=policy(profile.history, _POLICIES["history"]),
            depth=int(profile.depth),
            reliability=policy(profile.reliability, _POLICIES["reliability"]),
            durability=policy(profile.durability, _POLICIES["durability"]),
            deadline=duration(profile.deadline),
            lifespan=duration(profile.lifespan),
            liveliness=policy(profile.liveliness, _POLICIES["liveliness"]),
            liveliness_lease_duration=duration(profile.liveliness_lease_duration),
            avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
        )

    def to_rclpy(self) -> Any:
        """An ``rclpy.qos.QoSProfile`` offering this profile (infinite durations left unset)."""
        from rclpy.duration import Duration
        from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                               ReliabilityPolicy)

        def duration(ns: int) -> Duration:
            return Duration(nanoseconds=0 if ns >= INFINITE_NS else ns)

        def policy(enum: Any, name: str) -> Any:
            return enum.SYSTEM_DEFAULT if name in ("unknown", "best_available") else enum[name.upper()]

        return QoSProfile(
            history=policy(HistoryPolicy, self.history),
            depth=max(self.depth, 1),
            reliability=policy(ReliabilityPolicy, self.reliability),
            durability=policy(DurabilityPolicy, self.durability),
            deadline=duration(self.deadline),
            lifespan=duration(self.lifespan),
            liveliness=policy(LivelinessPolicy, self.liveliness),
            liveliness_lease_duration=duration(self.liveliness_lease_duration),
            avoid_ros_namespace_conventions=self.avoid_ros_namespace_conventions,
        )


def coerce_profile(value: Any) -> QosProfile:
    """A QosProfile from a QosProfile, an rclpy QoSProfile or a rosbag2-style dict."""
    if isinstance(value, QosProfile):
        return value
    if isinstance(value, dict):
        return QosProfile.from_dict(value)
    if hasattr(value, "reliability") and hasattr(value, "history"):
        return QosProfile.from_rclpy(value)
    raise RecordingError(f"not a QoS profile: {value!r}")


def dump_profiles(profiles: Iterable[QosProfile]) -> str:
    """The YAML string stored in the MCAP channel metadata (empty for no profiles)."""
    data = [p.to_dict() for p in profiles]
    if not data:
        return ""
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False).rstrip("\n")


def load_profiles(value: Any) -> list[QosProfile]:
    """Profiles from the channel-metadata string or the metadata.yaml list ('' -> [])."""
    if isinstance(value, str):
        if not value.strip():
            return []
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as err:
            raise RecordingError(f"offered_qos_profiles is not YAML: {value!r}") from err
    if not isinstance(value, list):
        raise RecordingError(f"offered_qos_profiles must be a list, got {value!r}")
    return [QosProfile.from_dict(item) for item in value]


def playback_profile(profiles: list[QosProfile], default: QosProfile | None = None) -> QosProfile:
    """The profile to offer when replaying a topic (rosbag2's rule).

    All recorded publishers alike in reliability/durability/deadline/liveliness: offer that,
    with the default history; otherwise the default profile.
    """
    default = default or QosProfile()
    if not profiles:
        return default
    first = profiles[0]
    keys = ("reliability", "durability", "deadline", "liveliness", "liveliness_lease_duration")
    if all(all(getattr(p, k) == getattr(first, k) for k in keys) for p in profiles):
        return QosProfile(**{**asdict(first), "history": default.history, "depth": default.depth})
    return default
