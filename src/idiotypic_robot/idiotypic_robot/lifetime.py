"""Child processes that never outlive their parent.

`die_with_parent()` runs in a child (a launched node before exec, a worker of an experiment's
process pool): on Linux the kernel sends it `signum` when its parent dies
(prctl PR_SET_PDEATHSIG); elsewhere a daemon thread checks the parent pid every
`PARENT_POLL_S` and exits the process when it changes. Either way a parent killed with SIGKILL
leaves no orphan behind. A parent that forks while it has threads cannot run code in the child
before exec (preexec_fn is unsafe then): it names itself in `PARENT_ENV` and the child arms
itself as it imports this package (`arm_from_environment`); one that died meanwhile is seen
then (the child's parent is no longer the one named) and the child ends at once.

A child may also be started gated (`START_GATE_ENV`=stdin): it does what may be done before
the parent says go (imports, reading files; a node also joins its domain under a hidden
placeholder name, nodes/common.run_node) and then `wait_for_start()` blocks on its stdin until
the parent writes a line (go) or closes it (the start is called off). `idiotypic launch`
starts its nodes so while it checks their ROS domain: none creates its graph node (its name,
its topics) before the check has passed.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time

PR_SET_PDEATHSIG = 1  # linux/prctl.h
PARENT_POLL_S = 1.0
PARENT_ENV = "IDIOTYPIC_DIE_WITH"  # the pid a child must not outlive (it arms itself)
START_GATE_ENV = "IDIOTYPIC_START_GATE"
GATE_STDIN = "stdin"  # the gate's one kind: a line on stdin


def is_gated() -> bool:
    """Whether this process was started gated (its gate not yet passed)."""
    return os.environ.get(START_GATE_ENV) == GATE_STDIN


def wait_for_start() -> bool:
    """In a gated child: block until the parent says go (True) or calls the start off (False:
    stdin closed without a line). Not gated: True at once. The gate is not inherited."""
    if os.environ.pop(START_GATE_ENV, None) != GATE_STDIN:
        return True
    try:
        line = sys.stdin.readline()
    except (OSError, ValueError):
        return False
    return bool(line.strip())


def die_with_parent(parent: int | None = None, signum: int = signal.SIGTERM,
                    watchdog: bool = True) -> None:
    """Make this process end when its parent does (pid `parent`, default the current one).

    In a child between fork and exec (preexec_fn) pass watchdog=False: no thread may start.
    """
    parent = os.getppid() if parent is None else parent
    armed = False
    if sys.platform.startswith("linux"):
        import ctypes  # here: every process imports this module (the package's __init__)

        with contextlib.suppress(Exception):
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(PR_SET_PDEATHSIG, int(signum), 0, 0, 0) == 0
    if os.getppid() != parent:  # the parent died before we were armed
        os._exit(128 + int(signum))
    if not armed and watchdog:
        threading.Thread(target=_watch, args=(parent, signum), daemon=True,
                         name="parent-watchdog").start()


def arm_from_environment() -> None:
    """In a child started with `PARENT_ENV`: die with that parent (see the module docstring).
    The variable is removed, so the child's own children do not inherit it."""
    value = os.environ.pop(PARENT_ENV, "")
    if value.isdigit():
        die_with_parent(int(value))


def _watch(parent: int, signum: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(128 + int(signum))
