"""The sim's messages of every tick as CDR bytes, published raw (rclpy `publish(bytes)`).

Each message is serialised once from its template (conversions.sensor_templates: every field
that never changes) and each tick writes only what changes (stamp, pose, ranges, ...) into a
copy of those bytes. Converting a message object costs more than writing it to the
middleware (about 70 of 100 us for an Odometry read by three nodes), and the sim publishes
one /clock and /odom every tick. Where a field lies in the bytes is found, not computed: the
template is serialised once more with a marker value in that field and the marker's bytes
are looked up (`field_offset`). test_sim_messages.py checks every writer against
rclpy's serialisation of the message filled by conversions.py, byte for byte.
"""

from __future__ import annotations

import copy
import math
import struct
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from rclpy.serialization import serialize_message

from idiotypic_robot.topics.clock import NS

CDR_LE = b"\x00\x01\x00\x00"  # encapsulation: CDR, little endian (as every rmw here writes)
STAMP_AT = len(CDR_LE)  # a std_msgs/Header, so its stamp, comes first in these messages
MARKER = 1234.125  # a marker value no template holds (exact in float32 and float64)
_STAMP = struct.Struct("<iI")
_PAIR = struct.Struct("<2d")
_QUATERNION = struct.Struct("<4d")
_DOUBLE = struct.Struct("<d")
_FLOAT = struct.Struct("<f")


def field_offset(template: Any, assign: Callable[[Any, float], None], fmt: str = "<d") -> int:
    """Where in the serialised `template` the field that `assign(msg, value)` sets lies: the
    one place the marker's bytes appear once `assign` has written the marker into a copy."""
    probe = copy.deepcopy(template)
    assign(probe, MARKER)
    data = serialize_message(probe)
    packed = struct.pack(fmt, MARKER)
    at = data.find(packed)
    if at < 0 or data.find(packed, at + 1) >= 0 or serialize_message(template)[at:at + len(
            packed)] == packed:
        raise ValueError(f"no single place for the field of {type(template).__name__}")
    return at


def _stamped(template: Any) -> bytearray:
    data = serialize_message(template)
    if data[:2] != CDR_LE[:2]:
        raise ValueError("the middleware's CDR is not little endian")
    return bytearray(data)


def clock_bytes(ns: int) -> bytes:
    """A rosgraph_msgs/Clock at `ns`."""
    return CDR_LE + _STAMP.pack(*divmod(ns, NS))


class OdometryWriter:
    """nav_msgs/Odometry bytes of (pose, velocity, stamp), as conversions.fill_odometry."""

    def __init__(self, template: Any) -> None:
        self._bytes = _stamped(template)

        def set_x(m: Any, v: float) -> None:
            m.pose.pose.position.x = v

        def set_qx(m: Any, v: float) -> None:
            m.pose.pose.orientation.x = v

        def set_v(m: Any, v: float) -> None:
            m.twist.twist.linear.x = v

        def set_w(m: Any, v: float) -> None:
            m.twist.twist.angular.z = v

        self._xy = field_offset(template, set_x)  # position.y follows x
        self._q = field_offset(template, set_qx)  # x, y, z, w
        self._v = field_offset(template, set_v)
        self._w = field_offset(template, set_w)

    def __call__(self, pose: Sequence[float], velocity: Sequence[float], ns: int) -> bytes:
        out = self._bytes
        _STAMP.pack_into(out, STAMP_AT, *divmod(ns, NS))
        _PAIR.pack_into(out, self._xy, pose[0], pose[1])
        half = pose[2] / 2.0
        _QUATERNION.pack_into(out, self._q, 0.0, 0.0, math.sin(half), math.cos(half))
        _DOUBLE.pack_into(out, self._v, velocity[0])
        _DOUBLE.pack_into(out, self._w, velocity[1])
        return bytes(out)


class ScanWriter:
    """sensor_msgs/LaserScan bytes of a frame's float32 ranges (as many as the template's
    beams, which `beams` gives), as conversions.fill_sensors."""

    def __init__(self, template: Any, beams: int) -> None:
        filled = copy.deepcopy(template)
        filled.ranges = [0.0] * beams
        self._bytes = _stamped(filled)
        self._n = beams

        def set_first(m: Any, v: float) -> None:
            m.ranges[0] = v

        self._ranges = field_offset(filled, set_first, "<f")

    def __call__(self, ranges: np.ndarray, ns: int) -> bytes:
        values = np.ascontiguousarray(ranges, dtype="<f4")
        if values.shape != (self._n,):
            raise ValueError(f"a scan of {values.shape} ranges, the template has {self._n}")
        out = self._bytes
        _STAMP.pack_into(out, STAMP_AT, *divmod(ns, NS))
        out[self._ranges:self._ranges + 4 * self._n] = values.tobytes()
        return bytes(out)


class RangeWriter:
    """sensor_msgs/Range bytes of one reading, as conversions.fill_sensors."""

    def __init__(self, template: Any) -> None:
        self._bytes = _stamped(template)

        def set_range(m: Any, v: float) -> None:
            m.range = v

        self._range = field_offset(template, set_range, "<f")

    def __call__(self, value: float, ns: int) -> bytes:
        out = self._bytes
        _STAMP.pack_into(out, STAMP_AT, *divmod(ns, NS))
        _FLOAT.pack_into(out, self._range, value)
        return bytes(out)


def bool_bytes(msg_type: type) -> tuple[bytes, bytes]:
    """The serialised std_msgs/Bool false and true."""
    return serialize_message(msg_type(data=False)), serialize_message(msg_type(data=True))
