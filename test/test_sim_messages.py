"""The sim's per-tick messages written as bytes (nodes/sim_messages.py) are what rclpy
serialises from the messages conversions.py fills with the same values: as long, and read
back to equal messages (rclpy leaves alignment padding unset, so the padding bytes of two
serialisations may differ), along a real run's frames and at random poses, velocities,
stamps and readings."""

from __future__ import annotations

import copy
import math
import random

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool

from idiotypic_robot.nodes.conversions import fill_odometry, fill_sensors, sensor_templates
from idiotypic_robot.nodes.sim_messages import (
    MARKER,
    OdometryWriter,
    RangeWriter,
    ScanWriter,
    bool_bytes,
    clock_bytes,
    field_offset,
)
from idiotypic_robot.paths import world_path
from idiotypic_robot.sim import SimParams, Simulator, load_world
from idiotypic_robot.topics.clock import NS, set_stamp
from idiotypic_robot.topics.names import N_REAR_SONARS, SONAR_FRAME


def same(data: bytes, msg: object) -> bool:
    """`data` holds what `msg` holds, in as many bytes as rclpy writes for it."""
    reference = serialize_message(msg)
    return len(data) == len(reference) and \
        deserialize_message(data, type(msg)) == deserialize_message(reference, type(msg))


def templates(sp: SimParams) -> tuple:
    return sensor_templates(sp, [SONAR_FRAME.format(i) for i in range(N_REAR_SONARS)])


def test_every_writer_gives_rclpys_bytes_along_a_run() -> None:
    sp = SimParams.from_yaml()
    scan, sonars, blobs, odom = templates(sp)
    w_scan, w_odom = ScanWriter(scan, sp.laser_beams), OdometryWriter(odom)
    w_sonar = [RangeWriter(m) for m in sonars]
    sim = Simulator(load_world(world_path("maze.yaml")), sp, seed=3)
    rng = random.Random(3)
    for k in range(300):
        frame = sim.sense()
        ns = 10 * NS + k * NS // 10
        fill_sensors(scan, sonars, blobs, frame, ns)
        assert same(w_scan(frame.ranges, ns), scan)
        for write, msg, value in zip(w_sonar, sonars, frame.rear.tolist(), strict=True):
            assert same(write(value, ns), msg)
        fill_odometry(odom, sim.pose, sim.velocity, ns)
        assert same(w_odom(sim.pose, sim.velocity, ns), odom)
        sim.step(rng.uniform(-0.2, 0.5), rng.uniform(-1.0, 1.0))


def test_odometry_and_clock_at_random_values() -> None:
    _scan, sonars, _blobs, odom = templates(SimParams.from_yaml())
    write = OdometryWriter(odom)
    rng = random.Random(11)
    clock = Clock()
    for _ in range(500):
        ns = rng.randrange(2**31 * NS)
        pose = (rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-4 * math.pi, 4 * math.pi))
        velocity = (rng.uniform(-2, 2), rng.uniform(-5, 5))
        fill_odometry(odom, pose, velocity, ns)
        assert same(write(pose, velocity, ns), odom)
        set_stamp(clock.clock, ns)
        assert clock_bytes(ns) == serialize_message(clock)  # no padding in a Clock
    sonar = RangeWriter(sonars[0])
    for _ in range(200):
        value, ns = rng.uniform(0.0, 10.0), rng.randrange(2**31 * NS)
        set_stamp(sonars[0].header.stamp, ns)
        sonars[0].range = value  # float32: rounded as struct rounds it
        assert same(sonar(value, ns), sonars[0])
    assert bool_bytes(Bool) == (serialize_message(Bool(data=False)),
                                serialize_message(Bool(data=True)))


def test_a_scan_of_the_wrong_length_is_refused() -> None:
    sp = SimParams.from_yaml()
    write = ScanWriter(templates(sp)[0], sp.laser_beams)
    with pytest.raises(ValueError, match="ranges"):
        write(np.zeros(sp.laser_beams + 1, dtype=np.float32), 0)


def test_a_field_is_found_only_where_it_alone_lies() -> None:
    _scan, _sonars, _blobs, odom = templates(SimParams.from_yaml())

    def set_x(m: object, v: float) -> None:
        m.pose.pose.position.x = v  # type: ignore[attr-defined]

    at = field_offset(odom, set_x)
    probe = copy.deepcopy(odom)
    probe.pose.pose.position.x = MARKER
    assert serialize_message(probe)[at:at + 8] == np.float64(MARKER).tobytes()
    both = copy.deepcopy(odom)
    both.pose.pose.position.y = MARKER  # the marker already in the template: ambiguous

    with pytest.raises(ValueError, match="no single place"):
        field_offset(both, set_x)
