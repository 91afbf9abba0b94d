"""tf2_msgs/msg/TFMessage without tf2_msgs: the recorder writes /tf and /tf_static itself.

tf2_msgs cannot be installed here, so no node can publish /tf; Foxglove still needs the frames
to place the scan and the robot. The recorder derives odom -> base_link from /odom and writes
the fixed sensor frames once on /tf_static. /odom arrives every tick, so its bytes are read
and the TFMessage written with struct (CDR, little endian) rather than through message objects;
test_bag_format.py checks both against the decoder and the encoder generated from the schema
(mcap_ros2's dynamic CDR, `encode_tf_generated`).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

from idiotypic_robot.bag.msgdefs import full_definition
from idiotypic_robot.errors import InputError

TF_TYPE = "tf2_msgs/msg/TFMessage"
TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"


@dataclass(frozen=True)
class Transform:
    """parent -> child at `stamp_ns`: translation (m) and rotation quaternion (x, y, z, w)."""

    parent: str
    child: str
    stamp_ns: int
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]

    def as_dict(self) -> dict[str, Any]:
        sec, nsec = divmod(int(self.stamp_ns), 1_000_000_000)
        tx, ty, tz = self.translation
        qx, qy, qz, qw = self.rotation
        return {
            "header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": self.parent},
            "child_frame_id": self.child,
            "transform": {
                "translation": {"x": tx, "y": ty, "z": tz},
                "rotation": {"x": qx, "y": qy, "z": qz, "w": qw},
            },
        }


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Rotation about +z by `yaw` rad (REP-103: counter-clockwise positive)."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


@cache
def _encoder() -> Any:
    from mcap_ros2._dynamic import serialize_dynamic

    definition = full_definition(TF_TYPE)
    return serialize_dynamic(TF_TYPE, definition.text)[TF_TYPE]


def encode_tf_generated(transforms: Iterable[Transform]) -> bytes:
    """CDR bytes of a TFMessage by the encoder generated from its definition (the reference)."""
    return _encoder()({"transforms": [t.as_dict() for t in transforms]})


CDR_LE = b"\x00\x01\x00\x00"  # encapsulation: CDR, little endian
_DOUBLES7 = struct.Struct("<7d")


def _pad(out: bytearray, align: int) -> None:
    """Pad to `align` bytes, counted from the end of the encapsulation header."""
    out += bytes(-(len(out) - 4) % align)


def _string(out: bytearray, text: str) -> None:
    raw = text.encode() + b"\x00"
    _pad(out, 4)
    out += struct.pack("<I", len(raw))
    out += raw


def encode_tf(transforms: Iterable[Transform]) -> bytes:
    """CDR bytes (with encapsulation header) of a TFMessage holding `transforms`."""
    items = list(transforms)
    out = bytearray(CDR_LE)
    out += struct.pack("<I", len(items))
    for t in items:
        sec, nanosec = divmod(int(t.stamp_ns), 1_000_000_000)
        _pad(out, 4)
        out += struct.pack("<iI", sec, nanosec)
        _string(out, t.parent)
        _string(out, t.child)
        _pad(out, 8)
        out += _DOUBLES7.pack(*t.translation, *t.rotation)
    return bytes(out)


def _read_string(data: bytes, offset: int) -> tuple[str, int]:
    offset += -(offset - 4) % 4
    (size,) = struct.unpack_from("<I", data, offset)
    start = offset + 4
    return data[start:start + size - 1].decode(), start + size


def transform_from_odom_cdr(data: bytes) -> Transform:
    """odom -> base_link from a serialised nav_msgs/Odometry (little-endian CDR, as every
    rmw here writes it): header, child_frame_id, then pose.pose's position and orientation.
    ValueError if the bytes are not that."""
    if data[:2] != CDR_LE[:2]:
        raise ValueError("not little-endian CDR")
    try:
        sec, nanosec = struct.unpack_from("<iI", data, 4)
        parent, offset = _read_string(data, 12)
        child, offset = _read_string(data, offset)
        offset += -(offset - 4) % 8
        x, y, z, qx, qy, qz, qw = _DOUBLES7.unpack_from(data, offset)
    except (struct.error, UnicodeDecodeError) as exc:
        raise ValueError(str(exc)) from None
    return Transform(parent or "odom", child or "base_link", sec * 1_000_000_000 + nanosec,
                     (x, y, z), (qx, qy, qz, qw))


def transform_from_odom(odom: Any) -> Transform:
    """odom -> base_link from a nav_msgs/Odometry (rclpy message or decoded object)."""
    stamp = odom.header.stamp
    p = odom.pose.pose.position
    q = odom.pose.pose.orientation
    return Transform(
        parent=odom.header.frame_id or "odom",
        child=odom.child_frame_id or "base_link",
        stamp_ns=int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec),
        translation=(float(p.x), float(p.y), float(p.z)),
        rotation=(float(q.x), float(q.y), float(q.z), float(q.w)),
    )


def static_transforms(frames: Mapping[str, Sequence[float]], parent: str,
                      stamp_ns: int) -> list[Transform]:
    """Fixed frames given as child -> [x, y, z, yaw] (m, m, m, rad) relative to `parent`."""
    out = []
    for child, pose in frames.items():
        if len(pose) != 4 or not all(math.isfinite(float(v)) for v in pose):
            raise InputError(f"static frame {child!r}: pose must be 4 finite numbers "
                             f"[x, y, z, yaw], got {list(pose)!r}")
        x, y, z, yaw = (float(v) for v in pose)
        out.append(Transform(parent, child, stamp_ns, (x, y, z), yaw_quaternion(yaw)))
    return out
