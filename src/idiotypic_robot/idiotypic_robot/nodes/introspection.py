"""Looking at a running graph without ros2cli: message types by name, QoS matching, YAML.

rosidl_runtime_py is not installed with the pip wheels, so types are resolved by importing the
generated `pkg.msg` module (bag.msgdefs.resolve_message_type, imported here), and messages
are turned into plain Python by walking `get_fields_and_field_types()`.
"""

from __future__ import annotations

import array
import math
import re
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import yaml
from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from idiotypic_robot.bag.msgdefs import resolve_message_type  # noqa: F401 - moved there
from idiotypic_robot.errors import InputError

# --------------------------------------------------------------------------------------------
# QoS
# --------------------------------------------------------------------------------------------


def adapt_qos(publisher_qos: Iterable[QoSProfile], depth: int = 10) -> QoSProfile:
    """A subscription QoS compatible with every publisher, as `ros2 topic echo` chooses it.

    RELIABLE only if every publisher offers it (else BEST_EFFORT, which matches both);
    TRANSIENT_LOCAL only if every publisher offers it (so late joiners get latched data).
    With no publisher yet: RELIABLE + VOLATILE, the graph's default.
    """
    offered = list(publisher_qos)
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered
    )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def adapt_qos_of(policies: Iterable[tuple[str, str]], depth: int = 10) -> QoSProfile:
    """`adapt_qos` of publishers known by their (reliability, durability) names (the graph
    daemon's view, topics/graph_cache.py)."""
    return adapt_qos((QoSProfile(depth=depth, reliability=ReliabilityPolicy[r],
                                 durability=DurabilityPolicy[d]) for r, d in policies), depth)


def _duration_text(duration: Duration) -> str:
    ns = duration.nanoseconds
    # rmw reports "unspecified/infinite" as a huge value (INT64_MAX-ish or 0x7FFFFFFF s).
    if ns == 0 or ns >= 0x7FFFFFFF * 10**9:
        return "Infinite"
    return f"{ns} nanoseconds"


def format_qos(qos: QoSProfile, indent: str = "  ") -> list[str]:
    """Lines describing an endpoint's QoS, in `ros2 topic info -v` wording."""
    history = qos.history.name
    if qos.history == HistoryPolicy.KEEP_LAST:
        history = f"{history} ({qos.depth})"
    return [
        f"{indent}Reliability: {qos.reliability.name}",
        f"{indent}History (Depth): {history}",
        f"{indent}Durability: {qos.durability.name}",
        f"{indent}Lifespan: {_duration_text(qos.lifespan)}",
        f"{indent}Deadline: {_duration_text(qos.deadline)}",
        f"{indent}Liveliness: {qos.liveliness.name}",
        f"{indent}Liveliness lease duration: {_duration_text(qos.liveliness_lease_duration)}",
    ]


def format_type_hash(type_hash: Any) -> str:
    """'RIHS01_<hex>' as rosbag2 and ros2cli print type hashes."""
    value = getattr(type_hash, "value", b"")
    version = getattr(type_hash, "version", 1)
    if not value or version <= 0:
        return "INVALID"
    return f"RIHS{version:02d}_{bytes(value).hex()}"


def format_endpoint(info: Any) -> list[str]:
    """One endpoint (a TopicEndpointInfo) as lines like `ros2 topic info -v`."""
    gid = ".".join(format(x, "02x") for x in info.endpoint_gid)
    return [
        f"Node name: {info.node_name}",
        f"Node namespace: {info.node_namespace}",
        f"Topic type: {info.topic_type}",
        f"Topic type hash: {format_type_hash(info.topic_type_hash)}",
        f"Endpoint type: {info.endpoint_type.name}",
        f"GID: {gid}",
        "QoS profile:",
        *format_qos(info.qos_profile),
    ]


# --------------------------------------------------------------------------------------------
# Messages as plain data and YAML
# --------------------------------------------------------------------------------------------


class Float32(float):
    """A float that came from a float32 field: printed with float32's shortest repr."""


_FLOAT32_TYPES = {"float"}
_FLOAT_TYPES = {"float", "double", "long double"}


def _base_type(field_type: str) -> str:
    """'sequence<float, 5>' / 'float[16]' / 'sequence<std_msgs/Header>' -> element type."""
    t = field_type
    if t.startswith("sequence<"):
        t = t[len("sequence<") : -1].split(",")[0].strip()
    t = re.sub(r"\[\d*\]$", "", t)
    return t


def _scalar(value: Any, base: str) -> Any:
    if isinstance(value, np.generic):
        value = value.item()
    if base in _FLOAT32_TYPES and isinstance(value, float):
        return Float32(value)
    if isinstance(value, bytes) and len(value) == 1:  # 'octet' / 'byte'
        return value[0]
    return value


def message_to_plain(msg: Any) -> Any:
    """A ROS message as nested dicts/lists of Python scalars (field order kept)."""
    if not hasattr(msg, "get_fields_and_field_types"):
        return msg
    out: dict[str, Any] = {}
    for name, field_type in msg.get_fields_and_field_types().items():
        value = getattr(msg, name)
        base = _base_type(field_type)
        if hasattr(value, "get_fields_and_field_types"):
            out[name] = message_to_plain(value)
        elif isinstance(value, np.ndarray | array.array | list | tuple):
            items = value.tolist() if isinstance(value, np.ndarray) else value
            out[name] = [
                message_to_plain(v) if hasattr(v, "get_fields_and_field_types")
                else _scalar(v, base)
                for v in items
            ]
        elif isinstance(value, bytes) and field_type.startswith(("sequence<octet", "octet[")):
            out[name] = list(value)
        else:
            out[name] = _scalar(value, base)
    return out


def select_field(plain: Any, path: str) -> Any:
    """`a.b`, `a.b.2` or `a.b[2]` inside plain message data; InputError naming the path."""
    value = plain
    parts = [p for p in re.split(r"\.|\[(\d+)\]", path) if p]
    walked: list[str] = []
    for part in parts:
        walked.append(part)
        if isinstance(value, dict) and part in value:
            value = value[part]
        elif isinstance(value, list) and part.isdigit() and int(part) < len(value):
            value = value[int(part)]
        else:
            choices = ", ".join(value) if isinstance(value, dict) else "none"
            raise InputError(
                f"--field {path}: no field '{'.'.join(walked)}' (fields here: {choices})"
            )
    return value


class _Dumper(yaml.SafeDumper):
    """YAML like ros2 topic echo, but arrays of scalars on one line (flow style)."""


def _float_repr(dumper: yaml.SafeDumper, value: float) -> yaml.Node:
    if math.isnan(value):
        text = ".nan"
    elif math.isinf(value):
        text = ".inf" if value > 0 else "-.inf"
    elif isinstance(value, Float32):
        text = repr(float(str(np.float32(value))))
    else:
        text = repr(float(value))
    if "e" in text and "." not in text:  # YAML 1.1 needs the dot to read it back as a float
        mantissa, _, exponent = text.partition("e")
        text = f"{mantissa}.0e{exponent}"
    return dumper.represent_scalar("tag:yaml.org,2002:float", text)


def _list_repr(dumper: yaml.SafeDumper, value: list[Any]) -> yaml.Node:
    flow = all(not isinstance(v, dict | list) for v in value)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", value, flow_style=flow)


_Dumper.add_representer(float, _float_repr)
_Dumper.add_representer(Float32, _float_repr)
_Dumper.add_representer(list, _list_repr)


def truncate(plain: Any, length: int | None, no_arrays: bool = False) -> Any:
    """Shorten long arrays and strings for display (`--truncate-length`, `--no-arr`)."""
    if isinstance(plain, dict):
        return {k: truncate(v, length, no_arrays) for k, v in plain.items()}
    if isinstance(plain, list):
        if no_arrays:
            return f"<array of {len(plain)} items>"
        items = [truncate(v, length, no_arrays) for v in plain]
        if length is not None and len(items) > length:
            return [*items[:length], "..."]
        return items
    if isinstance(plain, str) and length is not None and len(plain) > length:
        return plain[:length] + "..."
    return plain


def to_yaml(plain: Any) -> str:
    """YAML text of plain message data (no trailing document marker)."""
    if not isinstance(plain, dict | list):
        return yaml.dump(plain, Dumper=_Dumper, explicit_end=False).removesuffix("...\n")
    return yaml.dump(
        plain, Dumper=_Dumper, sort_keys=False, default_flow_style=False, width=1 << 30
    )


def message_to_yaml(
    msg: Any,
    field: str | None = None,
    truncate_length: int | None = None,
    no_arrays: bool = False,
) -> str:
    plain = message_to_plain(msg)
    if field:
        plain = select_field(plain, field)
    return to_yaml(truncate(plain, truncate_length, no_arrays))


def topic_types(graph: Sequence[tuple[str, list[str]]], topic: str) -> list[str]:
    """The types advertised for `topic` in a get_topic_names_and_types() answer."""
    for name, types in graph:
        if name == topic:
            return list(types)
    return []
