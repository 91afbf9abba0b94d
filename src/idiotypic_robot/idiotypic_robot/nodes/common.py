"""What every node of the graph shares: topic names and QoS, typed parameters, a main().

Parameters are declared from `ParamSpec`s (params.spec; each node's list comes from
params.table) and checked before rclpy sees them, so a value of
the wrong type or out of range stops the node at start with ONE line naming it (exit 2)
instead of a traceback. An integer given for a double parameter (`-p b:=80`) is accepted as
80.0, as users expect.

QoS: every stream is RELIABLE + VOLATILE, KEEP_LAST 100, so a subscriber with rclpy's default
QoS (reliable, volatile, depth 10) matches, and lockstep runs lose nothing (the writer keeps
100 samples for a reader that falls behind in a fast run; depth does not affect matching).
The world's markers and the run status are RELIABLE + TRANSIENT_LOCAL (latched, depth 1):
late joiners get the last value; a default-QoS (volatile) subscriber still matches and sees
later updates.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any, NoReturn

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from idiotypic_robot.discovery import DISCOVERY_ENV, default_discovery_range  # noqa: F401
from idiotypic_robot.errors import InputError
from idiotypic_robot.lifetime import is_gated, wait_for_start
from idiotypic_robot.params import table
from idiotypic_robot.params.spec import ParameterError, ParamSpec, check_value, interval
from idiotypic_robot.timeline import mark, mark_start
from idiotypic_robot.topics.names import N_REAR_SONARS, SONAR_FRAME, SONAR_TOPIC

EXIT_BAD_PARAMETER = 2
PLACEHOLDER_PREFIX = "_idiotypic_starting_"  # a gated node's hidden name until it is let go
INT64_MAX = 2**63 - 1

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


def exit_process(code: int) -> NoReturn:
    """End a `python -m` node process once `run_node` has shut ROS down (node destroyed,
    context shut down): skip the interpreter's teardown of the middleware (about 1 s)."""
    sys.stdout.flush()
    sys.stderr.flush()
    mark(Path(sys.argv[0]).name if _TIMELINE_NAME is None else _TIMELINE_NAME, "exit")
    os._exit(code)


_TIMELINE_NAME: str | None = None  # the node's name on a timeline (run_node sets it)


SPIN_S = 0.02  # wall s run_node's loop waits at most: a signal is handled this soon


def _warm_up(modules: Sequence[str]) -> None:
    """Pay before the start gate what the node's first moments would pay after it: the
    modules its constructor imports (`modules`, e.g. its message types) and inspect's map of
    modules by file, which rclpy's logger builds on a process's first log call (it looks up
    the caller's source: ~50 ms with the graph's modules loaded)."""
    import importlib
    import inspect

    for name in modules:
        importlib.import_module(name)
    inspect.getframeinfo(sys._getframe(), context=0)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _fail(prog: str, message: str) -> int:
    print(f"{prog}: error: {message}", file=sys.stderr, flush=True)
    return EXIT_BAD_PARAMETER


def run_node(
    factory: Callable[[], ManagedNode],
    argv: Sequence[str] | None = None,
    *,
    prog: str | None = None,
    executor_factory: Callable[[], Any] | None = None,
    preload: Sequence[str] = (),
) -> int:
    """Init ROS from `argv` (default sys.argv), build the node, spin, shut down; exit status.

    - ROS_AUTOMATIC_DISCOVERY_RANGE defaults to LOCALHOST.
    - Bad parameters or input: one line on stderr, status 2, no traceback.
    - SIGINT / SIGTERM: the node's `on_stop` runs, then a clean shutdown, status 0; a second
      signal during shutdown falls back to the default action.
    - Arguments other than `--ros-args ...` are an error (status 2).
    - Started gated (lifetime.wait_for_start), the process joins its domain at once as a
      hidden placeholder node (PLACEHOLDER_PREFIX: no topic of the graph) and creates the
      node only once the parent says go; called off, it leaves the domain and exits 0.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    global _TIMELINE_NAME
    args = list(sys.argv if argv is None else argv)
    prog = prog or Path(args[0] if args else "node").name
    _TIMELINE_NAME = prog
    mark_start(prog)
    default_discovery_range()
    for i, arg in enumerate(args[:-1]):
        if arg == "--params-file" and not os.access(args[i + 1], os.R_OK):
            return _fail(prog, f"--params-file {args[i + 1]}: no such readable file")
    try:
        leftover = remove_ros_args(args=args)[1:]
    except Exception as exc:  # malformed --ros-args (bad -p syntax, bad params YAML)
        return _fail(prog, _first_line(exc))
    if leftover:
        return _fail(prog, f"unexpected argument '{leftover[0]}' (use --ros-args -p NAME:=VALUE)")

    _warm_up(preload)
    gated = is_gated()
    if not gated and not wait_for_start():
        return 0
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # malformed --ros-args, unreadable params file, ...
        return _fail(prog, _first_line(exc))
    placeholder = None
    if gated:
        # Join the domain now, as a hidden node with no topic of the graph (the launcher's
        # look at the domain ignores it): its participant is created and discovered while
        # the look runs, and the graph node below is only created once the look has passed.
        placeholder = rclpy.create_node(  # not the node's -r/-p (no use_sim_time: no /clock)
            f"{PLACEHOLDER_PREFIX}{os.getpid()}", enable_rosout=False,
            start_parameter_services=False, use_global_arguments=False)
        mark(prog, "joined the domain (a hidden placeholder node)")
        if not wait_for_start():  # called off: leave the domain, nothing of the graph made
            placeholder.destroy_node()
            rclpy.try_shutdown()
            return 0
    mark(prog, "released")

    stop_signal: list[int] = []

    def on_signal(signum: int, _frame: FrameType | None) -> None:
        stop_signal.append(signum)
        mark(prog, f"got {signal.Signals(signum).name}")
        # A second signal while shutting down gets the default behaviour (kill).
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    node: ManagedNode | None = None
    executor = None
    code = 0
    try:
        try:
            node = factory()
        except InputError as exc:
            return _fail(prog, str(exc))
        except Exception as exc:
            # rclpy raises on malformed overrides before our checks can run.
            from rclpy.exceptions import ParameterException

            if isinstance(exc, ParameterException):
                return _fail(prog, _first_line(exc))
            raise
        if placeholder is not None:  # the graph node holds the participant now
            placeholder.destroy_node()
            placeholder = None
        executor = executor_factory() if executor_factory else SingleThreadedExecutor()
        executor.add_node(node)
        mark(prog, "node ready")
        # spin_once with a timeout so Python signal handlers get to run while idle.
        while not stop_signal and node.exit_code is None and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_S)
        code = node.exit_code if node.exit_code is not None else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    except InputError as exc:
        code = _fail(prog, str(exc))
    finally:
        if node is not None:
            try:
                if rclpy.ok():
                    node.on_stop()
            except InputError as exc:  # e.g. a file it finishes could not be written
                code = code or _fail(prog, str(exc))
            except Exception as exc:  # never let last words hide the real status
                print(f"{prog}: warning: on_stop failed: {exc}", file=sys.stderr)
            if executor is not None:
                executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
        if placeholder is not None:
            placeholder.destroy_node()
        rclpy.try_shutdown()
        mark(prog, "left the domain (shut down)")
        for s, h in previous.items():
            signal.signal(s, h)
    return code
