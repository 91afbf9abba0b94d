"""`idiotypic launch`: run the node graph as separate OS processes (no ros2 launch here).

The sub-command (`register`, `launch`) starts sim_node, antigen_node and arbiter_node (and
recorder_node with --record, foxglove_node with --foxglove) through the process supervisor
of cli/supervisor.py (`ProcessGroup`), watches the run with the launcher's monitor and says
how it went. What each process is given (command lines, `-p` values, a recording's run
metadata) is cli/launch_nodes.py; the domain look and the checks, cli/launch_guard.py.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import time
from typing import Any

from idiotypic_robot.cli import foxglove_options
from idiotypic_robot.cli.launch_nodes import (
    AUTO_BAG,
    READY_TOPIC,
    RECORDER,
    RECORDER_DRAIN,
    graph_process_specs,
    node_overrides,
    params_files,
    prepare_record,
    recorder_overrides,
    recorder_specs,
    sensor_rate,
)
from idiotypic_robot.cli.supervisor import (
    Outcome,
    ProcessGroup,
    ProcessSpec,
    describe_returncode,
    wait_exits,
)
from idiotypic_robot.discovery import default_discovery_range
from idiotypic_robot.timeline import mark

LAUNCHER = "launch"  # the launcher's name on a --timeline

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
    parser.add_argument("--timeline", action="store_true",
                        help="developer aid: print on stderr, at the end, when each process of "
                        "the launch started, was ready, saw the others, ticked and exited "
                        "(seconds from the launcher's start; idiotypic_robot/timeline.py)")
    parser.set_defaults(func=launch, exit_at_once=True)  # as a program: cli/main.py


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


def stop_drains(group: ProcessGroup, timeout: float = RECORDER_DRAIN + 10.0) -> None:
    """SIGINT the recorder and the Foxglove bridge alone and wait for them to take what is
    queued (the file finalised, the clients sent their messages) while the graph's writers are
    still alive (so nothing they sent is lost before it is acknowledged)."""
    from idiotypic_robot.cli.foxglove_options import BRIDGE

    procs = {name: group.procs.get(name) for name in (RECORDER, BRIDGE)}
    running = {name: p for name, p in procs.items() if p is not None and p.poll() is None}
    for proc in running.values():
        proc.send_signal(signal.SIGINT)
    still = wait_exits(list(running.values()), timeout)
    for name in (n for n, p in running.items() if p in still):
        group.log(f"[launch] {name} did not stop within {timeout:.0f} s", error=True)


def launch(args: argparse.Namespace) -> int:
    """The sub-command; with --timeline, the launch's timeline printed as it returns."""
    from idiotypic_robot import timeline

    own = None
    if getattr(args, "timeline", False) and not timeline.enabled():
        import tempfile

        fd, own = tempfile.mkstemp(prefix="idiotypic-timeline-", suffix=".tsv")
        os.close(fd)
        os.environ[timeline.TIMELINE_ENV] = own  # the children inherit it
    timeline.mark_start(LAUNCHER, "launch entered (options parsed)")
    try:
        return _launch(args)
    finally:
        mark(LAUNCHER, "returns")
        if own is not None:
            timeline.print_file(own, LAUNCHER)
            os.environ.pop(timeline.TIMELINE_ENV, None)
            with contextlib.suppress(OSError):
                os.unlink(own)


def _launch(args: argparse.Namespace) -> int:
    from idiotypic_robot.cli import launch_guard as guard
    from idiotypic_robot.sim.sensors.raycast import KERNELS_ENV, use_ray_kernels

    if not os.environ.get(KERNELS_ENV):  # the launcher only checks worlds: skip the numba load
        use_ray_kernels("numpy")
    default_discovery_range()  # for the look, the nodes and every child: on this machine
    if args.domain_id == "auto":  # the nodes are told their domain once it is chosen
        extra = checked_extra(args)
        lock = guard.use_domain(args.domain_id)
        try:
            return run_graph(args, start_group(args, extra))
        finally:
            lock.close()
    guard.set_domain(args.domain_id)
    # The look at the domain starts first (in this process: its window is the longest wait
    # of a start), as a hidden probe; the monitor's modules are imported and the inputs
    # are checked while it looks (bad input is one line, exit 2, before any node started).
    # The nodes then start gated (lifetime.wait_for_start): they import and join the domain
    # as hidden placeholders, and none creates its graph node before the look has found the
    # domain free.
    look = guard.start_look()
    mark(LAUNCHER, "look joined the domain")
    group = None
    try:
        _import_monitor(bool(getattr(args, "record", None)))
        mark(LAUNCHER, "monitor's modules imported")
        extra = checked_extra(args)
        mark(LAUNCHER, "inputs checked")
        group = start_group(args, extra, gated=True)
        mark(LAUNCHER, "nodes started (gated)")
        guard.finish_look(look)
        mark(LAUNCHER, "look done: the domain is free")
    except BaseException:
        look.cancel()
        if group is not None:
            group.call_off()
        raise
    group.release()
    mark(LAUNCHER, "nodes released")
    return run_graph(args, group, look.context)


def checked_extra(args: argparse.Namespace) -> list[ProcessSpec]:
    """Every input checked (one line, exit 2, before any node could start); the extra
    processes of this launch (Foxglove)."""
    from idiotypic_robot.cli import launch_guard as guard

    _check_inputs(args)
    prepare_record(args)
    guard.check_node_parameters(params_files(args), node_overrides(args),
                                recorder_overrides(args))
    # Extra processes check their own inputs (a Foxglove port in use) before the domain check.
    return foxglove_options.launch_specs(args)


def _import_monitor(recording: bool) -> None:
    """The launcher's own ROS modules, imported while the look runs (importing starts no ROS
    thread; the monitor is created once the nodes are released), and with --record the bag
    check's (else about 25 ms of the launch's end)."""
    import rclpy  # noqa: F401
    from nav_msgs.msg import Odometry  # noqa: F401

    import idiotypic_robot.nodes.graph_monitor
    from idiotypic_interfaces.msg import ArbiterState, RunStatus  # noqa: F401

    if recording:
        import idiotypic_robot.bag.verify  # noqa: F401


def start_group(args: argparse.Namespace, extra: list[ProcessSpec] | None,
                gated: bool = False) -> ProcessGroup:
    """The node processes of this launch, started (all together)."""
    specs = graph_process_specs(args) + recorder_specs(args) + list(extra or [])
    group = ProcessGroup(specs, gated=gated)
    # Ungated, they are forked before any ROS thread exists in this process; gated, they arm
    # themselves to die with it (see ProcessGroup.start).
    group.start()
    return group


def run_graph(args: argparse.Namespace, group: ProcessGroup, context: Any = None) -> int:
    """With the nodes started: wait for the end of the run, stop them, say how it went.
    `context`: the look's rclpy context, for the monitor (None: a new one)."""
    from idiotypic_robot.cli.launch_guard import check_recording, current_domain
    from idiotypic_robot.cli.progress import for_group
    from idiotypic_robot.cli.run import report
    from idiotypic_robot.nodes.graph_monitor import GraphMonitor

    monitor: GraphMonitor | None = None
    outcome = Outcome("signal", signum=signal.SIGINT)
    try:
        monitor = GraphMonitor(args, ready_topic=READY_TOPIC, context=context)
        monitor.start()
        mark(LAUNCHER, "monitor joined the domain")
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
        mark(LAUNCHER, f"run ended ({outcome.describe()})")
        group.show_status("")
        if outcome.reason == "condition" and not monitor.foreign and \
                not monitor.wait_complete(FINAL_GRACE):
            group.log("[launch] warning: some /odom or /arbiter/state messages of the run "
                      "never reached the launcher; the summary is incomplete", error=True)
        mark(LAUNCHER, "every message of the run in")
        if outcome.reason == "condition":
            stop_drains(group)
            mark(LAUNCHER, "drains done")
    finally:
        if monitor is not None:  # it stops spinning while the nodes stop, not before
            monitor.request_stop()
        codes = group.stop()
        mark(LAUNCHER, "nodes stopped")
        if monitor is not None:
            monitor.stop_spinning()
    published = monitor.published() if monitor is not None else {}
    recording = check_recording(group.log, args.record_path, published)
    mark(LAUNCHER, "recording checked")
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
    mark(LAUNCHER, "monitor closed")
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
