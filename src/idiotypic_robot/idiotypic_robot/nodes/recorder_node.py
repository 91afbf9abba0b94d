"""recorder_node: every topic of the graph into a rosbag2-style MCAP file (see bag/writer.py),
through the recorder's topic tap (bag/tap.py: discovery, QoS matching, log times, /tf).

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

import signal
import time
from collections.abc import Sequence
from dataclasses import replace
from datetime import datetime
from pathlib import Path
from typing import Any

from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message
from std_msgs.msg import Bool

from idiotypic_interfaces.msg import RunStatus
from idiotypic_robot.bag.tap import (
    COMPLETE_QUIET_S,
    QUIET_S,
    Recorder,
    RecorderOptions,
    load_sim_params,
    parse_run_metadata,
    sensor_frames,
)
from idiotypic_robot.bag.writer import BagWriter
from idiotypic_robot.nodes import graph
from idiotypic_robot.nodes.common import (
    GATE_POLL_S,
    QOS_LATCHED,
    ManagedNode,
    exit_process,
    run_node,
)
from idiotypic_robot.nodes.conversions import published_counts, run_ended
from idiotypic_robot.nodes.node_main import SPIN_S
from idiotypic_robot.paths import share_dir
from idiotypic_robot.topics.names import RUN_STATUS

NODE_NAME = "recorder_node"
SERVICE_S = 0.05  # wall s between executor rounds once recording (parameter services, ...)


def default_output() -> Path:
    return share_dir() / "bags" / f"run-{datetime.now():%Y%m%d-%H%M%S}.mcap"


def param_specs() -> list[Any]:
    """Parameter specs of params.table with their defaults from config/params/recorder.yaml."""
    from idiotypic_robot.params import table

    # rclpy types an empty list default as a byte array; [""] keeps it a string array.
    return [replace(s, default=[""]) if s.type == "string[]" and not s.default else s
            for s in table.node_specs(table.RECORDER_NODE)]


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
            log_time=p["log_time"], hold_limit=p["flush_period"],
            progress_period=p["progress_period"])
        writer = BagWriter(output, chunk_size=p["chunk_size"], flush_period=p["flush_period"],
                           overwrite=p["overwrite"], min_free=p["min_free_mb"] * 2**20,
                           run_metadata=parse_run_metadata(p["run_metadata"]))
        self.recorder = Recorder(self, writer, options)
        self.recorder.on_progress = self.progress_reporter(p["progress_topic"])
        self.drain_time = p["drain_time"]
        # Run from the node's own loop (advance), not timers: see graph.LoopExecutor.
        self.periodic = graph.Periodic()
        self.periodic.add(p["discovery_period"], self.recorder.discover)
        self.periodic.add(min(0.1, p["flush_period"]), self.recorder.tick)
        self.recorder.discover()
        self.wait_topics = [t for t in p["wait_topics"] if t]
        self.ready_settle = p["ready_settle"]
        self.ready_pub = None
        self.ready_pending = bool(p["ready_output"])
        self.next_service = 0.0
        self.input_ready = not p["ready_input"]
        self.matched_since: float | None = None
        if p["ready_output"]:
            self.ready_pub = self.create_publisher(Bool, p["ready_output"], QOS_LATCHED)
            if p["ready_input"]:
                self.create_subscription(Bool, p["ready_input"], self._on_ready_input,
                                         QOS_LATCHED)
            self.periodic.add(GATE_POLL_S, self._check_ready)  # the sim waits on it
        self.get_logger().info(f"writing {output}")

    def _on_ready_input(self, msg: Any) -> None:
        self.input_ready = self.input_ready or bool(msg.data)
        if self.ready_pending:
            self._check_ready()

    def _check_ready(self) -> None:
        """Say ready once every wait topic has been matched for ready_settle s."""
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
            self.periodic.cancel(self._check_ready)
            self.ready_pending = False
            self.get_logger().info(f"ready: recording {len(subs)} topics")

    def advance(self, executor: Any) -> None:
        """One pass of the node's loop: the periodic jobs that are due, then what arrived,
        waiting at most until the next job (or SPIN_S, for run_node's signals). Until it has
        said ready, the executor runs everything; then the tap waits on its readers alone and
        the executor gets the rest (parameter services, ...) every SERVICE_S."""
        wait = max(0.0, min(self.periodic.run_due(), SPIN_S))
        if self.ready_pending:
            executor.spin_once(timeout_sec=wait)
            return
        self.recorder.wait(wait)
        now = time.monotonic()
        if now >= self.next_service:
            self.next_service = now + SERVICE_S
            executor.spin_once(timeout_sec=0.0)

    def run_complete(self) -> bool:
        """The sim's final /run/status is recorded, and every message it counts (its own,
        per topic) has been received."""
        data = self.recorder.last.get(RUN_STATUS)
        if data is None:
            return False
        status = deserialize_message(data, RunStatus)
        received = self.recorder.received
        return run_ended(status) and all(received.get(topic, 0) >= count
                                         for topic, count in published_counts(status).items())

    def on_stop(self) -> None:
        """Take what is still queued, then finalise the file. SIGINT and SIGTERM end the
        recording alike; another one while finishing cuts the drain short but never the
        writing of the summary (it does not kill the recorder half-way)."""
        hurry: list[int] = []
        previous = {s: signal.signal(s, lambda signum, _f: hurry.append(signum))
                    for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            deadline = time.monotonic() + self.drain_time
            quiet_since = time.monotonic()
            while not hurry and time.monotonic() < deadline and time.monotonic() - quiet_since \
                    < (COMPLETE_QUIET_S if self.run_complete() else QUIET_S):
                if self.recorder.wait(min(SPIN_S, COMPLETE_QUIET_S)):
                    quiet_since = time.monotonic()
            self.recorder.close()
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
        w = self.recorder.writer
        self.get_logger().info(f"wrote {w.message_count} messages to {w.path}")


def main(argv: Sequence[str] | None = None) -> int:
    # The Python executor inside: the tap's callbacks need each message's info, which the
    # EventsExecutor does not give (bag/tap.py Recorder.wait).
    # The graph's types are loaded before the start gate (run_node's preload), not as the
    # topics are found.
    from idiotypic_robot.nodes.common import TOPICS

    types = sorted({t.type_name.replace("/", ".") for t in TOPICS.values()})
    return run_node(RecorderNode, argv, prog=NODE_NAME,
                    executor_factory=lambda: graph.LoopExecutor(SingleThreadedExecutor),
                    preload=(*types, "tf2_msgs.msg.TFMessage", "std_msgs.msg.Bool"))


if __name__ == "__main__":
    exit_process(main())  # the file is finalised in on_stop: skip the middleware's teardown
