"""The sensor messages the graph reads every tick, straight from their serialised bytes (a raw
subscription's): the values rclpy would put in the message, without building it.

Building a message object from CDR costs more than the middleware's delivery (about 17 us
for a Range, 42 us for a 361-beam LaserScan here, mostly the generated field setters), and
antigen_node reads 11 sensor messages per decision tick and the launcher's monitor an
/odom every tick. CDR (XCDR1, either byte order as the encapsulation says): a std_msgs/Header
first (int32 sec, uint32 nanosec, then frame_id as a uint32 length and its bytes), each field
aligned to its size from the payload's start. test_graph_conversions.py checks every reader
against rclpy's deserialisation of the same bytes. A buffer too short for what it says it
holds raises ValueError.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

from idiotypic_robot.core.sensing import Blob
from idiotypic_robot.topics.clock import NS
from idiotypic_robot.topics.quaternion import yaw_of

CDR_HEADER = 4  # encapsulation: 2 bytes of representation (0x0001 = little endian), 2 options
_BLOB = "IIffIIIIf"  # idiotypic_interfaces/Blob: color, area, x, y, left, right, top, bottom, range
_BLOB_SIZE = struct.calcsize("<" + _BLOB)


class OdomPose(NamedTuple):
    """What the graph reads of an Odometry: its stamp and the planar pose."""

    stamp_ns: int
    x: float
    y: float
    yaw: float


class ScanReading(NamedTuple):
    """What the antigens are made from of a LaserScan."""

    stamp_ns: int
    range_max: float
    ranges: np.ndarray  # float32, as the message holds them


class RangeReading(NamedTuple):
    """What the antigens are made from of a sensor_msgs/Range."""

    stamp_ns: int
    range: float
    max_range: float


class BlobsReading(NamedTuple):
    """What the antigens are made from of an idiotypic_interfaces/BlobArray."""

    stamp_ns: int
    image_width: int
    image_height: int
    blobs: tuple[Blob, ...]


class _Quaternion(NamedTuple):
    x: float
    y: float
    z: float
    w: float


def _aligned(offset: int, size: int) -> int:
    """`offset` (from the buffer's start) moved up to a multiple of `size` from the payload's."""
    return CDR_HEADER + -(-(offset - CDR_HEADER) // size) * size


def _header(data: bytes) -> tuple[str, int, int]:
    """Byte order, stamp (ns) and the offset just past a leading Header."""
    if len(data) < CDR_HEADER + 12:
        raise ValueError(f"a {len(data)}-byte message has no room for its header")
    order = "<" if data[1] else ">"
    sec, nanosec = struct.unpack_from(order + "iI", data, CDR_HEADER)
    offset = _skip_string(data, order, CDR_HEADER + 8)
    return order, sec * NS + nanosec, offset


def _skip_string(data: bytes, order: str, offset: int) -> int:
    offset = _aligned(offset, 4)
    return offset + 4 + _unpack(order + "I", data, offset)[0]


def _unpack(fmt: str, data: bytes, offset: int) -> tuple:
    try:
        return struct.unpack_from(fmt, data, offset)
    except struct.error:
        raise ValueError(f"a {len(data)}-byte message ends before its field at byte "
                         f"{offset}") from None


def odom_pose(data: bytes) -> OdomPose:
    """The stamp and pose of a nav_msgs/Odometry: after the header, child_frame_id, then
    pose.pose's 7 float64."""
    order, stamp, offset = _header(data)
    offset = _skip_string(data, order, offset)  # child_frame_id
    x, y, _z, *q = _unpack(order + "7d", data, _aligned(offset, 8))
    return OdomPose(stamp, x, y, yaw_of(_Quaternion(*q)))


def scan_reading(data: bytes) -> ScanReading:
    """A sensor_msgs/LaserScan: after the header, 7 float32 (angles, times, range_min,
    range_max), then ranges (a uint32 count and the float32 values)."""
    order, stamp, offset = _header(data)
    offset = _aligned(offset, 4)
    range_max = _unpack(order + "7f", data, offset)[6]
    count = _unpack(order + "I", data, offset + 28)[0]
    if offset + 32 + 4 * count > len(data):
        raise ValueError(f"a {len(data)}-byte LaserScan cannot hold its {count} ranges")
    ranges = np.frombuffer(data, dtype=np.dtype(np.float32).newbyteorder(order), count=count,
                           offset=offset + 32)
    return ScanReading(stamp, range_max, ranges.astype(np.float32, copy=False))


def range_reading(data: bytes) -> RangeReading:
    """A sensor_msgs/Range: after the header, uint8 radiation_type, then float32
    field_of_view, min_range, max_range, range (and variance)."""
    order, stamp, offset = _header(data)
    _fov, _min, max_range, value = _unpack(order + "4f", data, _aligned(offset + 1, 4))
    return RangeReading(stamp, value, max_range)


def blobs_reading(data: bytes) -> BlobsReading:
    """An idiotypic_interfaces/BlobArray: after the header, uint32 image_width and
    image_height, then the blobs (a uint32 count and 9 four-byte fields each)."""
    order, stamp, offset = _header(data)
    offset = _aligned(offset, 4)
    width, height, count = _unpack(order + "3I", data, offset)
    start = offset + 12
    if start + count * _BLOB_SIZE > len(data):
        raise ValueError(f"a {len(data)}-byte BlobArray cannot hold its {count} blobs")
    blobs = tuple(Blob(*fields) for fields in struct.iter_unpack(
        order + _BLOB, data[start:start + count * _BLOB_SIZE]))
    return BlobsReading(stamp, width, height, blobs)


def bool_value(data: bytes) -> bool:
    """A std_msgs/Bool."""
    if len(data) <= CDR_HEADER:
        raise ValueError(f"a {len(data)}-byte Bool holds no value")
    return data[CDR_HEADER] != 0
