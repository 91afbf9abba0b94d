"""Gated children of a parent that has threads (the launcher's look runs before its nodes are
started): no code runs between fork and exec, so each child arms itself to die with its parent
(lifetime.PARENT_ENV) and gets its own process group from the kernel."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from idiotypic_robot.lifetime import PARENT_ENV

# Passes its gate, says so, then runs until killed (a node after its release).
RELEASED_CHILD = textwrap.dedent(
    """
    import os, sys, time
    from idiotypic_robot.lifetime import PARENT_ENV, wait_for_start
    print("up", os.getpid(), os.getpgid(0), PARENT_ENV in os.environ, flush=True)
    if wait_for_start():
        print("went", flush=True)
        time.sleep(600)
    """
)

# A parent with a thread running (as the look's ROS threads) that starts a gated group,
# releases it once both children are up and then waits to be killed.
THREADED_PARENT = textwrap.dedent(
    """
    import io, sys, threading, time
    from idiotypic_robot.cli.supervisor import ProcessGroup, ProcessSpec
    threading.Thread(target=time.sleep, args=(600,), daemon=True).start()
    out = io.StringIO()
    specs = [ProcessSpec(n, [sys.executable, sys.argv[1]]) for n in ("a", "b")]
    group = ProcessGroup(specs, stdout=out, stderr=sys.stderr, gated=True)
    group.start()
    while out.getvalue().count(" up ") < 2:
        time.sleep(0.01)
    group.release()
    while out.getvalue().count("went") < 2:
        time.sleep(0.01)
    print(out.getvalue(), end="", flush=True)
    print("pids", *[p.pid for p in group.procs.values()], flush=True)
    time.sleep(600)
    """
)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_released_gated_children_die_with_a_killed_threaded_parent(tmp_path: Path) -> None:
    child, parent = tmp_path / "child.py", tmp_path / "parent.py"
    child.write_text(RELEASED_CHILD)
    parent.write_text(THREADED_PARENT)
    proc = subprocess.Popen([sys.executable, str(parent), str(child)], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    try:
        assert proc.stdout is not None
        lines = []
        while not lines or not lines[-1].startswith("pids"):
            line = proc.stdout.readline()
            assert line, f"the parent ended early: {lines}"
            lines.append(line.strip())
        pids = [int(p) for p in lines[-1].split()[1:]]
        ups = [ln.split() for ln in lines if " up " in f" {ln} "]
        # Own process group each; the variable taken out of the child's environment.
        assert sorted((int(u[2]), int(u[3])) for u in ups) == sorted((p, p) for p in pids)
        assert all(u[4] == "False" for u in ups)
        assert all(_alive(p) for p in pids)
    finally:
        proc.kill()
        proc.wait(timeout=10)
    deadline = time.monotonic() + 10
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(p) for p in pids), "a released child outlived its killed parent"


def test_a_child_whose_named_parent_is_gone_ends_at_once() -> None:
    # The parent named is not this child's parent (it died and the child was re-parented).
    env = {**os.environ, PARENT_ENV: str(os.getpid() + 999_999)}
    out = subprocess.run([sys.executable, "-c", "import idiotypic_robot; print('ran on')"],
                         capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode == 128 + signal.SIGTERM
    assert "ran on" not in out.stdout


def test_a_child_of_its_named_parent_runs_on_and_its_own_children_are_not_armed() -> None:
    code = ("import os, idiotypic_robot\n"
            f"print('ran on', {PARENT_ENV!r} in os.environ)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, PARENT_ENV: str(os.getpid())}, timeout=60)
    assert out.returncode == 0
    assert out.stdout.split() == ["ran", "on", "False"]
