"""The recorder's topic tap: every topic a node sees into a BagWriter (what recorder_node and
foxglove_node share; plain rclpy calls on the node it is given, no node of its own).

Like `ros2 bag record -a`: topics are discovered periodically, each is subscribed as raw CDR
with QoS adapted to its publishers (reliable / transient local only when all offer it). Each
message's log time is (`log_time`) its receive time on the node clock (sim time when
use_sim_time), or the time it was published: with use_sim_time the simulated time then in
force (bag.publication_time: the last /clock published before it), else its DDS source
timestamp. No node of the graph publishes /tf, so /tf (odom -> base_link, from /odom) and
/tf_static (the sensor frames) are written by the tap itself.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from idiotypic_robot.bag import qos as qosmod
from idiotypic_robot.bag.publication_time import PublicationClock
from idiotypic_robot.bag.tf import (
    TF_STATIC_TOPIC,
    TF_TOPIC,
    TF_TYPE,
    encode_tf,
    static_transforms,
    transform_from_odom_cdr,
)
from idiotypic_robot.bag.writer import BagWriter
from idiotypic_robot.errors import InputError
from idiotypic_robot.params.table import LOG_TIMES
from idiotypic_robot.topics.clock import cdr_stamp_ns

QUIET_S = 0.1  # wall s with no new message after which the shutdown drain stops
# The same once the sim's final /run/status is in and every message it counts with it: only
# what other nodes sent at the very end (their last states, commands, log lines) can be left.
COMPLETE_QUIET_S = 0.01
# Wall s a waiting tap lets pass once a message is there, so that one round takes many (nothing
# waits on the tap: a lockstep sim paces itself on its progress, seconds ahead).
GATHER_S = 0.005
DRAIN_BATCH = 256  # messages a reader's callback takes at most in one go (others get a turn)
CLOCK_TOPIC = "/clock"
ODOM_TYPE = "nav_msgs/msg/Odometry"
LOG_RECEIVE, LOG_PUBLICATION = LOG_TIMES  # recorder.yaml `log_time`


@dataclass
class RecorderOptions:
    """What to record and how (the node's parameters, usable without ROS parameters)."""

    all_topics: bool = True
    topics: list[str] = field(default_factory=list)
    exclude: list[str] = field(default_factory=lambda: ["/parameter_events"])
    include_hidden: bool = False
    qos_depth: int = 1000
    tf_from_odom: bool = True
    odom_topic: str = "/odom"
    base_frame: str = "base_link"
    static_frames: dict[str, list[float]] = field(default_factory=dict)  # child: [x, y, z, yaw]
    action: str = "recording"  # the verb of the log lines ("forwarding" for foxglove_node)
    log_time: str = LOG_RECEIVE  # or LOG_PUBLICATION (see the module docstring)
    hold_limit: float = 0.5  # wall s a message may wait for its /clock (publication, sim time)
    progress_period: float = 0.0  # simulated s between progress reports (`on_progress`); 0 = off


def sensor_frames(sim_params: dict[str, Any], laser_frame: str, camera_frame: str,
                  sonar_prefix: str, laser_z: float, sonar_z: float) -> dict[str, list[float]]:
    """base_link -> sensor poses [x, y, z, yaw] from the simulator's parameters."""
    try:
        frames = {laser_frame: [float(sim_params.get("laser_x", 0.0)), 0.0, laser_z, 0.0]}
        xs, ys = sim_params["sonar_x"], sim_params["sonar_y"]
        headings = sim_params["sonar_heading_deg"]
        if not len(xs) == len(ys) == len(headings):
            raise InputError("sim params: sonar_x, sonar_y, sonar_heading_deg differ in length")
        for i, (x, y, h) in enumerate(zip(xs, ys, headings, strict=True)):
            frames[f"{sonar_prefix}{i}"] = [float(x), float(y), sonar_z, math.radians(float(h))]
        frames[camera_frame] = [float(sim_params["camera_x"]), 0.0,
                                float(sim_params["camera_z"]), 0.0]
    except KeyError as exc:
        raise InputError(f"sim params: missing key {exc.args[0]!r} for the sensor frames") \
            from None
    return frames


def load_sim_params(path: str) -> dict[str, Any]:
    """The simulator values of a params file (default config/params/sim.yaml), checked."""
    from idiotypic_robot.params import table

    return table.SIM.load(path or None)


class Recorder:
    """Records topics seen by `node` into `writer`; usable in-process on any rclpy node.

    Call `discover()` periodically (the node does it on a wall timer), `tick()` at least once
    per flush period, and `close()` at the end.
    """

    def __init__(self, node: Any, writer: BagWriter, options: RecorderOptions) -> None:
        self.node = node
        self.writer = writer
        self.options = options
        self.subscriptions: dict[str, Any] = {}
        self._readers: dict[str, tuple[Any, type, bool]] = {}  # topic: subscription, type, odom
        self.received: dict[str, int] = {}
        self.total_received = 0
        self.last: dict[str, bytes] = {}  # each topic's latest message (serialised)
        self._wait_set: tuple[int, Any] | None = None  # (readers in it, rclpy WaitSet)
        self._skipped: set[str] = set()
        self._clock = node.get_clock()
        self._sim_time = bool(node.get_parameter("use_sim_time").value) \
            if node.has_parameter("use_sim_time") else False
        self._pending: list[tuple[str, bytes, int]] = []  # received before the first /clock
        self._static_written = False
        self._excluded = set(options.exclude)
        # Lockstep flow control: called with the /clock time (ns) taken so far, once per
        # progress_period of it (the node publishes it for a sim that paces itself on it).
        self.on_progress: Callable[[int], None] | None = None
        self._progress_ns = -math.inf
        self._by_publication = options.log_time == LOG_PUBLICATION
        # Simulated publication times need the /clock messages themselves.
        self._publication = PublicationClock(options.hold_limit) \
            if self._by_publication and self._sim_time and self.wanted(CLOCK_TOPIC) else None
        if options.tf_from_odom:
            self._excluded |= {TF_TOPIC, TF_STATIC_TOPIC}
            tf_offer = [qosmod.default_profile(100)]
            static_offer = [qosmod.default_profile(1, durability="transient_local")]
            writer.add_topic(TF_TOPIC, TF_TYPE, tf_offer)
            writer.add_topic(TF_STATIC_TOPIC, TF_TYPE, static_offer)

    # -- discovery ----------------------------------------------------------------------------
    def wanted(self, topic: str) -> bool:
        if topic in self._excluded:
            return False
        if topic in self.options.topics:
            return True
        if not self.options.all_topics:
            return False
        if not self.options.include_hidden:
            from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden

            if topic_or_service_is_hidden(topic):
                return False
        return True

    def discover(self) -> int:
        """Subscribe to new matching topics that have a publisher; returns how many."""
        added = 0
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.subscriptions or topic in self._skipped or not self.wanted(topic):
                continue
            if len(types) != 1:
                self._skip(topic, f"has several types {types}")
                continue
            offers = self.node.get_publishers_info_by_topic(topic)
            offers = [o for o in offers if o.node_name != self.node.get_name()
                      or o.node_namespace != self.node.get_namespace()]
            if not offers:
                continue  # wait for a publisher, so the QoS can match its offer
            if self._subscribe(topic, types[0], offers):
                added += 1
        return added

    def _skip(self, topic: str, why: str) -> None:
        self._skipped.add(topic)
        self.node.get_logger().warning(f"not {self.options.action} {topic}: {why}")

    def _subscribe(self, topic: str, type_name: str, offers: Sequence[Any]) -> bool:
        from idiotypic_robot.bag.msgdefs import resolve_message_type

        try:
            msg_type = resolve_message_type(type_name)
        except InputError as exc:
            self._skip(topic, str(exc))
            return False
        profiles = [qosmod.profile_from_rclpy(o.qos_profile) for o in offers]
        type_hash = str(offers[0].topic_type_hash) if offers else ""
        request = qosmod.request_for_offers(profiles, self.options.qos_depth)
        self.writer.add_topic(topic, type_name, profiles, type_hash)
        self.received[topic] = 0
        is_odom = self.options.tf_from_odom and topic == self.options.odom_topic
        if is_odom and type_name != ODOM_TYPE:
            self.node.get_logger().warning(f"no /tf from {topic}: it is {type_name}, not "
                                           f"{ODOM_TYPE}")
            is_odom = False

        def callback(data: bytes, info: dict[str, Any]) -> None:
            self.on_message(topic, data, info.get("source_timestamp", 0), is_odom)
            self.drain()

        self.subscriptions[topic] = self.node.create_subscription(
            msg_type, topic, callback, qosmod.to_rclpy(request), raw=True)
        self._readers[topic] = (self.subscriptions[topic], msg_type, is_odom)
        self.node.get_logger().info(
            f"{self.options.action} {topic} [{type_name}] ({qosmod.short(request)})")
        return True

    # -- data ---------------------------------------------------------------------------------
    def wait(self, timeout: float) -> int:
        """Wait at most `timeout` wall s for a message on any reader; once one is there, let
        GATHER_S pass and take what every reader holds (drain). Returns how many were taken.
        One wait set over the readers alone: the Python executor rebuilds one at every call
        over each entity of the node and its QoS event handlers, which cost most of a
        recorder's CPU (rclpy's EventsExecutor, cheaper, gives a callback no message info, so
        no source timestamp)."""
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        readers = [sub for sub, _type, _odom in self._readers.values()]
        if not readers:  # nothing to wait on yet (rcl refuses an empty wait set)
            time.sleep(max(0.0, timeout))
            return 0
        if self._wait_set is None or self._wait_set[0] != len(readers):
            self._wait_set = (len(readers), _rclpy.WaitSet(
                len(readers), 0, 0, 0, 0, 0, self.node.context.handle))
        wait_set = self._wait_set[1]
        wait_set.clear_entities()
        for sub in readers:  # none is destroyed before close(), in this thread
            wait_set.add_subscription(sub.handle)
        wait_set.wait(int(max(0.0, timeout) * 1e9))
        if not wait_set.get_ready_entities("subscription"):
            return 0
        time.sleep(GATHER_S)
        before = self.total_received
        self.drain()
        return self.total_received - before

    def drain(self) -> None:
        """Take what every reader holds now (up to DRAIN_BATCH messages each): one executor
        round for all that arrived since the last, instead of one per message (rclpy's Python
        executor costs about 0.3 ms a message, six times what recording one does)."""
        for topic, (sub, msg_type, is_odom) in list(self._readers.items()):
            for _ in range(DRAIN_BATCH):
                try:
                    with sub.handle:
                        taken = sub.handle.take_message(msg_type, True)
                except Exception:  # destroyed meanwhile (the node is closing)
                    break
                if taken is None:
                    break
                self.on_message(topic, taken[0], taken[1].get("source_timestamp", 0), is_odom)

    def on_message(self, topic: str, data: bytes, source_ns: int, is_odom: bool = False) -> None:
        self.received[topic] += 1
        self.total_received += 1
        self.last[topic] = data
        clock = cdr_stamp_ns(data) if topic == CLOCK_TOPIC else None
        if clock is not None and self.on_progress is not None \
                and clock - self._progress_ns >= self.options.progress_period * 1e9:
            self._progress_ns = clock
            self.on_progress(clock)
        if self._publication is not None:
            source = source_ns or time.time_ns()
            if clock is not None:
                self._publication.on_clock(source, clock)
            self._publication.hold((topic, data, source_ns, is_odom), source, time.monotonic())
            self._release()
            return
        if self._by_publication and not self._sim_time and source_ns:
            self._write(topic, data, source_ns, source_ns, is_odom)
            return
        now = self._clock.now().nanoseconds
        if self._sim_time and now == 0:
            # No /clock yet: keep the message and stamp it with the first clock time we get.
            self._pending.append((topic, data, source_ns))
            return
        if self._pending:
            pending, self._pending = self._pending, []
            for p_topic, p_data, p_source in pending:
                self._write(p_topic, p_data, now, p_source, p_topic == self.options.odom_topic)
        self._write(topic, data, now, source_ns, is_odom)

    def _write(self, topic: str, data: bytes, now: int, source_ns: int, is_odom: bool) -> None:
        if self.options.tf_from_odom and not self._static_written:
            self._static_written = True
            frames = static_transforms(self.options.static_frames, self.options.base_frame, now)
            self.writer.write(TF_STATIC_TOPIC, encode_tf(frames), now)
        self.writer.write(topic, data, now, source_ns or now)
        if is_odom:
            self._write_tf(data, now)

    def _write_tf(self, data: bytes, now: int) -> None:
        try:
            transform = transform_from_odom_cdr(data)
        except ValueError as exc:  # a malformed odom must not stop the recording
            self.node.get_logger().warning(f"cannot derive /tf from odometry: {exc}")
            return
        self.writer.write(TF_TOPIC, encode_tf([transform]), now)

    def _release(self) -> None:
        """Write the held messages whose simulated publication time is known."""
        assert self._publication is not None
        for (topic, data, source, is_odom), log_ns in self._publication.ready(time.monotonic()):
            self._write(topic, data, log_ns, source, is_odom)

    def tick(self) -> None:
        if self._publication is not None:
            self._release()
        self.writer.tick()

    def close(self) -> None:
        """Write anything held back (stamped 0 if no clock ever came) and finalise the file."""
        if self._pending:
            pending, self._pending = self._pending, []
            for topic, data, source in pending:
                self._write(topic, data, 0, source, topic == self.options.odom_topic)
        if self._publication is not None:
            for (topic, data, source, is_odom), log_ns in self._publication.drain():
                self._write(topic, data, log_ns or 0, source, is_odom)
        self._readers.clear()
        for sub in self.subscriptions.values():
            self.node.destroy_subscription(sub)
        self.subscriptions.clear()
        self.writer.close()



def parse_run_metadata(text: str) -> dict[str, str]:
    """The `run_metadata` parameter: a JSON object, values kept as strings."""
    import json

    if not text:
        return {}
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"parameter 'run_metadata': not JSON ({exc.msg})") from None
    if not isinstance(data, dict):
        raise InputError("parameter 'run_metadata': must be a JSON object")
    return {str(k): v if isinstance(v, str) else json.dumps(v) for k, v in data.items()}

