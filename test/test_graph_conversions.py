"""Reading /odom straight from its serialised form (nodes/conversions.odom_pose) gives the very
values the message rclpy builds from the same bytes carries (the launcher's monitor and
antigen_node read /odom so, every tick)."""

from __future__ import annotations

import math
import random

from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message

from idiotypic_robot.nodes.conversions import odom_pose
from idiotypic_robot.topics.clock import to_ns
from idiotypic_robot.topics.quaternion import set_yaw, yaw_of


def test_odom_pose_reads_what_the_message_holds() -> None:
    rng = random.Random(7)
    for i in range(200):
        msg = Odometry()
        # every alignment of the pose after the two strings
        msg.header.frame_id = "o" * (i % 11)
        msg.child_frame_id = "b" * (i // 11 % 13)
        msg.header.stamp.sec, msg.header.stamp.nanosec = rng.randrange(2**31), rng.randrange(10**9)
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
