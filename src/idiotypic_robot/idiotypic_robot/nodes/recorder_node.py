"""recorder_node: every topic of the graph into a rosbag2-style MCAP file (see bag/writer.py).

Like `ros2 bag record -a`: topics are discovered periodically, each is subscribed as raw CDR
with QoS adapted to its publishers (reliable / transient local only when all offer it). Each
message's log time is (`log_time`) its receive time on the node clock (sim time when
use_sim_time), or the time it was published: with use_sim_time the simulated time then in
force (bag.publication_time: the last /clock published before it), else its DDS source
timestamp. No node of the graph publishes /tf, so /tf (odom -> base_link, from /odom) and
/tf_static (the sensor frames) are written by the recorder itself.

Start gate (for `idiotypic launch --record`): with `ready_output` set, the recorder publishes
a latched Bool true there once every topic in `wait_topics` is subscribed and matched with a
publisher (and, if `ready_input` is set, that topic said true), so a sim that waits for
`ready_output` before tick 0 loses no message to the recording.

Failure modes handled: an unwritable path or a nearly full disk stops the node at start with
one line; SIGINT and SIGTERM alike drain the subscription queues and finalise the file (a
second signal meanwhile cuts the drain short, not the finalising); a SIGKILL loses at most
`flush_period` of data (chunks are flushed on a wall-time timer).
"""

from __future__ import annotations

import math
import signal
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from datetime import datetime
from pathlib import Path
from typing import Any

from idiotypic_robot.bag import qos as qosmod
from idiotypic_robot.bag.publication_time import PublicationClock, clock_ns
from idiotypic_robot.bag.tf import (
    TF_STATIC_TOPIC,
    TF_TOPIC,
    TF_TYPE,
    Transform,
    encode_tf,
    static_transforms,
    transform_from_odom,
)
from idiotypic_robot.bag.writer import BagWriter
from idiotypic_robot.errors import InputError
from idiotypic_robot.params.table import LOG_TIMES
from idiotypic_robot.paths import share_dir

NODE_NAME = "recorder_node"
QUIET_S = 0.1  # wall s with no new message after which the shutdown drain stops
CLOCK_TOPIC = "/clock"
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
        self.received: dict[str, int] = {}
        self._skipped: set[str] = set()
        self._clock = node.get_clock()
        self._sim_time = bool(node.get_parameter("use_sim_time").value) \
            if node.has_parameter("use_sim_time") else False
        self._pending: list[tuple[str, bytes, int]] = []  # received before the first /clock
        self._static_written = False
        self._odom_type: type | None = None
        self._deserialize: Callable[..., Any] | None = None
        self._excluded = set(options.exclude)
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
        if is_odom:
            self._odom_type = msg_type

        def callback(data: bytes, info: dict[str, Any]) -> None:
            self.on_message(topic, data, info.get("source_timestamp", 0), is_odom)

        self.subscriptions[topic] = self.node.create_subscription(
            msg_type, topic, callback, qosmod.to_rclpy(request), raw=True)
        self.node.get_logger().info(
            f"{self.options.action} {topic} [{type_name}] ({qosmod.short(request)})")
        return True

    # -- data ---------------------------------------------------------------------------------
    def on_message(self, topic: str, data: bytes, source_ns: int, is_odom: bool = False) -> None:
        self.received[topic] += 1
        if self._publication is not None:
            source = source_ns or time.time_ns()
            if topic == CLOCK_TOPIC:
                self._publication.on_clock(source, clock_ns(data))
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
        if is_odom and self._odom_type is not None:
            self._write_tf(data, now)

    def _write_tf(self, data: bytes, now: int) -> None:
        if self._deserialize is None:
            from rclpy.serialization import deserialize_message

            self._deserialize = deserialize_message
        try:
            odom = self._deserialize(data, self._odom_type)
            transform: Transform = transform_from_odom(odom)
        except Exception as exc:  # a malformed odom must not stop the recording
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

    @property
    def total_received(self) -> int:
        return sum(self.received.values())

    def close(self) -> None:
        """Write anything held back (stamped 0 if no clock ever came) and finalise the file."""
        if self._pending:
            pending, self._pending = self._pending, []
            for topic, data, source in pending:
                self._write(topic, data, 0, source, topic == self.options.odom_topic)
        if self._publication is not None:
            for (topic, data, source, is_odom), log_ns in self._publication.drain():
                self._write(topic, data, log_ns or 0, source, is_odom)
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


def default_output() -> Path:
    return share_dir() / "bags" / f"run-{datetime.now():%Y%m%d-%H%M%S}.mcap"


def param_specs() -> list[Any]:
    """Parameter specs of params.table with their defaults from config/params/recorder.yaml."""
    from idiotypic_robot.params import table

    # rclpy types an empty list default as a byte array; [""] keeps it a string array.
    return [replace(s, default=[""]) if s.type == "string[]" and not s.default else s
            for s in table.node_specs(table.RECORDER_NODE)]



def _make_node() -> Any:
    from rclpy.clock import Clock, ClockType

    from idiotypic_robot.nodes.common import ManagedNode

    class RecorderNode(ManagedNode):
        """The recorder as its own process; the file is checked before anything spins."""

        def __init__(self) -> None:
            super().__init__(NODE_NAME, param_specs())
            p = self.params
            output = Path(p["output"]) if p["output"] else default_output()
            frames = {}
            if p["tf_from_odom"]:
                frames = sensor_frames(load_sim_params(p["sim_params_file"]), p["laser_frame"],
                                       p["camera_frame"], p["sonar_frame_prefix"],
                                       p["laser_z"], p["sonar_z"])
            options = RecorderOptions(
                all_topics=p["all_topics"], topics=[t for t in p["topics"] if t],
                exclude=[t for t in p["exclude"] if t], include_hidden=p["include_hidden"],
                qos_depth=p["qos_depth"], tf_from_odom=p["tf_from_odom"],
                odom_topic=p["odom_topic"], base_frame=p["base_frame"], static_frames=frames,
                log_time=p["log_time"], hold_limit=p["flush_period"])
            writer = BagWriter(output, chunk_size=p["chunk_size"], flush_period=p["flush_period"],
                               overwrite=p["overwrite"], min_free=p["min_free_mb"] * 2**20,
                               run_metadata=parse_run_metadata(p["run_metadata"]))
            self.recorder = Recorder(self, writer, options)
            self.drain_time = p["drain_time"]
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(p["discovery_period"], self.recorder.discover, clock=steady)
            self.create_timer(min(0.1, p["flush_period"]), self.recorder.tick, clock=steady)
            self.recorder.discover()
            self.wait_topics = [t for t in p["wait_topics"] if t]
            self.ready_settle = p["ready_settle"]
            self.ready_pub = None
            self.input_ready = not p["ready_input"]
            self.matched_since: float | None = None
            if p["ready_output"]:
                from std_msgs.msg import Bool

                from idiotypic_robot.nodes.common import QOS_LATCHED

                self.ready_pub = self.create_publisher(Bool, p["ready_output"], QOS_LATCHED)
                if p["ready_input"]:
                    self.create_subscription(Bool, p["ready_input"], self._on_ready_input,
                                             QOS_LATCHED)
                self.ready_timer = self.create_timer(0.05, self._check_ready, clock=steady)
            self.get_logger().info(f"writing {output}")

        def _on_ready_input(self, msg: Any) -> None:
            self.input_ready = self.input_ready or bool(msg.data)

        def _check_ready(self) -> None:
            """Say ready once every wait topic has been matched for ready_settle s."""
            from std_msgs.msg import Bool

            self.recorder.discover()
            subs = self.recorder.subscriptions
            matched = all(t in subs and subs[t].get_publisher_count() > 0
                          for t in self.wait_topics)
            now = time.monotonic()
            if not matched:
                self.matched_since = None
                return
            if self.matched_since is None:
                self.matched_since = now
            if self.input_ready and now - self.matched_since >= self.ready_settle:
                assert self.ready_pub is not None
                self.ready_pub.publish(Bool(data=True))
                self.ready_timer.cancel()
                self.get_logger().info(f"ready: recording {len(subs)} topics")

        def on_stop(self) -> None:
            """Take what is still queued, then finalise the file. SIGINT and SIGTERM end the
            recording alike; another one while finishing cuts the drain short but never the
            writing of the summary (it does not kill the recorder half-way)."""
            hurry: list[int] = []
            previous = {s: signal.signal(s, lambda signum, _f: hurry.append(signum))
                        for s in (signal.SIGINT, signal.SIGTERM)}
            try:
                executor = self.executor
                deadline = time.monotonic() + self.drain_time
                quiet_since = time.monotonic()
                while executor is not None and not hurry and time.monotonic() < deadline \
                        and time.monotonic() - quiet_since < QUIET_S:
                    before = self.recorder.total_received
                    executor.spin_once(timeout_sec=0.02)
                    if self.recorder.total_received != before:
                        quiet_since = time.monotonic()
                self.recorder.close()
            finally:
                for s, handler in previous.items():
                    signal.signal(s, handler)
            w = self.recorder.writer
            self.get_logger().info(f"wrote {w.message_count} messages to {w.path}")

    return RecorderNode()


def main(argv: Sequence[str] | None = None) -> int:
    from idiotypic_robot.nodes.common import run_node

    # The Python executor: rclpy's EventsExecutor does not run this node's steady-clock
    # discovery timers while it waits (measured: topics found only at shutdown).
    return run_node(_make_node, argv, prog=NODE_NAME)


if __name__ == "__main__":
    sys.exit(main())
