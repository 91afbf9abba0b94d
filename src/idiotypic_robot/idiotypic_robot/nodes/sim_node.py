"""sim_node: the simulated Pioneer P3DX as ROS sees it (sensors out, /cmd_vel in, /clock).

Tick k publishes the sensors of the state at tick k (sim.sense() before stepping), all
stamped `clock_offset + k / control_rate`, then steps the simulator with the current command.

Commands: normally the last /cmd_vel, replaced by zero once it is older than `cmd_timeout`
simulated seconds (the watchdog). In lockstep mode the sim stops after publishing an
arbitration tick until the arbiter's /arbiter/state for that period arrives, and drives with
the command that state carries (a /cmd_vel may arrive before or after it). A learning tick's
state changes no command, and the arbiter scores it before it arbitrates the next period (one
reliable /antigens stream, in order), so the sim runs on after it and waits for it only where
the run ends, before the final /run/status. That is the headless loop's exact sequence, so a
lockstep run reproduces `idiotypic run`.
A lockstep run that loses sync is not the run that was asked for: if no answer comes within
`sync_timeout` wall seconds, the run ends with an error naming the silent node (antigen_node if
its /antigens of that tick never came, else the arbiter), published in the final /run/status.
With `pace_topics` (launch --record / --foxglove) a lockstep sim also stays within pace_window
of the progress of those readers (sim_support.Pacer), so a recording loses nothing however fast
the run. Free-running mode keeps the /cmd_vel watchdog.

/arbiter/state is taken from one `arbiter_id` only (the parameter, or the first that answers);
another one, or two publishers at the lockstep start, end the run with an error. The final
/run/status counts the messages published per topic (a recording is checked complete by it).
`graph.LoopExecutor.spin_once` drives the loop (run_node's signal handling and parameter
errors apply).
"""

from __future__ import annotations

import json
import math
import time
from typing import Any

from idiotypic_robot.core.antigens import STALL_ANTIGENS
from idiotypic_robot.errors import InputError
from idiotypic_robot.nodes import common, graph
from idiotypic_robot.nodes import sim_messages as cdr
from idiotypic_robot.nodes.common import ManagedNode, ParamSpec, exit_process, qos_for, run_node
from idiotypic_robot.nodes.conversions import (
    fill_blobs,
    fill_run_status,
    sensor_templates,
    world_markers,
)
from idiotypic_robot.nodes.sim_support import (
    Counted,
    LockstepSync,
    Pacer,
    doubled_arbiter,
    parse_pace_topics,
    parse_start_subscribers,
    silence_message,
    simulator_inputs,
)
from idiotypic_robot.params import table
from idiotypic_robot.params.checks import check_timing
from idiotypic_robot.timeline import mark
from idiotypic_robot.topics.clock import cdr_stamp_ns
from idiotypic_robot.topics.names import N_REAR_SONARS, SONAR_FRAME, SONAR_TOPIC

NODE = table.SIM_NODE
PUBLISHED_LOG = "published per topic:"  # the end-of-run log line with the source counts


def param_specs() -> list[ParamSpec]:
    """The node's own, loop timing and every simulator value (`colors.NAME` for the world
    colours), from params.table with the defaults of config/params/."""
    return table.node_specs(NODE)


class SimNode(ManagedNode):
    def __init__(self) -> None:
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import LaserScan, Range
        from std_msgs.msg import Bool
        from visualization_msgs.msg import MarkerArray

        from idiotypic_interfaces.msg import Antigens, ArbiterState, BlobArray, RunStatus

        super().__init__(NODE, param_specs())
        p = self.params
        check_timing(p)
        if self.uses_sim_time():
            raise InputError("parameter 'use_sim_time' must be false for sim_node (the clock)")
        self.sim = self._make_sim()
        sp = self.sim.params
        self.clock = graph.TickClock(p["control_rate"], p["clock_offset"])
        self.every, self.learn_at = p["arbitration_every"], p["learning_offset"]
        self.timeout = p["timeout"]
        self.lockstep = bool(p["lockstep"])
        self.at_decisions = p["sensor_rate"] == graph.SENSOR_AT_DECISIONS
        if self.at_decisions and not self.lockstep:
            raise InputError(f"parameter 'sensor_rate' = {graph.SENSOR_AT_DECISIONS!r} needs "
                             "lockstep:=true (the /cmd_vel watchdog needs every tick)")
        self.rtf = p["real_time_factor"]

        self.published: dict[str, int] = {}  # messages sent per topic (logged at the end)
        self._own: dict[str, Counted] = {}
        pub = self._counted_publisher
        self.pub_clock = pub(Clock, "/clock", qos_for("/clock"))
        self.pub_scan = pub(LaserScan, "/scan", qos_for("/scan"))
        self.pub_sonar = [pub(Range, SONAR_TOPIC.format(i), qos_for(SONAR_TOPIC.format(i)))
                          for i in range(N_REAR_SONARS)]
        self.pub_blobs = pub(BlobArray, "/blobs", qos_for("/blobs"))
        self.pub_odom = pub(Odometry, "/odom", qos_for("/odom"))
        self.pub_stall = pub(Bool, "/stall", qos_for("/stall"))
        self.pub_status = pub(RunStatus, "/run/status", qos_for("/run/status"))
        self.pub_world = pub(MarkerArray, "/world", qos_for("/world"))
        self.create_subscription(Twist, "/cmd_vel", self._on_cmd, qos_for("/cmd_vel"))
        self.state_sub = self.create_subscription(
            ArbiterState, "/arbiter/state", self._on_state, qos_for("/arbiter/state"))
        self._sensor_pubs = [self.pub_scan, *self.pub_sonar, self.pub_blobs, self.pub_odom,
                             self.pub_stall]

        # Each tick's messages as bytes (nodes/sim_messages.py); the blobs and the status are
        # reused messages (publish() serialises at once, so mutating them after is safe).
        scan, sonars, self.m_blobs, odom = sensor_templates(
            sp, [SONAR_FRAME.format(i) for i in range(N_REAR_SONARS)])
        self.w_scan, self.w_odom = cdr.ScanWriter(scan, sp.laser_beams), cdr.OdometryWriter(odom)
        self.w_sonar = [cdr.RangeWriter(m) for m in sonars]
        self.b_stall = cdr.bool_bytes(Bool)
        self.m_status = RunStatus()
        self._last_status: tuple[Any, ...] | None = None

        self.cmd_vel = (0.0, 0.0)  # last /cmd_vel and the simulated time it arrived
        self.cmd_time = -math.inf
        self.command = (0.0, 0.0)  # lockstep: the last ARBITRATE state's command
        self.arbiter_id = p["arbiter_id"]  # '' until the first state names its arbiter
        self.error = ""  # why the run ended early ('' = it did not)
        self.antigens_tick = -1  # lockstep: tick of the last /antigens seen (who is silent)
        self.antigens_sub = self.create_subscription(
            Antigens, "/antigens", self._on_antigens, qos_for("/antigens"), raw=True
        ) if self.lockstep else None
        self.sync = LockstepSync(p["sync_timeout"])
        self.stall_periods: set[int] = set()
        self.start_counts = parse_start_subscribers(p["start_subscribers"])
        self.pacer = Pacer(parse_pace_topics(p["pace_topics"]) if self.lockstep else [],
                           round(p["pace_window"] * graph.NS))
        self.pacer.subscribe(self, Clock, qos_for("/world"))  # latched progress
        self.ready_waiting = set(parse_pace_topics(p["ready_topic"], "ready_topic"))
        for topic in self.ready_waiting:  # latched Bools (a monitor, the writers' gates)
            self.create_subscription(Bool, topic, lambda m, t=topic: self.ready_waiting.discard(
                t) if m.data else None, qos_for("/world"))
        self.started = False
        self.done = False
        self.start_wall = time.monotonic()
        self.ready_since: float | None = None  # when the start conditions last began to hold
        self.next_wall = 0.0
        self._publish_world()
        self.get_logger().info(
            f"world {self.sim.world.name}, seed {self.sim.seed}, lockstep {self.lockstep}, "
            f"real_time_factor {self.rtf}, timeout {self.timeout} s"
        )

    def _make_sim(self) -> Any:
        from idiotypic_robot.sim import Simulator, load_world
        from idiotypic_robot.sim.sensors import kernel_loading

        kernel_loading.prepare(round(self.params["timeout"] * self.params["control_rate"]))
        params, world_file = simulator_inputs(
            self.params, set(getattr(self, "_parameter_overrides", {})))
        return Simulator(load_world(world_file, params), params, self.params["seed"])

    def _counted_publisher(self, msg_type: Any, topic: str, qos: Any) -> Counted:
        self.published[topic] = 0
        self._own[topic] = Counted(self.create_publisher(msg_type, topic, qos), topic,
                                   self.published)
        return self._own[topic]

    def _readers_of(self, topic: str) -> int:  # our writer's matched readers, or the graph's
        own = self._own.get(topic)
        return own.get_subscription_count() if own else self.count_subscribers(topic)

    def _publish_world(self) -> None:
        from builtin_interfaces.msg import Time
        from visualization_msgs.msg import MarkerArray

        stamp = Time()
        graph.set_stamp(stamp, self.clock.stamp_ns(0))
        self.pub_world.publish(MarkerArray(markers=world_markers(self.sim.world, stamp)))

    def _on_cmd(self, msg: Any) -> None:
        self.cmd_vel = (msg.linear.x, msg.angular.z)
        self.cmd_time = self.sim.time

    def _on_antigens(self, data: bytes) -> None:
        if len(data) >= 12:  # raw /antigens: only its header's stamp
            self.antigens_tick = self.clock.tick_of(cdr_stamp_ns(data))

    def _on_state(self, msg: Any) -> None:
        if self.done:
            return
        if not self.arbiter_id:
            self.arbiter_id = msg.arbiter_id
        elif msg.arbiter_id != self.arbiter_id:
            self._abort(f"/arbiter/state from a foreign arbiter ({msg.arbiter_id!r}, expected "
                        f"{self.arbiter_id!r}): another graph or a stray publisher is on this "
                        "ROS_DOMAIN_ID")
            return
        key = (msg.period, msg.phase)
        if msg.phase == graph.PHASE_ARBITRATE and msg.dominant in STALL_ANTIGENS:
            self.stall_periods.add(msg.period)
        if not self.lockstep or not self.sync.answered(key, msg.phase == graph.PHASE_LEARN):
            return
        if msg.phase == graph.PHASE_ARBITRATE:
            self.command = (msg.linear, msg.angular)
        if self.sync.finishing:
            self._finish()
        else:
            self._step()

    # ---- the loop ----------------------------------------------------------------------------

    def advance(self, executor: Any) -> None:
        """One slice of work: a tick if one is due, otherwise wait for callbacks (<= 0.1 s)."""
        if self.done:  # stopped soon after a signal (run_node's loop checks it)
            executor.spin_once(timeout_sec=0.02)
            return
        if not self.started:
            self._start_gate(executor)
            return
        if self.sync.waiting is not None:
            remaining = self.sync.deadline - time.monotonic()
            if remaining > 0:
                executor.spin_once(timeout_sec=min(remaining, 0.1))
                return
            self._abort(self._silence())
            return
        if self.pacer.taken and self._paced(executor):
            return
        if self.rtf > 0:
            now = time.monotonic()
            if now < self.next_wall:
                executor.spin_once(timeout_sec=min(self.next_wall - now, 0.1))
                return
        self._tick()
        if not self.lockstep:
            executor.spin_once(timeout_sec=0)

    def _start_gate(self, executor: Any) -> None:
        """Tick 0 waits until every sensor stream's writer has matched a reader (and
        start_subscribers' counts; in lockstep, the arbiter and the paced readers are there),
        that has held for start_settle, and for the ready topic's true."""
        ready = all(pub.get_subscription_count() > 0 for pub in self._sensor_pubs)
        if self.lockstep:  # the arbiter, and the antigen stream the silent-node check reads
            ready = ready and self.state_sub.get_publisher_count() > 0
            ready = ready and self.antigens_sub.get_publisher_count() > 0
        ready = ready and all(self._readers_of(t) >= n for t, n in self.start_counts) and all(
            self.count_publishers(t) > 0 for t in self.pacer.taken)
        if ready and self.lockstep and self.state_sub.get_publisher_count() > 1:
            self._abort(doubled_arbiter(self.get_publishers_info_by_topic("/arbiter/state")))
            return
        now = time.monotonic()
        waited = now - self.start_wall
        if ready and self.ready_since is None:
            mark(NODE, "start conditions hold")
        self.ready_since = (self.ready_since or now) if ready else None
        if ready and now - self.ready_since < self.params["start_settle"]:
            executor.spin_once(timeout_sec=min(common.GATE_POLL_S, self.ready_since +
                                               self.params["start_settle"] - now))
            return
        ready = ready and not self.ready_waiting
        if not ready and waited < self.params["start_timeout"]:
            executor.spin_once(timeout_sec=common.GATE_POLL_S)  # no message says a reader matched
            return
        if not ready:
            self.get_logger().warning(
                f"starting after {waited:.1f} s without every subscriber/arbiter present")
        self.started = True
        self.start_wall = self.next_wall = time.monotonic()
        mark(NODE, "tick 0")

    def _tick(self) -> None:
        k = self.sim.tick
        phase = graph.phase_of(k, self.every, self.learn_at)
        if phase == graph.PHASE_CONTROL and self.at_decisions:
            self._publish_clock_odom(k)  # nobody decides on this tick's sensors
        else:
            self._publish_sensors(k)
        if phase == graph.PHASE_ARBITRATE:
            self._publish_status(k, force=False)
        if self.lockstep and phase != graph.PHASE_CONTROL and self.sync.published(
                (k // self.every, phase), phase == graph.PHASE_LEARN):
            return
        self._step()

    def _step(self) -> None:
        sim = self.sim
        if self.lockstep:
            v, w = self.command
        elif sim.time - self.cmd_time <= self.params["cmd_timeout"] + 1e-9:
            v, w = self.cmd_vel
        else:
            v, w = 0.0, 0.0  # watchdog: the command went stale
        sim.step(v, w)
        if self.rtf > 0:
            self.next_wall += sim.params.control_dt / self.rtf
            now = time.monotonic()
            if now - self.next_wall > 1.0:  # far behind (a long lockstep wait): do not race
                self.next_wall = now
        # at the end, the last learning point's answer first (LockstepSync.ended)
        if (sim.finished or sim.time >= self.timeout - 1e-9) and not self.sync.ended():
            self._finish()

    def _paced(self, executor: Any) -> bool:
        """Whether the next tick waits for a paced reader (then spin; past sync_timeout the
        run ends with an error naming it)."""
        stamp, timeout = self.clock.stamp_ns(self.sim.tick), self.params["sync_timeout"]
        verdict = self.pacer.verdict(stamp, time.monotonic(), timeout, self._publishers_of)
        if verdict == Pacer.WAIT:
            executor.spin_once(timeout_sec=0.02)
        elif verdict:
            self._abort(verdict)
        return verdict != Pacer.GO

    def _publishers_of(self, topic: str) -> list[str]:  # node names
        return sorted({i.node_name for i in self.get_publishers_info_by_topic(topic)})

    def _silence(self) -> str:
        """The lockstep wait timed out: which node went silent, in one line."""
        return silence_message(self.sync.waiting, self.every, self.learn_at, self.antigens_tick,
                               self.params["sync_timeout"], self._publishers_of)

    def _abort(self, reason: str) -> None:
        """End the run now with an error (lockstep lost, a foreign publisher)."""
        if self.done:
            return
        self.error = reason
        self.get_logger().error(f"run ended: {reason}")
        self.started = True  # no tick after this one
        self._finish()

    def _finish(self) -> None:
        k = self.sim.tick
        mark(NODE, f"last tick ({k})")
        self._publish_clock_odom(k)
        self.done = True
        self._publish_status(k, force=True)
        state = "finished" if self.sim.finished else "ended by an error" if self.error \
            else "timed out"
        self.get_logger().info(
            f"run {state} at t = {self.sim.time:.1f} s, doorways passed "
            f"{self.sim.doorways_passed}, stalls {len(self.stall_periods)}")
        self.get_logger().info(f"{PUBLISHED_LOG} {json.dumps(self.published, sort_keys=True)}")

    # ---- publishing --------------------------------------------------------------------------

    def _publish_clock_odom(self, k: int) -> None:
        ns = self.clock.stamp_ns(k)
        self.pub_clock.publish(cdr.clock_bytes(ns))
        self.pub_odom.publish(self.w_odom(self.sim.pose, self.sim.velocity, ns))

    def _publish_sensors(self, k: int) -> None:
        frame = self.sim.sense()
        ns = self.clock.stamp_ns(k)
        self.pub_clock.publish(cdr.clock_bytes(ns))
        self.pub_scan.publish(self.w_scan(frame.ranges, ns))
        for pub, write, value in zip(self.pub_sonar, self.w_sonar, frame.rear.tolist(),
                                     strict=True):
            pub.publish(write(value, ns))
        fill_blobs(self.m_blobs, frame, ns)
        self.pub_blobs.publish(self.m_blobs)
        # sim.pose now = the pose the frame was sensed at
        self.pub_odom.publish(self.w_odom(self.sim.pose, self.sim.velocity, ns))
        self.pub_stall.publish(self.b_stall[bool(frame.stalled)])

    def _publish_status(self, k: int, *, force: bool) -> None:
        sim = self.sim
        key = (sim.room, sim.doorways_passed, len(self.stall_periods), sim.finished, self.done)
        if not force and key == self._last_status and k % self.every:
            return
        self._last_status = key
        # The final status carries what was published, this status included.
        counts = {**self.published, "/run/status": self.published["/run/status"] + 1} \
            if self.done else None
        fill_run_status(self.m_status, sim, self.clock.stamp_ns(k), len(self.stall_periods),
                        self.error, counts)
        self.pub_status.publish(self.m_status)


def main(argv: list[str] | None = None) -> int:
    import idiotypic_robot.sim  # noqa: F401 - imported at once, not after a start gate opens

    return run_node(SimNode, argv, prog=NODE, executor_factory=graph.LoopExecutor, preload=(
        "geometry_msgs.msg.Twist", "nav_msgs.msg.Odometry", "rosgraph_msgs.msg.Clock",
        "sensor_msgs.msg.LaserScan", "sensor_msgs.msg.Range", "std_msgs.msg.Bool",
        "visualization_msgs.msg.MarkerArray", "idiotypic_interfaces.msg.BlobArray"))


if __name__ == "__main__":
    exit_process(main())
