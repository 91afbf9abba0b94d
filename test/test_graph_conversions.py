"""Reading the sensor messages straight from their serialised form (nodes/sensor_cdr.py) gives
the very values the message rclpy builds from the same bytes carries (antigen_node reads every
sensor topic so, the launcher's monitor /odom), in either byte order; a short buffer is a
ValueError."""

from __future__ import annotations

import array
import math
import random
import struct
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import LaserScan, Range
from std_msgs.msg import Bool

from idiotypic_interfaces.msg import Blob, BlobArray
from idiotypic_robot.nodes.conversions import blob_from_msg
from idiotypic_robot.nodes.sensor_cdr import (
    blobs_reading,
    bool_value,
    odom_pose,
    range_reading,
    scan_reading,
)
from idiotypic_robot.topics.clock import to_ns
from idiotypic_robot.topics.quaternion import set_yaw, yaw_of


def _stamp(msg: Any, rng: random.Random, frame: str) -> None:
    msg.header.frame_id = frame  # every alignment of what follows the header
    msg.header.stamp.sec, msg.header.stamp.nanosec = rng.randrange(2**31), rng.randrange(10**9)


def _f32(rng: random.Random, lo: float, hi: float) -> float:
    return struct.unpack("<f", struct.pack("<f", rng.uniform(lo, hi)))[0]


def test_odom_pose_reads_what_the_message_holds() -> None:
    rng = random.Random(7)
    for i in range(200):
        msg = Odometry()
        _stamp(msg, rng, "o" * (i % 11))
        msg.child_frame_id = "b" * (i // 11 % 13)
        p = msg.pose.pose
        p.position.x, p.position.y, p.position.z = (rng.uniform(-1e3, 1e3) for _ in range(3))
        if i % 2:
            set_yaw(p.orientation, rng.uniform(-math.pi, math.pi))
        else:  # any quaternion: the same formula on the same doubles
            p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = (
                rng.uniform(-1, 1) for _ in range(4))
        msg.twist.twist.linear.x = rng.uniform(-1, 1)
        data = serialize_message(msg)
        back = deserialize_message(data, Odometry)
        got = odom_pose(data)
        assert got.stamp_ns == to_ns(back.header.stamp)
        assert (got.x, got.y) == (back.pose.pose.position.x, back.pose.pose.position.y)
        assert got.yaw == yaw_of(back.pose.pose.orientation)


def test_scan_reading_reads_what_the_message_holds() -> None:
    rng = random.Random(8)
    for i in range(60):
        msg = LaserScan()
        _stamp(msg, rng, "laser"[: i % 6])
        msg.angle_min, msg.range_min, msg.range_max = -1.5, 0.0, _f32(rng, 1, 30)
        values = [rng.choice([math.inf, math.nan, _f32(rng, 0, 30)]) for _ in range(i * 7)]
        msg.ranges = array.array("f", values)
        msg.intensities = array.array("f", values[: i % 3])
        data = serialize_message(msg)
        back = deserialize_message(data, LaserScan)
        got = scan_reading(data)
        assert got.stamp_ns == to_ns(back.header.stamp) and got.range_max == back.range_max
        assert got.ranges.dtype == np.float32
        assert got.ranges.tobytes() == np.frombuffer(back.ranges, dtype=np.float32).tobytes()


def test_range_reading_reads_what_the_message_holds() -> None:
    rng = random.Random(9)
    for i in range(40):
        msg = Range(radiation_type=Range.ULTRASOUND, field_of_view=0.26, min_range=0.1)
        _stamp(msg, rng, "sonar_" * (i % 4) + str(i))
        msg.max_range, msg.range = _f32(rng, 1, 5), rng.choice([math.inf, _f32(rng, 0, 5)])
        data = serialize_message(msg)
        back = deserialize_message(data, Range)
        got = range_reading(data)
        assert (got.stamp_ns, got.range, got.max_range) == (
            to_ns(back.header.stamp), back.range, back.max_range)


def test_blobs_reading_reads_what_the_message_holds() -> None:
    rng = random.Random(10)
    for i in range(40):
        msg = BlobArray(image_width=80, image_height=rng.randrange(1, 100))
        _stamp(msg, rng, "camera"[: i % 7])
        msg.blobs = [Blob(color=rng.randrange(2**24), area=rng.randrange(4800),
                          x=_f32(rng, 0, 80), y=_f32(rng, 0, 60), left=rng.randrange(80),
                          right=rng.randrange(80), top=rng.randrange(60),
                          bottom=rng.randrange(60), range=_f32(rng, 0, 10))
                     for _ in range(i % 5)]
        data = serialize_message(msg)
        back = deserialize_message(data, BlobArray)
        got = blobs_reading(data)
        assert (got.stamp_ns, got.image_width, got.image_height) == (
            to_ns(back.header.stamp), back.image_width, back.image_height)
        assert got.blobs == tuple(blob_from_msg(b) for b in back.blobs)


def test_bool_value_reads_what_the_message_holds() -> None:
    for value in (True, False):
        assert bool_value(serialize_message(Bool(data=value))) is value


def _big_endian(data: bytes, layout: str, at: int = 4) -> bytes:
    """The little-endian `data` as big-endian CDR: `layout`'s fields swapped from byte `at`
    (the rest copied)."""
    fields = struct.unpack_from("<" + layout, data, at)
    size = struct.calcsize("<" + layout)
    return b"\x00\x00" + data[2:at] + struct.pack(">" + layout, *fields) + data[at + size:]


def test_big_endian_messages_read_the_same() -> None:
    scan = LaserScan(range_max=8.0, ranges=array.array("f", [1.5, 2.25, math.inf]))
    scan.header.stamp.sec, scan.header.stamp.nanosec = 12, 500
    le = serialize_message(scan)  # stamp, "" (length 1, NUL, padding), 7 f, count, 3 f, count
    be = _big_endian(le, "iII4x7fI3fI")
    got, want = scan_reading(be), scan_reading(le)
    assert (got.stamp_ns, got.range_max) == (want.stamp_ns, want.range_max)
    assert got.ranges.tolist() == want.ranges.tolist() and got.ranges.dtype == np.float32
    sonar = Range(max_range=5.0, range=1.25)
    le = serialize_message(sonar)
    assert range_reading(_big_endian(le, "iIIxB2x5f")) == range_reading(le)


@pytest.mark.parametrize(("reader", "message", "cuts"), [
    # cut in the header, in the first field read after it, in the values read last
    (scan_reading, LaserScan(ranges=array.array("f", [1.0] * 10)), (0, 3, 15, 20, 60)),
    (range_reading, Range(), (0, 3, 15, 20, 34)),
    (blobs_reading, BlobArray(blobs=[Blob(), Blob()]), (0, 3, 15, 20, 50)),
    (odom_pose, Odometry(), (0, 3, 15, 20, 60)),
    (bool_value, Bool(), (0, 3, 4)),
])
def test_a_cut_message_is_a_value_error(reader: Callable[[bytes], Any], message: Any,
                                        cuts: tuple[int, ...]) -> None:
    data = serialize_message(message)
    reader(data)
    for cut in cuts:
        with pytest.raises(ValueError, match="byte"):
            reader(data[:cut])
