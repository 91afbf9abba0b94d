"""The launcher's view of a graph run: selections, trajectory and end of run, from the topics.

`idiotypic launch` runs this in-process (its own rclpy context, spun in a thread) and builds
the same summary as `idiotypic run` from /arbiter/state (selections, rewards, final P and C),
/odom (trajectory) and /run/status (t, finished, doorways) with topics.run.RunTopics (the
ROS-free part, also used by bag reports; imported here so `graph_monitor.RunTopics` works).
It also guards the run: a foreign publisher on a graph topic (nodes/isolation.py), seen twice
in a row, ends it.
"""

from __future__ import annotations

import argparse
import threading
import time
from typing import Any

from idiotypic_robot.nodes import graph
from idiotypic_robot.nodes.conversions import published_counts, run_ended
from idiotypic_robot.nodes.sensor_cdr import odom_pose
from idiotypic_robot.params import table
from idiotypic_robot.timeline import mark
from idiotypic_robot.topics.run import RunTopics

READY_SETTLE = 0.0  # wall s our readers must have been matched before we tell the sim to go
SPIN_S = 0.05  # wall s the monitor's loop waits at most for a message once the run is going
DEEP = 100_000  # reader queue depth: the monitor must never drop a message of the run


class GraphMonitor:
    def __init__(self, args: argparse.Namespace, node_name: str = "launch_monitor",
                 ready_topic: str = "", context: Any = None) -> None:
        """`context`: an initialised rclpy context to join with (the launcher's look's, its
        participant already known to the others), owned by the monitor from then on."""
        import rclpy
        from nav_msgs.msg import Odometry
        from rclpy.qos import QoSProfile
        from std_msgs.msg import Bool

        from idiotypic_interfaces.msg import ArbiterState, RunStatus
        from idiotypic_robot.nodes.common import qos_for

        self.args = args
        self.run = RunTopics()  # the clock and period of the project's config/params
        self.every, self.clock = self.run.every, self.run.clock
        self.learn_at = int(table.default("learning_offset"))
        if context is None:
            context = rclpy.Context()
            rclpy.init(context=context, args=[])
        self.context = context
        self.node = rclpy.create_node(node_name, context=self.context)

        def deep(topic: str) -> QoSProfile:
            qos = qos_for(topic)
            return QoSProfile(depth=DEEP, reliability=qos.reliability,
                              durability=qos.durability, history=qos.history)

        self.lock = threading.Lock()
        self.arbitrations, self.poses = self.run.arbitrations, self.run.poses
        self.subs = [
            self.node.create_subscription(ArbiterState, "/arbiter/state", self._on_state,
                                          deep("/arbiter/state")),
            # /odom every tick: read raw, only its stamp and pose (sensor_cdr.odom_pose).
            self.node.create_subscription(Odometry, "/odom", self._on_odom, deep("/odom"),
                                          raw=True),
        ]
        # Tell the sim (ready_topic) once our readers are matched with the graph's writers, so
        # no message of the run is published before we can receive it.
        self.ready_pub = (self.node.create_publisher(Bool, ready_topic, qos_for("/world"))
                          if ready_topic else None)
        self.ready_sent = False
        self.node.create_subscription(RunStatus, "/run/status", self._on_status,
                                      qos_for("/run/status"))
        # /odom arrives every tick: the C++ events executor costs a fraction of the Python one.
        self.executor = graph.fast_executor(self.context)
        self.executor.add_node(self.node)
        from idiotypic_robot.nodes.isolation import settings

        self.guard_period = settings().guard_period
        self.foreign: list[str] = []  # foreign publishers on graph topics (ends the run)
        self._suspects: list[str] = []
        self._running = False
        self._thread: threading.Thread | None = None

    # ---- callbacks (executor thread) -------------------------------------------------------

    def _on_state(self, msg: Any) -> None:
        with self.lock:
            self.run.on_state(msg)

    def _on_odom(self, data: bytes) -> None:
        odom = odom_pose(data)
        with self.lock:  # what RunTopics.on_odom keeps of a message
            self.poses[self.clock.tick_of(odom.stamp_ns)] = (odom.x, odom.y, odom.yaw)

    def _on_status(self, msg: Any) -> None:
        with self.lock:
            self.run.on_status(msg)

    @property
    def status(self) -> Any:
        return self.run.status

    # ---- life cycle ------------------------------------------------------------------------

    def start(self) -> None:
        self._running = True
        self._thread = threading.Thread(target=self._spin, name="launch-monitor", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from std_msgs.msg import Bool

        from idiotypic_robot.nodes.common import GATE_POLL_S

        matched_since: float | None = None
        next_guard = time.monotonic() + self.guard_period
        while self._running and self.context.ok():
            # Until the sim is told to go, matches are looked at often (no message says so).
            gating = self.ready_pub is not None and not self.ready_sent
            self.executor.spin_once(timeout_sec=GATE_POLL_S if gating else SPIN_S)
            if time.monotonic() >= next_guard:
                next_guard = time.monotonic() + self.guard_period
                self._guard()
            if self.ready_pub is None or self.ready_sent:
                continue
            # Our readers see the writers; the writers see us a moment later (discovery is
            # not symmetric in time), so wait READY_SETTLE before saying we are connected.
            if not all(s.get_publisher_count() > 0 for s in self.subs):
                matched_since = None
                continue
            if matched_since is None:
                matched_since = time.monotonic()
                mark("launch", "monitor: its readers matched")
            if time.monotonic() - matched_since >= READY_SETTLE:
                self.ready_pub.publish(Bool(data=True))
                self.ready_sent = True
                mark("launch", "monitor: ready sent")

    def _guard(self) -> None:
        """Foreign publishers on graph topics: an error once seen in two looks in a row."""
        from idiotypic_robot.nodes.isolation import foreign_publishers

        found = foreign_publishers(self.node)
        with self.lock:
            if found and self._suspects and not self.foreign:
                self.foreign = found
            self._suspects = found

    def ended(self) -> bool:
        """The run ended (finished, timed out, ended by an error) or was disturbed."""
        with self.lock:
            if self.foreign:
                return True
            s = self.status
            return s is not None and run_ended(s)

    def published(self) -> dict[str, int]:
        """The sim's own per-topic counts from the final /run/status ({} if none yet)."""
        with self.lock:
            return {} if self.status is None else published_counts(self.status)

    def final_tick(self) -> int:
        return round(self.status.time * self.clock_rate())

    def clock_rate(self) -> float:
        return self.run.clock_rate()

    def complete(self) -> bool:
        """Every message of the ended run has arrived: the odometry of each tick, the state of
        each arbitration and learning tick (ticks 0 .. n-1 sensed; a lockstep sim does not
        wait for the learning states, so the last may come after its end)."""
        with self.lock:
            n = self.final_tick()
            periods = (n - 1) // self.every + 1 if n > 0 else 0
            learnt = (n - 1 - self.learn_at) // self.every + 1 if n > self.learn_at else 0
            return (all(k in self.poses for k in range(1, n + 1))
                    and all(p in self.arbitrations for p in range(periods))
                    and all(p in self.run.learning for p in range(learnt)))

    def wait_complete(self, grace: float) -> bool:
        deadline = time.monotonic() + grace
        while time.monotonic() < deadline:
            if self.complete():
                return True
            time.sleep(0.01)
        return self.complete()

    def request_stop(self) -> None:
        """The spinning thread ends after its current spin (stop_spinning waits for it)."""
        self._running = False

    def stop_spinning(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    def close(self) -> None:
        self.stop_spinning()
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.context.try_shutdown()

    # ---- the summary -----------------------------------------------------------------------

    def selections(self) -> list[dict[str, Any]]:
        with self.lock:
            return self.run.selections()

    def trajectory(self) -> list[list[float]]:
        with self.lock:
            return self.run.trajectory()

    def summary(self) -> dict[str, Any]:
        from idiotypic_robot.errors import InputError
        from idiotypic_robot.sim import load_world

        with self.lock:
            if self.run.status is None or self.run.last_state is None:
                raise InputError("launch: the graph ended without a run status or arbiter state")
            return self.run.summary(load_world(self.args.world).name, int(self.args.seed))
