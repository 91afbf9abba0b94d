"""tf2_msgs/msg/TFMessage without tf2_msgs: the recorder writes /tf and /tf_static itself.

tf2_msgs cannot be installed here, so no node can publish /tf; Foxglove still needs the frames
to place the scan and the robot. The recorder derives odom -> base_link from /odom and writes
the fixed sensor frames once on /tf_static. Serialisation is generated from the concatenated
definition (mcap_ros2's dynamic CDR encoder), so the bytes are exactly what the schema says.
"""

from __future__ import annotations

import math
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


def encode_tf(transforms: Iterable[Transform]) -> bytes:
    """CDR bytes (with encapsulation header) of a TFMessage holding `transforms`."""
    return _encoder()({"transforms": [t.as_dict() for t in transforms]})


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
