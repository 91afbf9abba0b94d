"""antigen_node: the sensors of one tick -> the antigens presenting, on /antigens.

The simulator publishes a scan, 8 rear sonar ranges, blobs, odometry (all stamped with the
tick's time) and a stall flag (std_msgs/Bool, unstamped) per tick; with `sensor_rate: decision`
only odometry (and /clock) on the ticks between arbitration and learning points. Scan, sonar
and blob messages are grouped by stamp and joined with the odometry of the same stamp (kept
apart, so odometry-only ticks never count as incomplete); stall flags are matched in arrival
order (each topic is a reliable FIFO, and the sim starts only once every sensor stream has a
reader). Every topic is taken raw and read with nodes/sensor_cdr.py (a message that cannot be
read is dropped with a warning). A complete tick is summarised and
classified with the core code the headless loop uses, and published with its period and phase
(tick = (stamp - clock_offset) * control_rate). NaN and inf readings count as the sensor's
maximum range (core.antigens.summarise), so they never crash the node.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any, TypeVar

from idiotypic_robot.core.antigens import Classifier, Thresholds
from idiotypic_robot.core.sensing import SensorFrame
from idiotypic_robot.nodes import graph
from idiotypic_robot.nodes.common import (
    ManagedNode,
    ParamSpec,
    exit_process,
    qos_for,
    run_node,
)
from idiotypic_robot.nodes.conversions import fill_antigens, sensor_frame
from idiotypic_robot.nodes.sensor_cdr import (
    BlobsReading,
    RangeReading,
    ScanReading,
    blobs_reading,
    bool_value,
    odom_pose,
    range_reading,
    scan_reading,
)
from idiotypic_robot.params import table
from idiotypic_robot.params.checks import check_timing
from idiotypic_robot.topics.names import N_REAR_SONARS, SONAR_TOPIC

NODE = table.ANTIGEN_NODE
R = TypeVar("R")
SUB_DEPTH = 100  # generous reader queues: a burst of ticks is never dropped on our side
ODOM_KEPT = 100  # /odom messages kept for sensors still to come (the oldest go first)


def param_specs() -> list[ParamSpec]:
    """Thresholds, loop timing and the node's own (params.table, config/params)."""
    return table.node_specs(NODE)



class _Tick:
    __slots__ = ("blobs", "n_sonar", "odom", "scan", "sonar")

    def __init__(self) -> None:
        self.scan: ScanReading | None = None
        self.sonar: list[RangeReading | None] = [None] * N_REAR_SONARS
        self.n_sonar = 0
        self.blobs: BlobsReading | None = None
        self.odom: tuple[float, float, float] | None = None  # x, y, yaw

    def complete(self) -> bool:
        return (self.scan is not None and self.n_sonar == N_REAR_SONARS and self.blobs is not None
                and self.odom is not None)

    def missing(self) -> list[str]:
        """The topics of this tick not yet received (for the warning of a dropped tick)."""
        gone = [] if self.scan is not None else ["/scan"]
        gone += [SONAR_TOPIC.format(i) for i, m in enumerate(self.sonar) if m is None]
        gone += [] if self.blobs is not None else ["/blobs"]
        return gone + ([] if self.odom is not None else ["/odom"])


class AntigenNode(ManagedNode):
    def __init__(self) -> None:
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import LaserScan, Range
        from std_msgs.msg import Bool

        from idiotypic_interfaces.msg import Antigens, BlobArray

        super().__init__(NODE, param_specs())
        p = self.params
        check_timing(p)
        self.classifier = Classifier(Thresholds(**{n: p[n] for n in table.THRESHOLDS.names}))
        self.clock = graph.TickClock(p["control_rate"], p["clock_offset"])
        self.every, self.learn_at = p["arbitration_every"], p["learning_offset"]
        self.max_pending = p["max_pending"]
        self.pending: dict[int, _Tick] = {}
        self.odoms: dict[int, Any] = {}  # /odom poses by stamp, waiting for their tick's sensors
        self.stalls: deque[bool] = deque()
        self.published = 0
        self.msg = Antigens()
        self.pub = self.create_publisher(Antigens, "/antigens", qos_for("/antigens"))
        depth = SUB_DEPTH

        def sub(msg_type: Any, topic: str, callback: Callable[[bytes], None]) -> None:
            self.create_subscription(msg_type, topic, callback, depth, raw=True)

        sub(LaserScan, "/scan", self._on_scan)
        for i in range(N_REAR_SONARS):
            sub(Range, SONAR_TOPIC.format(i), lambda data, i=i: self._on_sonar(i, data))
        sub(BlobArray, "/blobs", self._on_blobs)
        sub(Odometry, "/odom", self._on_odom)  # every tick: only its stamp and pose
        sub(Bool, "/stall", self._on_stall)
        self.announce_when_matched({"/antigens": self.pub}, p["start_subscribers"],
                                   p["ready_output"])

    # ---- grouping ------------------------------------------------------------------------

    def _read(self, reader: Callable[[bytes], R], data: bytes, topic: str) -> R | None:
        try:
            return reader(data)
        except ValueError as exc:
            self.get_logger().warning(f"dropped a {topic} message: {exc}",
                                      throttle_duration_sec=5.0)
            return None

    def _slot(self, ns: int) -> _Tick:
        tick = self.pending.get(ns)
        if tick is None:
            tick = self.pending[ns] = _Tick()
            tick.odom = self.odoms.pop(ns, None)
            if len(self.pending) > self.max_pending:
                self._evict()
                self._drain()
        return tick

    def _evict(self) -> None:
        oldest = min(self.pending)
        missing = self.pending.pop(oldest).missing() or ["/stall"]
        if self.stalls:  # keep stall flags aligned with the ticks they belong to
            self.stalls.popleft()
        self.get_logger().warning(
            f"dropped incomplete tick {self.clock.tick_of(oldest)} (missing: "
            f"{', '.join(missing)})",
            throttle_duration_sec=5.0,
        )

    def _on_scan(self, data: bytes) -> None:
        scan = self._read(scan_reading, data, "/scan")
        if scan is not None:
            t = self._slot(scan.stamp_ns)
            t.scan = scan
            self._try(t)

    def _on_sonar(self, i: int, data: bytes) -> None:
        sonar = self._read(range_reading, data, SONAR_TOPIC.format(i))
        if sonar is None:
            return
        t = self._slot(sonar.stamp_ns)
        if t.sonar[i] is None:
            t.n_sonar += 1
        t.sonar[i] = sonar
        self._try(t)

    def _on_blobs(self, data: bytes) -> None:
        blobs = self._read(blobs_reading, data, "/blobs")
        if blobs is not None:
            t = self._slot(blobs.stamp_ns)
            t.blobs = blobs
            self._try(t)

    def _on_odom(self, data: bytes) -> None:
        odom = self._read(odom_pose, data, "/odom")
        if odom is None:
            return
        ns, pose = odom.stamp_ns, (odom.x, odom.y, odom.yaw)
        tick = self.pending.get(ns)
        if tick is not None:
            tick.odom = pose
            self._try(tick)
            return
        self.odoms[ns] = pose
        if len(self.odoms) > ODOM_KEPT:
            del self.odoms[next(iter(self.odoms))]  # arrival order = stamp order

    def _on_stall(self, data: bytes) -> None:
        stalled = self._read(bool_value, data, "/stall")
        if stalled is not None:
            self.stalls.append(stalled)
            self._drain()

    def _try(self, t: _Tick) -> None:
        if t.complete() and self.stalls:
            self._drain()

    def _drain(self) -> None:
        """Publish complete ticks in stamp order while their stall flags have arrived."""
        while self.pending and self.stalls:
            ns = min(self.pending)
            t = self.pending[ns]
            if not t.complete():
                return
            del self.pending[ns]
            self._publish(ns, t, self.stalls.popleft())

    # ---- classification ------------------------------------------------------------------

    def _publish(self, ns: int, t: _Tick, stalled: bool) -> None:
        frame = frame_of(t, stalled)
        summary = self.classifier.summarise(frame)
        flags, dominant = self.classifier.classify(summary)
        msg = self.msg
        graph.set_stamp(msg.header.stamp, ns)
        msg.header.frame_id = "base_link"
        fill_antigens(msg, summary, flags, dominant)
        tick = self.clock.tick_of(ns)
        msg.period = tick // self.every
        msg.phase = graph.phase_of(tick, self.every, self.learn_at)
        self.pub.publish(msg)
        self.published += 1


def frame_of(t: _Tick, stalled: bool) -> SensorFrame:
    """The SensorFrame the messages of one tick describe."""
    assert t.scan is not None and t.blobs is not None and t.odom is not None  # complete
    return sensor_frame(t.scan, [s for s in t.sonar if s is not None], t.blobs, t.odom, stalled)


def main(argv: list[str] | None = None) -> int:
    return run_node(AntigenNode, argv, prog=NODE, executor_factory=graph.fast_executor,
                    preload=("nav_msgs.msg.Odometry", "sensor_msgs.msg.LaserScan",
                             "sensor_msgs.msg.Range", "std_msgs.msg.Bool",
                             "idiotypic_interfaces.msg.Antigens", "rosgraph_msgs.msg.Clock"))


if __name__ == "__main__":
    exit_process(main())
