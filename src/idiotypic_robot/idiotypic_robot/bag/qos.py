"""QoS profiles as rosbag2 stores them (channel metadata `offered_qos_profiles`).

rosbag2 (metadata version 9, Jazzy) writes a YAML list with one map per publisher: policy
names as rmw's short strings, durations as {sec, nsec}. Profiles are kept here as plain dicts
so that reading a bag needs no ROS; conversion to rclpy objects is lazy.

A publisher in another process announces its reliability and durability through DDS
discovery but not its history or depth: rmw reports those as `unknown` and 0, and rosbag2
records them so, as the recorder does (bag/tap.py). `short` names durability and leaves such a
history out (`bag info` printed `reliable, volatile, unknown`, which read as an unknown
durability).
"""

from __future__ import annotations

from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.params.files import parse_yaml

# rmw enum values -> the strings rmw_qos_*_policy_to_str returns (and rosbag2 writes).
HISTORY = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
RELIABILITY = {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown",
               4: "best_available"}
DURABILITY = {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown",
              4: "best_available"}
LIVELINESS = {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown",
              5: "best_available"}
_POLICIES = {"history": HISTORY, "reliability": RELIABILITY, "durability": DURABILITY,
             "liveliness": LIVELINESS}
_DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")
INFINITE_NS = 2**63 - 1  # RMW_DURATION_INFINITE
_ORDER = ("history", "depth", "reliability", "durability", "deadline", "lifespan",
          "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions")


def _ns_to_time(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def profile_from_rclpy(qos: Any) -> dict[str, Any]:
    """An rclpy QoSProfile (e.g. TopicEndpointInfo.qos_profile) as rosbag2's dict."""
    return {
        "history": HISTORY.get(int(qos.history), "unknown"),
        "depth": int(qos.depth),
        "reliability": RELIABILITY.get(int(qos.reliability), "unknown"),
        "durability": DURABILITY.get(int(qos.durability), "unknown"),
        "deadline": _ns_to_time(qos.deadline.nanoseconds),
        "lifespan": _ns_to_time(qos.lifespan.nanoseconds),
        "liveliness": LIVELINESS.get(int(qos.liveliness), "unknown"),
        "liveliness_lease_duration": _ns_to_time(qos.liveliness_lease_duration.nanoseconds),
        "avoid_ros_namespace_conventions": bool(qos.avoid_ros_namespace_conventions),
    }


def default_profile(depth: int = 10, reliability: str = "reliable",
                    durability: str = "volatile") -> dict[str, Any]:
    """A keep-last profile with infinite durations (what a plain publisher offers)."""
    infinite = _ns_to_time(INFINITE_NS)
    return {
        "history": "keep_last", "depth": depth, "reliability": reliability,
        "durability": durability, "deadline": dict(infinite), "lifespan": dict(infinite),
        "liveliness": "automatic", "liveliness_lease_duration": dict(infinite),
        "avoid_ros_namespace_conventions": False,
    }


def profiles_to_yaml(profiles: list[dict[str, Any]]) -> str:
    """Block YAML laid out like yaml-cpp's Dump of rosbag2's node (empty list -> "")."""
    if not profiles:
        return ""
    lines: list[str] = []
    for profile in profiles:
        first = True
        for key in _ORDER:
            value = profile[key]
            lead = "- " if first else "  "
            first = False
            if isinstance(value, dict):
                lines.append(f"{lead}{key}:")
                lines.append(f"    sec: {int(value['sec'])}")
                lines.append(f"    nsec: {int(value['nsec'])}")
            elif isinstance(value, bool):
                lines.append(f"{lead}{key}: {'true' if value else 'false'}")
            else:
                lines.append(f"{lead}{key}: {value}")
    return "\n".join(lines)


def _policy(name: str, value: Any, table: dict[int, str]) -> str:
    if isinstance(value, bool):
        raise ValueError(f"{name} {value!r}")
    if isinstance(value, int):  # metadata version <= 8 stored the enum values
        if value not in table:
            raise ValueError(f"{name} {value!r}")
        return table[value]
    text = str(value).strip().lower()
    if text not in table.values():
        raise ValueError(f"{name} {value!r}")
    return text


def profiles_from_yaml(text: str, where: str = "offered_qos_profiles") -> list[dict[str, Any]]:
    """Parse the metadata string (string or integer policy forms); InputError if malformed."""
    if not text or not text.strip():
        return []
    try:
        data = parse_yaml(text, where)
        if not isinstance(data, list):
            raise ValueError("not a list")
        out = []
        for item in data:
            profile = default_profile()
            for key, table in _POLICIES.items():
                if key in item:
                    profile[key] = _policy(key, item[key], table)
            if "depth" in item:
                profile["depth"] = int(item["depth"])
            for key in _DURATIONS:
                if key in item:
                    profile[key] = {"sec": int(item[key]["sec"]), "nsec": int(item[key]["nsec"])}
            if "avoid_ros_namespace_conventions" in item:
                profile["avoid_ros_namespace_conventions"] = bool(
                    item["avoid_ros_namespace_conventions"])
            out.append(profile)
        return out
    except (ValueError, TypeError, KeyError) as exc:
        raise InputError(f"{where}: malformed QoS YAML ({exc})") from None


def short(profile: dict[str, Any]) -> str:
    """One line: `reliable, durability volatile, keep_last(10)`; the history only when the
    profile holds one (not a discovered publisher's `unknown`)."""
    history = profile["history"]
    text = f"{profile['reliability']}, durability {profile['durability']}"
    if history == "keep_last":
        return f"{text}, keep_last({profile['depth']})"
    return text if history == "unknown" else f"{text}, {history}"


def offered(profiles: list[dict[str, Any]]) -> str:
    """What `bag info` says of a topic's recorded offers: the first publisher's `short`, how
    many more there were and which of reliability and durability they differ in."""
    if not profiles:
        return "none recorded"
    first, others = profiles[0], profiles[1:]
    text = short(first)
    if others:
        differ = [k for k in ("reliability", "durability") if any(p[k] != first[k]
                                                                  for p in others)]
        text += f" (+{len(others)} more publishers" + (
            f", {' and '.join(differ)} differing)" if differ else ")")
    return text


def request_for_offers(offers: list[dict[str, Any]], depth: int) -> dict[str, Any]:
    """Subscription profile that connects to every publisher and gets what it offers.

    As rosbag2's adapt_request_to_offers: reliable only if every publisher is reliable,
    transient local only if every publisher is (so latched data is received).
    """
    if not offers:
        return default_profile(depth)
    reliable = all(o["reliability"] == "reliable" for o in offers)
    latched = all(o["durability"] == "transient_local" for o in offers)
    return default_profile(depth, "reliable" if reliable else "best_effort",
                           "transient_local" if latched else "volatile")


def offer_for_playback(recorded: list[dict[str, Any]], depth: int = 10) -> dict[str, Any]:
    """Publisher profile for replay: the recorded one when all publishers agreed (rosbag2)."""
    if not recorded:
        return default_profile(depth)
    ref = recorded[0]
    keys = ("reliability", "durability", "deadline", "liveliness", "liveliness_lease_duration")
    if all(all(p[k] == ref[k] for k in keys) for p in recorded):
        out = dict(ref)
        out["history"], out["depth"] = "keep_last", depth
        for key in ("reliability", "durability"):
            if out[key] in ("unknown", "best_available"):
                out[key] = "system_default"
        if out["liveliness"] in ("unknown", "best_available"):
            out["liveliness"] = "system_default"
        return out
    return default_profile(depth)


def to_rclpy(profile: dict[str, Any]) -> Any:
    """rclpy QoSProfile for a dict profile (imports rclpy)."""
    from rclpy.duration import Duration
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        LivelinessPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )

    def enum(cls: Any, table: dict[int, str], value: str) -> Any:
        inverse = {v: k for k, v in table.items()}
        return cls(inverse[value])

    def dur(value: dict[str, int]) -> Any:
        ns = int(value["sec"]) * 1_000_000_000 + int(value["nsec"])
        return Duration(nanoseconds=min(ns, INFINITE_NS))

    history = profile["history"] if profile["history"] in ("keep_last", "keep_all") else (
        "keep_last")
    return QoSProfile(
        history=enum(HistoryPolicy, HISTORY, history),
        depth=max(1, int(profile["depth"])),
        reliability=enum(ReliabilityPolicy, RELIABILITY, profile["reliability"]),
        durability=enum(DurabilityPolicy, DURABILITY, profile["durability"]),
        deadline=dur(profile["deadline"]),
        lifespan=dur(profile["lifespan"]),
        liveliness=enum(LivelinessPolicy, LIVELINESS, profile["liveliness"]),
        liveliness_lease_duration=dur(profile["liveliness_lease_duration"]),
        avoid_ros_namespace_conventions=bool(profile["avoid_ros_namespace_conventions"]),
    )
