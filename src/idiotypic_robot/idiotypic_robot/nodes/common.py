"""What every node of the graph shares: topic names and QoS, typed parameters, a main().

Parameters are declared from `ParamSpec`s (params.spec; each node's list comes from
params.table) and checked before rclpy sees them, so a value of
the wrong type or out of range stops the node at start with ONE line naming it (exit 2)
instead of a traceback. An integer given for a double parameter (`-p b:=80`) is accepted as
80.0, as users expect.

QoS: every stream is RELIABLE + VOLATILE, KEEP_LAST 100, so a subscriber with rclpy's default
QoS (reliable, volatile, depth 10) matches (depth does not affect matching). A reader that
falls further behind than its own keep-last depth loses the oldest messages: in a fast lockstep
run the recorder and the Foxglove bridge report their progress (`publish_progress`) and the
sim paces itself on it (nodes/sim_support.py Pacer).
The world's markers and the run status are RELIABLE + TRANSIENT_LOCAL (latched, depth 1):
late joiners get the last value; a default-QoS (volatile) subscriber still matches and sees
later updates.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from idiotypic_robot.discovery import DISCOVERY_ENV, default_discovery_range  # noqa: F401
from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.params.spec import ParameterError, ParamSpec, check_value, interval
from idiotypic_robot.timeline import mark
from idiotypic_robot.topics.names import N_REAR_SONARS, SONAR_FRAME, SONAR_TOPIC

INT64_MAX = 2**63 - 1
# Wall s between looks at a start condition that no message announces (a writer's or a
# reader's matches): the start of a graph waits on these, so they are looked at often.
GATE_POLL_S = 0.005

# --------------------------------------------------------------------------------------------
# QoS and topics
# --------------------------------------------------------------------------------------------

QOS_STREAM = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""Sensor streams, commands and network state: matches a default-QoS subscriber."""

QOS_LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""State that changes rarely and late joiners need (world markers, run status)."""


@dataclass(frozen=True, slots=True)
class TopicSpec:
    """One topic of the graph: its ROS type, the QoS its publisher offers, what it carries."""

    name: str
    type_name: str  # "pkg/msg/Type"
    qos: QoSProfile
    publisher: str
    description: str


def _sonar_topics() -> list[TopicSpec]:
    return [
        TopicSpec(
            SONAR_TOPIC.format(i),
            "sensor_msgs/msg/Range",
            QOS_STREAM,
            "sim_node",
            f"rear sonar {i} (frame {SONAR_FRAME.format(i)}), m",
        )
        for i in range(N_REAR_SONARS)
    ]


TOPICS: dict[str, TopicSpec] = {
    t.name: t
    for t in [
        TopicSpec("/clock", "rosgraph_msgs/msg/Clock", QOS_STREAM, "sim_node",
                  "simulated time (never 0), one per control tick"),
        TopicSpec("/scan", "sensor_msgs/msg/LaserScan", QOS_STREAM, "sim_node",
                  "front laser, 361 beams over [-pi/2, pi/2], frame laser"),
        *_sonar_topics(),
        TopicSpec("/blobs", "idiotypic_interfaces/msg/BlobArray", QOS_STREAM, "sim_node",
                  "camera blob finder, 80 x 60 image, frame camera"),
        TopicSpec("/odom", "nav_msgs/msg/Odometry", QOS_STREAM, "sim_node",
                  "odometry, odom -> base_link"),
        TopicSpec("/stall", "std_msgs/msg/Bool", QOS_STREAM, "sim_node",
                  "motors commanded but the body is blocked"),
        TopicSpec("/run/status", "idiotypic_interfaces/msg/RunStatus", QOS_LATCHED, "sim_node",
                  "finished, time, stalls, room (latched)"),
        TopicSpec("/world", "visualization_msgs/msg/MarkerArray", QOS_LATCHED, "sim_node",
                  "walls, obstacles, markers, doorway lines (latched)"),
        TopicSpec("/cmd_vel", "geometry_msgs/msg/Twist", QOS_STREAM, "arbiter_node",
                  "velocity command, m/s and rad/s in base_link"),
        TopicSpec("/antigens", "idiotypic_interfaces/msg/Antigens", QOS_STREAM, "antigen_node",
                  "presenting antigens, dominant, sensor summary"),
        TopicSpec("/arbiter/state", "idiotypic_interfaces/msg/ArbiterState", QOS_STREAM,
                  "arbiter_node", "T1/T2/T3/Tg, concentrations, winners, reward per period"),
    ]
}


def qos_for(topic: str) -> QoSProfile:
    """The QoS the graph uses on `topic` (the stream profile for topics not in the table)."""
    spec = TOPICS.get(topic)
    return spec.qos if spec is not None else QOS_STREAM


def describe_qos(qos: QoSProfile) -> str:
    """Short human form, e.g. 'RELIABLE, VOLATILE, KEEP_LAST 10'."""
    history = qos.history.name
    if qos.history == HistoryPolicy.KEEP_LAST:
        history += f" {qos.depth}"
    return f"{qos.reliability.name}, {qos.durability.name}, {history}"


def topic_table_markdown() -> str:
    """docs/topics.md's topic table, generated from `TOPICS` so the two cannot drift."""
    rows = ["| topic | type | QoS | publisher | content |", "|---|---|---|---|---|"]
    for t in TOPICS.values():
        rows.append(
            f"| `{t.name}` | `{t.type_name}` | {describe_qos(t.qos)} | {t.publisher} | "
            f"{t.description} |"
        )
    return "\n".join(rows)


# --------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------

def descriptor(spec: ParamSpec) -> Any:
    """The rcl_interfaces ParameterDescriptor advertising `spec` (type, range, doc)."""
    from rcl_interfaces.msg import (
        FloatingPointRange,
        IntegerRange,
        ParameterDescriptor,
        ParameterType,
    )

    types = {
        "bool": ParameterType.PARAMETER_BOOL,
        "int": ParameterType.PARAMETER_INTEGER,
        "double": ParameterType.PARAMETER_DOUBLE,
        "string": ParameterType.PARAMETER_STRING,
        "bool[]": ParameterType.PARAMETER_BOOL_ARRAY,
        "int[]": ParameterType.PARAMETER_INTEGER_ARRAY,
        "double[]": ParameterType.PARAMETER_DOUBLE_ARRAY,
        "string[]": ParameterType.PARAMETER_STRING_ARRAY,
    }
    desc = ParameterDescriptor(
        name=spec.name,
        type=types[spec.type],
        description=spec.description,
        read_only=spec.read_only,
    )
    if spec.choices:
        desc.additional_constraints = "one of: " + ", ".join(spec.choices)
    if spec.range is not None:
        # rclpy's ranges are closed and finite: advertise the closure (clamped to the type's
        # limits); check_value, run on overrides and on every set, enforces the open ends.
        desc.additional_constraints = f"range {interval(spec)}"
        low, high = spec.range
    # rclpy applies ranges to scalars only; arrays are checked elementwise by check_value.
    if spec.range is not None and spec.type == "double":
        low, high = max(low, -sys.float_info.max), min(high, sys.float_info.max)
        desc.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                        to_value=float(high))]
    elif spec.range is not None and spec.type == "int":
        low, high = max(low, -INT64_MAX - 1), min(high, INT64_MAX)
        desc.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
    return desc


# Parameters rclpy declares itself, and prefixes of ones it manages (params.table).
_BUILTIN_PARAMS = table.ROS_BUILTIN_PARAMS
_BUILTIN_PREFIXES = table.ROS_BUILTIN_PREFIXES


def declare_parameters(
    node: Any, specs: Sequence[ParamSpec], *, allow_unknown: bool = False
) -> dict[str, Any]:
    """Declare `specs` on `node`, checking overrides first; return {name: value}.

    Raises ParameterError (one line) for a value of the wrong type, out of range, not among
    the choices, or (unless allow_unknown) an override the node does not declare - a typo
    in `-p` would otherwise be ignored silently.
    """
    from rclpy.exceptions import ParameterException
    from rclpy.parameter import Parameter

    overrides: dict[str, Any] = getattr(node, "_parameter_overrides", {})
    names = {s.name for s in specs}
    if not allow_unknown:
        for name in sorted(overrides):
            if name in names or name in _BUILTIN_PARAMS or name.startswith(_BUILTIN_PREFIXES):
                continue
            if node.has_parameter(name):
                continue
            raise ParameterError(f"unknown parameter '{name}' (not declared by this node)")
    values: dict[str, Any] = {}
    for spec in specs:
        if spec.name in overrides:
            given = overrides[spec.name].value
            value = check_value(spec, given)
            # Hand rclpy the normalised value so an int given for a double is accepted.
            overrides[spec.name] = Parameter(spec.name, value=value)
        try:
            param = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        except ParameterException as exc:  # belt and braces: rclpy's own checks
            raise ParameterError(f"parameter '{spec.name}': {exc}".splitlines()[0]) from None
        values[spec.name] = param.value
    _install_runtime_check(node, specs)
    return values


def _install_runtime_check(node: Any, specs: Sequence[ParamSpec]) -> None:
    """Reject `ros2 param set`-style changes that fail a spec (choices, array ranges)."""
    from rcl_interfaces.msg import SetParametersResult

    by_name = {s.name: s for s in specs}

    def check(params: list[Any]) -> Any:
        for p in params:
            spec = by_name.get(p.name)
            if spec is None:
                continue
            try:
                check_value(spec, p.value)
            except ParameterError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(check)


# --------------------------------------------------------------------------------------------
# Node base and main()
# --------------------------------------------------------------------------------------------


class ManagedNode(Node):
    """A node with declared, validated parameters and a way to end `run_node` cleanly.

    Subclasses pass their specs; `self.params` holds the validated values. `request_stop`
    ends the spin with an exit status; `on_stop` runs while the context is still valid
    (e.g. to publish a zero twist before going away).
    """

    def __init__(
        self,
        name: str,
        specs: Sequence[ParamSpec] = (),
        *,
        allow_unknown_parameters: bool = False,
        **kwargs: Any,
    ) -> None:
        super().__init__(name, **kwargs)
        self.param_specs = tuple(specs)
        self.params: dict[str, Any] = declare_parameters(
            self, specs, allow_unknown=allow_unknown_parameters
        )
        self.exit_code: int | None = None

    def request_stop(self, code: int = 0) -> None:
        """Make `run_node` return `code` after the current callback."""
        if self.exit_code is None:
            self.exit_code = code

    def on_stop(self) -> None:
        """Hook: last words while the context is still up (default: nothing)."""

    def uses_sim_time(self) -> bool:
        return bool(self.get_parameter("use_sim_time").value)

    def stamp(self) -> Any:
        """The node clock's now() as a builtin_interfaces/Time (sim time if enabled)."""
        return self.get_clock().now().to_msg()

    def announce_when_matched(self, writers: dict[str, Any], spec: str, topic: str) -> None:
        """start_subscribers / ready_output of a node whose writers' first messages must reach
        every reader: once each writer named in `spec` (TOPIC:N, `writers` maps our topics to
        their publishers) has matched N readers, say true on `topic` (latched). A writer only
        sends to the readers it has matched, and that may come a moment after they matched it;
        a thread polls the matches, so no executor has to run it."""
        if not topic:
            return
        import threading

        from std_msgs.msg import Bool

        from idiotypic_robot.nodes.sim_support import parse_start_subscribers

        counts = parse_start_subscribers(spec)
        for name, _ in counts:
            if name not in writers:
                raise InputError(f"parameter 'start_subscribers': {name} is not a topic this "
                                 f"node publishes ({', '.join(sorted(writers))})")
        pub = self.create_publisher(Bool, topic, QOS_LATCHED)

        def watch() -> None:
            try:
                while not all(writers[t].get_subscription_count() >= n for t, n in counts):
                    time.sleep(GATE_POLL_S)
                pub.publish(Bool(data=True))
            except Exception:  # the node is shutting down meanwhile
                return
            mark(self.get_name(), "its writers matched their readers")

        threading.Thread(target=watch, name="writer-gate", daemon=True).start()

    def progress_reporter(self, topic: str) -> Any:
        """A callback publishing a /clock time (ns) on `topic`, latched (a lockstep sim that
        paces itself on it gets the last value however late it matched); None if no topic."""
        if not topic:
            return None
        from rosgraph_msgs.msg import Clock

        pub, msg = self.create_publisher(Clock, topic, QOS_LATCHED), Clock()

        def report(ns: int) -> None:
            msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
            pub.publish(msg)

        return report


# A node process's main, kept in nodes/node_main.py; the nodes import them from here.
from idiotypic_robot.nodes.node_main import (  # noqa: E402, F401
    EXIT_BAD_PARAMETER,
    PLACEHOLDER_PREFIX,
    exit_process,
    run_node,
)
