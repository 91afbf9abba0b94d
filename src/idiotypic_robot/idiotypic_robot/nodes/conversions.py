"""Every conversion between ROS messages and the core's plain types, in one place.

They carry values exactly: the simulator emits float32-representable ranges and blob fields,
and the sensor summary travels as float64, so the arbiter decides on the very numbers the
headless loop uses. Used by the nodes (sim, antigen, arbiter); stamps and yaw are topics.clock
and topics.quaternion.
"""

from __future__ import annotations

import array
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import Point
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan, Range
from visualization_msgs.msg import Marker

from idiotypic_interfaces.msg import Blob as BlobMsg
from idiotypic_interfaces.msg import BlobArray
from idiotypic_robot.core.network import Selection
from idiotypic_robot.core.sensing import Blob, SensorFrame, SensorSummary
from idiotypic_robot.nodes.sensor_cdr import BlobsReading, RangeReading, ScanReading
from idiotypic_robot.topics.clock import set_stamp, to_ns
from idiotypic_robot.topics.quaternion import set_yaw

# ---- blobs, antigens, sensor summaries --------------------------------------------------------


def blob_to_msg(blob: Blob, msg_type: type = BlobMsg) -> Any:
    """A core Blob as an idiotypic_interfaces/Blob."""
    return msg_type(color=int(blob.color), area=int(blob.area), x=float(blob.x),
                    y=float(blob.y), left=int(blob.left), right=int(blob.right),
                    top=int(blob.top), bottom=int(blob.bottom), range=float(blob.range))


def blob_from_msg(msg: Any) -> Blob:
    """An idiotypic_interfaces/Blob as a core Blob."""
    return Blob(color=msg.color, area=msg.area, x=msg.x, y=msg.y, left=msg.left,
                right=msg.right, top=msg.top, bottom=msg.bottom, range=msg.range)


def fill_antigens(msg: Any, summary: SensorSummary, flags: np.ndarray, dominant: int) -> None:
    """Write the classification and the summary into an Antigens message."""
    msg.presenting = [bool(f) for f in flags]
    msg.dominant = int(dominant)
    msg.min_range = float(summary.min_range)
    msg.min_sector = int(summary.min_sector)
    msg.max_sector = int(summary.max_sector)
    msg.average = float(summary.average)
    msg.rear_mean = float(summary.rear_mean)
    msg.stalled = bool(summary.stalled)
    msg.marker_visible = summary.marker is not None
    msg.marker = blob_to_msg(summary.marker, BlobMsg) if summary.marker else BlobMsg()
    msg.image_width = int(summary.image_width)
    msg.image_height = int(summary.image_height)
    msg.x, msg.y, msg.yaw = (float(v) for v in summary.pose)


def summary_from_antigens(msg: Any) -> tuple[SensorSummary, np.ndarray, int]:
    """The summary, presenting flags and dominant an Antigens message carries."""
    summary = SensorSummary(
        min_range=msg.min_range,
        min_sector=msg.min_sector,
        max_sector=msg.max_sector,
        average=msg.average,
        rear_mean=msg.rear_mean,
        stalled=msg.stalled,
        marker=blob_from_msg(msg.marker) if msg.marker_visible else None,
        image_width=msg.image_width,
        image_height=msg.image_height,
        pose=(msg.x, msg.y, msg.yaw),
        time_ns=to_ns(msg.header.stamp),
    )
    return summary, np.array(msg.presenting, dtype=bool), int(msg.dominant)


def sensor_frame(scan: ScanReading, sonar: Sequence[RangeReading], blobs: BlobsReading,
                 pose: tuple[float, float, float], stalled: bool) -> SensorFrame:
    """The SensorFrame the messages of one tick describe, as sensor_cdr reads them (LaserScan,
    rear Ranges, BlobArray, the Odometry's pose (x, y, yaw; `odom_pose`), and the /stall
    flag)."""
    ranges = scan.ranges if scan.ranges.size else np.full(1, scan.range_max, dtype=np.float32)
    return SensorFrame(
        ranges=ranges,  # an empty scan sees nothing
        range_max=float(scan.range_max),
        rear=np.array([s.range for s in sonar], dtype=np.float32),
        stalled=stalled,
        blobs=blobs.blobs,
        image_width=blobs.image_width,
        image_height=blobs.image_height,
        pose=pose,
        sonar_max=float(max(s.max_range for s in sonar)),
        time_ns=scan.stamp_ns,
    )


def fill_odometry(o: Any, pose: tuple[float, float, float], velocity: tuple[float, float],
                  ns: int) -> None:
    """A nav_msgs/Odometry (in place): stamp, pose (x, y, yaw) and velocity (v, w)."""
    set_stamp(o.header.stamp, ns)
    o.pose.pose.position.x, o.pose.pose.position.y = pose[0], pose[1]
    set_yaw(o.pose.pose.orientation, pose[2])
    o.twist.twist.linear.x, o.twist.twist.angular.z = velocity


def fill_sensors(scan: Any, sonars: Sequence[Any], blobs: Any, frame: Any, ns: int) -> None:
    """The sim's LaserScan, rear sonar Ranges and BlobArray (in place) from a sensor frame
    (sim.Simulator.sense()), all stamped `ns`."""
    set_stamp(scan.header.stamp, ns)
    ranges = array.array("f")
    ranges.frombytes(frame.ranges.tobytes())  # already float32: exact
    scan.ranges = ranges
    for msg, value in zip(sonars, frame.rear.tolist(), strict=True):
        set_stamp(msg.header.stamp, ns)
        msg.range = value
    fill_blobs(blobs, frame, ns)


def fill_blobs(blobs: Any, frame: Any, ns: int) -> None:
    """The sim's BlobArray (in place) from a sensor frame, stamped `ns`."""
    set_stamp(blobs.header.stamp, ns)
    blobs.blobs = [blob_to_msg(b) for b in frame.blobs]


def fill_run_status(s: Any, sim: Any, ns: int, stalls: int, error: str,
                    counts: dict[str, int] | None) -> None:
    """An idiotypic_interfaces/RunStatus (in place) from the simulator's state; `counts`, the
    messages published per topic, only in the final status (None before)."""
    set_stamp(s.header.stamp, ns)
    s.finished = bool(sim.finished)
    s.timed_out = counts is not None and not sim.finished and not error
    s.error = error
    if counts is not None:
        s.published_topics = sorted(counts)
        s.published_counts = [counts[t] for t in s.published_topics]
    s.time = float(sim.time)
    s.stalls = stalls
    s.room = sim.room
    s.doorways_passed = int(sim.doorways_passed)


def run_ended(s: Any) -> bool:
    """Whether a RunStatus is the final one: finished, timed out or ended by an error (the
    one that carries the published counts, fill_run_status)."""
    return bool(s.finished or s.timed_out or s.error)


def published_counts(s: Any) -> dict[str, int]:
    """The messages the sim published per topic, from its final RunStatus ({} before it)."""
    return dict(zip(s.published_topics, (int(n) for n in s.published_counts), strict=True))


# ---- arbiter state ------------------------------------------------------------------------------


def fill_arbiter_state(s: Any, selection: Selection | None, concentrations: np.ndarray,
                       paratope: np.ndarray, reward: float,
                       idiotope: np.ndarray | None = None) -> None:
    """Write a selection (if any), the network state and a reward into an ArbiterState."""
    if selection is not None:
        s.dominant, s.stage1_winner, s.winner = (
            selection.dominant, selection.stage1_winner, selection.winner)
        s.t1, s.t2, s.t3, s.tg = (np.asarray(a, dtype=float) for a in (
            selection.t1, selection.t2, selection.t3, selection.tg))
        s.activations = np.asarray(selection.activation, dtype=float)
    s.concentrations = np.asarray(concentrations, dtype=float)
    s.paratope = np.asarray(paratope, dtype=float).ravel()
    if idiotope is not None:
        s.idiotope = np.asarray(idiotope, dtype=float).ravel()
    s.reward = reward
    s.penalised = bool(reward < 0)


# ---- the world as markers -----------------------------------------------------------------------


def world_markers(world: Any, stamp: Any) -> list[Any]:
    """visualization_msgs Markers of a world in frame odom: walls and boxes (one line list),
    cylinders, doorway gaps (one line list), markers (cubes; the last is the goal)."""
    from idiotypic_robot.sim.world import model as wmod

    markers = []

    def base(ns: str, mid: int, kind: int, rgba: tuple[float, float, float, float]) -> Any:
        m = Marker()
        m.header.frame_id = "odom"
        m.header.stamp = stamp
        m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
        m.pose.orientation.w = 1.0
        m.color.r, m.color.g, m.color.b, m.color.a = rgba
        return m

    solid = base("solid", 0, Marker.LINE_LIST, (0.8, 0.8, 0.8, 1.0))
    solid.scale.x = 0.02
    for poly in wmod.static_polygons(world):
        for a, b in zip(poly, (*poly[1:], poly[0]), strict=True):
            solid.points += [Point(x=float(a[0]), y=float(a[1])),
                             Point(x=float(b[0]), y=float(b[1]))]
    markers.append(solid)
    for i, cyl in enumerate(world.cylinders):
        m = base("cylinders", i, Marker.CYLINDER, (0.6, 0.6, 0.6, 1.0))
        m.pose.position.x, m.pose.position.y = (float(v) for v in cyl.center)
        m.pose.position.z = 0.25
        m.scale.x = m.scale.y = 2.0 * cyl.radius
        m.scale.z = 0.5
        markers.append(m)
    doors = base("doorways", 0, Marker.LINE_LIST, (1.0, 0.5, 0.0, 1.0))
    doors.scale.x = 0.03
    for g in wmod.doorway_geometry(world):
        a, b = g.gap
        doors.points += [Point(x=float(a[0]), y=float(a[1])),
                         Point(x=float(b[0]), y=float(b[1]))]
    markers.append(doors)
    coloured = [*(d.marker for d in world.doorways), world.goal.marker]
    for i, mk in enumerate(coloured):
        c = mk.color_value
        ns = "goal" if i == len(coloured) - 1 else "markers"
        m = base(ns, i, Marker.CUBE,
                 (((c >> 16) & 255) / 255, ((c >> 8) & 255) / 255, (c & 255) / 255, 1.0))
        m.pose.position.x, m.pose.position.y = (float(v) for v in mk.position)
        m.pose.position.z = float(mk.height)
        set_yaw(m.pose.orientation, math.radians(mk.facing_deg))
        m.scale.x, m.scale.y, m.scale.z = 0.01, float(mk.size), float(mk.size)
        markers.append(m)
    return markers


def sensor_templates(sp: Any, sonar_frames: Sequence[str]) -> tuple[Any, list[Any], Any, Any]:
    """The sim's reused sensor messages (LaserScan, one Range per rear sonar, BlobArray,
    Odometry) with every field that never changes filled from the simulator params `sp`."""
    scan = LaserScan()
    scan.header.frame_id = "laser"
    half = math.radians(sp.laser_fov_deg) / 2.0
    scan.angle_min, scan.angle_max = -half, half
    scan.angle_increment = 2 * half / (sp.laser_beams - 1) if sp.laser_beams > 1 else 0.0
    scan.scan_time = sp.control_dt
    scan.range_min, scan.range_max = sp.laser_range_min, sp.laser_range_max
    sonars = []
    for frame in sonar_frames:
        r = Range()
        r.header.frame_id = frame
        r.radiation_type = Range.ULTRASOUND
        r.field_of_view = math.radians(sp.sonar_cone_deg)
        r.min_range, r.max_range = 0.0, sp.sonar_range_max
        sonars.append(r)
    blobs = BlobArray()
    blobs.header.frame_id = "camera"
    blobs.image_width, blobs.image_height = sp.camera_width, sp.camera_height_px
    odom = Odometry()
    odom.header.frame_id, odom.child_frame_id = "odom", "base_link"
    return scan, sonars, blobs, odom
