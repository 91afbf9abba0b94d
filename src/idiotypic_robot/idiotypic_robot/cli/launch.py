"""`idiotypic launch`: run the node graph as separate OS processes (no ros2 launch here).

The sub-command (`register`, `launch`) starts sim_node, antigen_node and arbiter_node (and
recorder_node with --record, foxglove_node with --foxglove) through the process supervisor
of cli/supervisor.py (`ProcessGroup`), watches the run with the launcher's monitor and says
how it went.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from idiotypic_robot.cli import foxglove_options
from idiotypic_robot.cli.supervisor import (
    Outcome,
    ProcessGroup,
    ProcessSpec,
    describe_returncode,
    node_command,
)
from idiotypic_robot.discovery import default_discovery_range

GRAPH_NODES = ("sim_node", "antigen_node", "arbiter_node")
READY_TOPIC = "/launch/ready"  # the monitor's "connected" signal the sim waits for at tick 0
RECORDER_READY_TOPIC = "/launch/recorder_ready"  # monitor ready and every topic recorded
RECORDER = "recorder_node"
AUTO_BAG = "\0auto"  # --record without a value: bags/<world>-<system>-<time>.mcap
RECORDER_DRAIN = 10.0  # wall s the recorder may spend taking queued messages at the end
FINAL_GRACE = 3.0  # wall s to wait for the last messages after /run/status says the run ended
EXIT_RUN_FAILED = 1  # the run or its recording is not what was asked for (see the error line)


def register(subparsers: argparse._SubParsersAction) -> None:
    from idiotypic_robot.cli.argtypes import param_type
    from idiotypic_robot.cli.run import add_run_arguments

    parser = subparsers.add_parser(
        "launch",
        help="run the task through the ROS 2 node graph (sim, antigen, arbiter processes)",
        description="Start sim_node, antigen_node and arbiter_node as separate processes, "
        "end when /run/status says the run finished or timed out, print the same summary as "
        "`idiotypic run`. While it runs, stderr shows its progress (simulated time, real-time "
        "factor, room, doorways, stalls): one line updated in place on a terminal, else a "
        "line every progress_every simulated seconds (config/params/graph.yaml).",
    )
    add_run_arguments(parser)
    from idiotypic_robot.params import table

    rtf = table.default("real_time_factor", table.SIM_NODE)
    parser.add_argument("--lockstep", action="store_true",
                        help="the sim waits for the arbiter at every arbitration and learning "
                        "point: deterministic, same result as `idiotypic run`. It still runs "
                        f"at --real-time-factor ({rtf:g} by default, config/params/graph.yaml):"
                        " add --real-time-factor 0 to run as fast as the nodes answer")
    parser.add_argument("--sensor-rate", type=param_type("sensor_rate"), metavar="RATE",
                        help="sim_node's sensor_rate: tick (every tick) or, with --lockstep, "
                        "decision (sensor topics only at arbitration and learning ticks; "
                        "default from config/params/graph.yaml or --params)")
    parser.add_argument("--real-time-factor", type=param_type("real_time_factor"), metavar="X",
                        help="simulated s per wall s (1 = real time, 0 = as fast as possible; "
                        "default from config/params/graph.yaml)")
    from idiotypic_robot.cli.launch_guard import domain_id

    parser.add_argument("--domain-id", type=domain_id, metavar="N|auto",
                        help="ROS_DOMAIN_ID of the graph (default: the environment's); 'auto' "
                        "picks a free one. A domain where another graph's nodes or "
                        "publishers are seen is refused.")
    parser.add_argument("--record", nargs="?", const=AUTO_BAG, metavar="PATH",
                        help="record every topic to this MCAP file with recorder_node (default "
                        "bags/<world>-<system>-<time>.mcap when given without a value)")
    foxglove_options.add_argument(parser, "watch the run live")
    parser.set_defaults(func=launch)


def _resolved(path: str, what: str) -> str:
    from idiotypic_robot.errors import InputError

    p = Path(path).expanduser()
    if not p.is_file():
        raise InputError(f"{what} {path}: no such file")
    return str(p.resolve())


def _ros_value(value: Any) -> str:
    """A -p value that ROS parses back to exactly `value` (YAML scalar or flow list)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_ros_value(v) for v in value) + "]"
    return _yaml_string(str(value))


def ros_arguments(files: Sequence[str], overrides: Mapping[str, Any]) -> list[str]:
    """`--ros-args` of a node: the params files, then one -p per override."""
    out: list[str] = []
    for f in files:
        out += ["--params-file", f]
    for name, value in overrides.items():
        out += ["-p", f"{name}:={_ros_value(value)}"]
    return out


def node_overrides(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    """The -p values `idiotypic launch` gives each graph node (checked by preflight first)."""
    # Recording: the recorder passes the monitor's "ready" on once it records every topic.
    ready = RECORDER_READY_TOPIC if getattr(args, "record_path", None) else READY_TOPIC
    sim: dict[str, Any] = {"world": _resolved(args.world, "--world"), "seed": int(args.seed),
                           "lockstep": bool(args.lockstep), "ready_topic": ready,
                           "arbiter_id": args.arbiter_id}
    if args.timeout is not None:
        sim["timeout"] = float(args.timeout)
    if args.real_time_factor is not None:
        sim["real_time_factor"] = float(args.real_time_factor)
    if getattr(args, "sensor_rate", None):
        sim["sensor_rate"] = args.sensor_rate
    arbiter: dict[str, Any] = {"use_sim_time": True,
                               "paratope_file": _resolved(args.paratope, "--paratope"),
                               "arbiter_id": args.arbiter_id, "seed": int(args.seed)}
    if args.system:
        arbiter["system"] = args.system
    if args.idiotope:
        arbiter["idiotope"] = args.idiotope
    if args.weak:
        arbiter["learning"] = "weak"
    for key in ("k1", "b", "k2"):
        value = getattr(args, key)
        if value is not None:
            arbiter[key] = float(value)
    return {"sim_node": sim, "antigen_node": {"use_sim_time": True}, "arbiter_node": arbiter}


def params_files(args: argparse.Namespace) -> list[str]:
    return [_resolved(f, "--params") for f in args.params]


def graph_process_specs(args: argparse.Namespace) -> list[ProcessSpec]:
    """The three node processes with the arguments of `idiotypic launch`."""
    files = params_files(args)
    return [ProcessSpec(name, node_command(name, ros_args=ros_arguments(files, values)))
            for name, values in node_overrides(args).items()]


def _check_inputs(args: argparse.Namespace) -> None:
    """Bad input is reported before any process starts (one line, exit 2)."""
    import uuid

    from idiotypic_robot.core.config import network_params
    from idiotypic_robot.core.tables import read_paratope
    from idiotypic_robot.sim import load_world

    load_world(args.world)
    read_paratope(args.paratope)
    network_params(system=args.system, k1=args.k1, b=args.b, k2=args.k2, weak=args.weak,
                   idiotope=args.idiotope)
    # The identity the sim accepts /arbiter/state under (lockstep): this launch's arbiter only.
    args.arbiter_id = f"arbiter_node/{uuid.uuid4().hex[:12]}"
    from idiotypic_robot.errors import InputError
    from idiotypic_robot.params.table import SENSOR_EVERY_TICK

    rate = sensor_rate(args)
    if rate != SENSOR_EVERY_TICK and not args.lockstep:
        raise InputError(f"--sensor-rate {rate}: needs --lockstep")


def used_value(args: argparse.Namespace, name: str, node: str, given: Any) -> Any:
    """The value of parameter `name` that `node` runs with in this launch: the option's
    (`given`, unless None), else the last --params file that sets it, else the project's."""
    from idiotypic_robot.errors import InputError
    from idiotypic_robot.params import table
    from idiotypic_robot.params.files import read_section
    from idiotypic_robot.params.spec import ParameterError, check_value

    value, source = given, f"--{name.replace('_', '-')}"
    if value is None:
        value, source = table.default(name, node), "the project's params"
        for path in args.params:  # later files override earlier ones
            section = read_section(path, node)
            if name in section:
                value, source = section[name], f"--params {path}: {node}"
    try:
        return check_value(table.entry(name, node), value)
    except ParameterError as exc:
        raise InputError(f"{source}: {exc}") from None


def sensor_rate(args: argparse.Namespace) -> str:
    """sim_node's sensor_rate in this launch (what a recording's metadata says)."""
    from idiotypic_robot.params.table import SIM_NODE

    return str(used_value(args, "sensor_rate", SIM_NODE, getattr(args, "sensor_rate", None)))


def run_metadata(args: argparse.Namespace) -> dict[str, str]:
    """What a recording says about its run: the value used for every option, defaults and
    --params files resolved (strings, as MCAP metadata holds them)."""
    from idiotypic_robot.params.table import ARBITER_NODE, SIM_NODE
    from idiotypic_robot.sim import load_world

    def arbiter(name: str, given: Any) -> Any:
        return used_value(args, name, ARBITER_NODE, given)

    def sim(name: str, given: Any) -> Any:
        return used_value(args, name, SIM_NODE, given)

    return {
        "world": load_world(args.world).name, "world_file": _resolved(args.world, "--world"),
        "seed": str(args.seed), "system": arbiter("system", args.system),
        "weak": str(arbiter("learning", "weak" if args.weak else None) == "weak"),
        "idiotope": arbiter("idiotope", args.idiotope),
        "paratope_file": _resolved(args.paratope, "--paratope"),
        "lockstep": str(bool(args.lockstep)), "sensor_rate": sensor_rate(args),
        "timeout": repr(float(sim("timeout", args.timeout))),
        "real_time_factor": repr(float(sim("real_time_factor", args.real_time_factor))),
        "ros_domain_id": os.environ.get("ROS_DOMAIN_ID", "0") or "0",
        **{key: repr(float(arbiter(key, getattr(args, key)))) for key in ("k1", "b", "k2")},
    }


def prepare_record(args: argparse.Namespace) -> None:
    """Resolve `--record` to `args.record_path` and check it can be written (exit 2 if not)."""
    args.record_path = None
    if not getattr(args, "record", None):
        return
    from datetime import datetime

    from idiotypic_robot.bag.writer import check_output
    from idiotypic_robot.core.config import network_params
    from idiotypic_robot.sim import load_world

    path = args.record
    if path == AUTO_BAG:
        system = network_params(system=args.system, k1=args.k1, b=args.b, k2=args.k2,
                                weak=args.weak).system
        world = load_world(args.world).name
        path = f"bags/{world}-{system}-{datetime.now():%Y%m%d-%H%M%S}.mcap"
    args.record_path = str(check_output(path).resolve())


def _yaml_string(text: str) -> str:
    """A -p value that ROS parses as this exact string (single-quoted YAML scalar)."""
    return "'" + text.replace("'", "''") + "'"


def recorder_overrides(args: argparse.Namespace) -> dict[str, Any] | None:
    """recorder_node's -p values for `--record` (None without it)."""
    import json

    from idiotypic_robot.nodes.common import TOPICS

    if not getattr(args, "record_path", None):
        return None
    meta = run_metadata(args)
    return {"use_sim_time": True, "output": args.record_path, "wait_topics": sorted(TOPICS),
            "ready_input": READY_TOPIC, "ready_output": RECORDER_READY_TOPIC,
            "exclude": ["/parameter_events", READY_TOPIC, RECORDER_READY_TOPIC],
            "drain_time": RECORDER_DRAIN, "run_metadata": json.dumps(meta),
            # log time = simulated time of publication: a replay by log time moves as the run did
            "log_time": "publication"}


def recorder_specs(args: argparse.Namespace) -> list[ProcessSpec]:
    """recorder_node for `--record`: every topic, sim time, part of the sim's start gate."""
    values = recorder_overrides(args)
    if values is None:
        return []
    # The recorder gets no --params files: those are the graph nodes' parameters.
    return [ProcessSpec(RECORDER, node_command("recorder_node",
                                               ros_args=ros_arguments([], values)))]


def stop_recorder(group: ProcessGroup, timeout: float = RECORDER_DRAIN + 10.0) -> None:
    """SIGINT the recorder alone and wait for it to finalise the file while the graph's
    writers are still alive (so nothing they sent is lost before it is acknowledged)."""
    proc = group.procs.get(RECORDER)
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        group.log(f"[launch] {RECORDER} did not stop within {timeout:.0f} s", error=True)


def launch(args: argparse.Namespace) -> int:
    from idiotypic_robot.cli import launch_guard as guard
    from idiotypic_robot.sim.geometry import KERNELS_ENV, use_ray_kernels

    if not os.environ.get(KERNELS_ENV):  # the launcher only checks worlds: skip the numba load
        use_ray_kernels("numpy")
    if args.domain_id == "auto":  # the nodes are told their domain once it is chosen
        extra = checked_extra(args)
        lock = guard.use_domain(args.domain_id)
        try:
            return run_graph(args, start_group(args, extra))
        finally:
            lock.close()
    guard.set_domain(args.domain_id)
    extra = checked_extra(args)  # bad input: one line, exit 2, nothing started
    # The look at the domain runs (in a child) while the nodes start (imports, files) and the
    # launcher imports its monitor; the nodes wait at their start gate
    # (lifetime.wait_for_start): none joins the domain before the look has found it free.
    look = guard.start_look()
    group = None
    try:
        group = start_group(args, extra, gated=True)
        _import_monitor()
        guard.finish_look(look)
    except BaseException:
        look.cancel()
        if group is not None:
            group.call_off()
        raise
    group.release()
    return run_graph(args, group)


def checked_extra(args: argparse.Namespace) -> list[ProcessSpec]:
    """Every input checked (one line, exit 2, before any node could start); the extra
    processes of this launch (Foxglove)."""
    from idiotypic_robot.cli import launch_guard as guard

    _check_inputs(args)
    prepare_record(args)
    guard.check_node_parameters(params_files(args), node_overrides(args),
                                recorder_overrides(args))
    # Extra processes check their own inputs (a Foxglove port in use) before the domain check.
    extra = foxglove_options.launch_specs(args)
    default_discovery_range()
    return extra


def _import_monitor() -> None:
    """The launcher's own ROS modules, imported while the look runs (importing starts no ROS
    thread; the monitor is created once the nodes are released)."""
    import rclpy  # noqa: F401
    from nav_msgs.msg import Odometry  # noqa: F401

    import idiotypic_robot.nodes.graph_monitor  # noqa: F401
    from idiotypic_interfaces.msg import ArbiterState, RunStatus  # noqa: F401


def start_group(args: argparse.Namespace, extra: list[ProcessSpec] | None,
                gated: bool = False) -> ProcessGroup:
    """The node processes of this launch, started (all together)."""
    specs = graph_process_specs(args) + recorder_specs(args) + list(extra or [])
    group = ProcessGroup(specs, gated=gated)
    # Children are forked before any ROS thread exists in this process (see ProcessGroup).
    group.start()
    return group


def run_graph(args: argparse.Namespace, group: ProcessGroup) -> int:
    """With the nodes started: wait for the end of the run, stop them, say how it went."""
    from idiotypic_robot.cli.launch_guard import check_recording, current_domain
    from idiotypic_robot.cli.progress import for_group
    from idiotypic_robot.cli.run import report
    from idiotypic_robot.nodes.graph_monitor import GraphMonitor

    monitor: GraphMonitor | None = None
    outcome = Outcome("signal", signum=signal.SIGINT)
    try:
        monitor = GraphMonitor(args, ready_topic=READY_TOPIC)
        monitor.start()
        rtf = args.real_time_factor
        wall_limit = None
        if rtf is not None and rtf > 0 and args.timeout is not None:
            wall_limit = args.timeout / rtf + 60.0
        progress = for_group(group)

        def ended() -> bool:
            assert monitor is not None
            progress.update(monitor.status, time.monotonic())
            return monitor.ended()

        outcome = group.wait(until=ended, timeout=wall_limit)
        group.show_status("")
        if outcome.reason == "condition" and not monitor.foreign and \
                not monitor.wait_complete(FINAL_GRACE):
            group.log("[launch] warning: some /odom or /arbiter/state messages of the run "
                      "never reached the launcher; the summary is incomplete", error=True)
        if outcome.reason == "condition":
            stop_recorder(group)
    finally:
        if monitor is not None:
            monitor.stop_spinning()
        codes = group.stop()
    published = monitor.published() if monitor is not None else {}
    recording = check_recording(group.log, args.record_path, published)
    if outcome.reason in ("died", "signal", "timeout"):
        what = {
            "died": f"{outcome.describe()}; stopped the other nodes",
            "signal": f"{outcome.describe()}; stopped the nodes",
            "timeout": "no end of run reported within the wall-time limit",
        }[outcome.reason]
        group.log(f"[launch] {what}", error=True)
        if monitor is not None:
            monitor.close()
        return outcome.exit_status()
    assert monitor is not None
    error = (f"foreign publishers on the graph's topics (ROS_DOMAIN_ID {current_domain()}): "
             + "; ".join(monitor.foreign)) if monitor.foreign else monitor.status.error
    if error:
        group.log(f"[launch] error: the run is not valid: {error}", error=True)
        monitor.close()
        return EXIT_RUN_FAILED
    bad = {n: c for n, c in codes.items() if c not in (0, None)}
    summary = monitor.summary()
    monitor.close()
    state = "finished" if summary["finished"] else "timed out"
    print(f"launch: {state} at t = {summary['t']:.1f} s", file=sys.stderr)
    if recording:
        print(f"launch: recorded {args.record_path} ({recording} messages; every message the "
              "sim published is in it)", file=sys.stderr)
    if bad:
        group.log("[launch] nodes exited badly while stopping: " + ", ".join(
            f"{n} ({describe_returncode(c)})" for n, c in bad.items()), error=True)
    report(summary, args)  # prints the summary, then --save-paratope (exit 2 if it fails)
    return 0 if recording or not args.record_path else EXIT_RUN_FAILED
