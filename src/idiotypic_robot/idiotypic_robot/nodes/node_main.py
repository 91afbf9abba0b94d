"""A node process's main: `run_node` (ROS initialised from the command line, the start gate,
the node built, spun and shut down, one exit status) and `exit_process` (skip the
middleware's teardown once ROS is shut down). Every node of nodes/ runs through them; they
are imported from nodes/common.py, as before.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, NoReturn

from idiotypic_robot.discovery import default_discovery_range
from idiotypic_robot.errors import InputError
from idiotypic_robot.lifetime import is_gated, wait_for_start
from idiotypic_robot.timeline import mark, mark_start

if TYPE_CHECKING:
    from idiotypic_robot.nodes.common import ManagedNode

EXIT_BAD_PARAMETER = 2
PLACEHOLDER_PREFIX = "_idiotypic_starting_"  # a gated node's hidden name until it is let go


def exit_process(code: int) -> NoReturn:
    """End a `python -m` node process once `run_node` has shut ROS down (node destroyed,
    context shut down): skip the interpreter's teardown of the middleware (about 1 s)."""
    sys.stdout.flush()
    sys.stderr.flush()
    mark(Path(sys.argv[0]).name if _TIMELINE_NAME is None else _TIMELINE_NAME, "exit")
    os._exit(code)


_TIMELINE_NAME: str | None = None  # the node's name on a timeline (run_node sets it)


SPIN_S = 0.02  # wall s run_node's loop waits at most: a signal is handled this soon
# Wall s the middleware's teardown (executor, node, context; after on_stop, which finishes the
# node's own work) may take; it normally takes 10-70 ms. Past that the process prints every
# thread's stack and exits with its status: a teardown that hung once for the launcher's whole
# 5 s stop timeout, which then killed the node just as uncleanly.
TEARDOWN_S = 1.5


def _exit_if_stuck(prog: str, code: int) -> threading.Timer:
    """A timer that ends the process TEARDOWN_S from now (cancel it once torn down)."""
    def stuck() -> None:
        print(f"{prog}: warning: leaving the domain took over {TEARDOWN_S} s; exiting "
              "without it (stacks follow)", file=sys.stderr, flush=True)
        faulthandler.dump_traceback(file=sys.stderr, all_threads=True)
        mark(prog, "teardown stuck: exit")
        os._exit(code)

    timer = threading.Timer(TEARDOWN_S, stuck)
    timer.daemon = True
    timer.start()
    return timer


# The interfaces every rclpy node's own entities use (parameter services and events, rosout,
# the type description service): their type support is loaded by the node's first moments.
NODE_INTERFACES = ("rcl_interfaces.msg.ParameterEvent", "rcl_interfaces.msg.Log",
                   "rcl_interfaces.srv.DescribeParameters",
                   "type_description_interfaces.srv.GetTypeDescription")


def _warm_up(names: Sequence[str]) -> None:
    """Pay before the start gate what the node's first moments would pay after it: the
    modules its constructor imports (`names`: a module, or `module.Type` for a message or
    service type whose C type support is loaded too, as its first publisher, subscription
    or service would: 5-80 ms a package), those of NODE_INTERFACES, and inspect's map of
    modules by file, which rclpy's logger builds on a process's first log call (it looks up
    the caller's source: ~50 ms with the graph's modules loaded)."""
    import importlib
    import inspect

    from rclpy.type_support import check_for_type_support

    for name in (*names, *NODE_INTERFACES):
        module, _, last = name.rpartition(".")
        if last[:1].isupper():
            check_for_type_support(getattr(importlib.import_module(module), last))
        else:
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
        watchdog = _exit_if_stuck(prog, code)
        if node is not None:
            if executor is not None:
                executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
        if placeholder is not None:
            placeholder.destroy_node()
        rclpy.try_shutdown()
        watchdog.cancel()
        mark(prog, "left the domain (shut down)")
        for s, h in previous.items():
            signal.signal(s, h)
    return code
