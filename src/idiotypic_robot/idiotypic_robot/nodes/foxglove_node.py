"""foxglove_node: the running graph in Foxglove, through a foxglove-sdk WebSocket server.

The recorder's topic tap (nodes/recorder_node.py: periodic discovery, QoS adapted to the
publishers, raw subscriptions, /tf from /odom and the sensor frames on /tf_static) feeds a
`FoxgloveSink` (bag/foxglove_server.py) instead of a bag: every graph topic is advertised with
its full ros2msg schema and its CDR bytes are forwarded as they arrive; latched topics reach
clients that connect late; the server announces the time of /clock.

The node only subscribes (and, with `progress_topic`, says how far it has got), and the server
does not offer ClientPublish. Subscriptions are reliable keep-last readers, which never make a
writer wait; a lockstep sim paces itself on the bridge's progress (launch --foxglove) so that
no message is lost in a fast run. The run is the same with or without the bridge and with or
without a client.

    foxglove_node --ros-args -p port:=8765 -p use_sim_time:=true
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Sequence

from rclpy.clock import Clock, ClockType

from idiotypic_robot.bag.foxglove_server import (
    NODE_NAME,
    FoxgloveSink,
    ServerOptions,
)
from idiotypic_robot.bag.qos import profile_from_rclpy
from idiotypic_robot.nodes.common import (
    TOPICS,
    ManagedNode,
    ParamSpec,
    run_node,
)
from idiotypic_robot.nodes.recorder_node import (
    QUIET_S,
    Recorder,
    RecorderOptions,
    load_sim_params,
    sensor_frames,
)
from idiotypic_robot.nodes.recorder_node import param_specs as recorder_specs

# The recorder's parameters the bridge shares (defaults from recorder.yaml, overridable as
# node parameters): which topics, how deep the readers are, and the /tf, /tf_static frames.
SHARED = ("exclude", "include_hidden", "discovery_period", "qos_depth", "drain_time",
          "progress_topic", "progress_period", "tf_from_odom",
          "odom_topic", "base_frame", "laser_frame", "camera_frame", "sonar_frame_prefix",
          "laser_z", "sonar_z", "sim_params_file")


def param_specs() -> list[ParamSpec]:
    """The bridge's own parameters (params.table, defaults config/params/foxglove.yaml) and
    the recorder parameters it shares (defaults config/params/recorder.yaml)."""
    from idiotypic_robot.params import table

    shared = [s for s in recorder_specs() if s.name in SHARED]
    return table.node_specs(table.FOXGLOVE_NODE) + shared


class FoxgloveNode(ManagedNode):
    """Subscribes to every graph topic and serves it to Foxglove clients."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME, param_specs())
        p = self.params
        if p["niceness"]:
            os.nice(p["niceness"])
        frames: dict[str, list[float]] = {}
        if p["tf_from_odom"]:
            frames = sensor_frames(load_sim_params(p["sim_params_file"]), p["laser_frame"],
                                   p["camera_frame"], p["sonar_frame_prefix"],
                                   p["laser_z"], p["sonar_z"])
        self.sink = FoxgloveSink(ServerOptions.from_params(p))
        excluded = set(p["exclude"])
        for spec in TOPICS.values():  # advertised before any client connects (see start())
            if spec.name not in excluded:
                self.sink.add_topic(spec.name, spec.type_name, [profile_from_rclpy(spec.qos)])
        options = RecorderOptions(
            all_topics=True, exclude=[t for t in p["exclude"] if t],
            include_hidden=p["include_hidden"], qos_depth=p["qos_depth"],
            tf_from_odom=p["tf_from_odom"], odom_topic=p["odom_topic"],
            base_frame=p["base_frame"], static_frames=frames, action="forwarding",
            progress_period=p["progress_period"])
        self.tap = Recorder(self, self.sink, options)
        self.tap.on_progress = self.progress_reporter(p["progress_topic"])
        self.sink.start()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p["discovery_period"], self.tap.discover, clock=steady)
        self.tap.discover()
        self.get_logger().info(f"Foxglove WebSocket server on {self.sink.url} "
                               "(Foxglove: Open connection > Foxglove WebSocket)")

    def on_stop(self) -> None:
        """Forward what the readers still hold (as the recorder drains), then close."""
        executor = self.executor
        deadline = time.monotonic() + self.params["drain_time"]
        quiet_since = time.monotonic()
        while executor is not None and time.monotonic() < deadline and \
                time.monotonic() - quiet_since < QUIET_S:
            before = self.tap.total_received
            executor.spin_once(timeout_sec=0.02)
            if self.tap.total_received != before:
                quiet_since = time.monotonic()
        self.sink.linger = self.params["close_linger"]
        self.tap.close()
        self.get_logger().info(f"forwarded {self.sink.message_count} messages")


def main(argv: Sequence[str] | None = None) -> int:
    return run_node(FoxgloveNode, argv, prog=NODE_NAME)


if __name__ == "__main__":
    # A normal exit, not exit_process: the WebSocket server's native threads finish sending
    # what the node forwarded while it closed (a live client once missed the run's last 5 s).
    sys.exit(main())
