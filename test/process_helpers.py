"""Stopping a job that runs a worker pool, and what is left of it afterwards (Linux /proc)."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path


def descendants(pid: int) -> set[int]:
    """Every process below `pid` (children, their children, ...)."""
    out: set[int] = set()
    todo = [pid]
    while todo:
        p = todo.pop()
        path = Path(f"/proc/{p}/task/{p}/children")
        try:
            kids = [int(c) for c in path.read_text().split()]
        except OSError:
            continue
        out.update(kids)
        todo.extend(kids)
    return out


def alive(pids: set[int]) -> set[int]:
    found = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":  # a zombie has exited (its parent just has not reaped it yet)
            found.add(pid)
    return found


def pool_workers(pid: int) -> set[int]:
    """The multiprocessing workers below `pid`."""
    return {p for p in descendants(pid)
            if b"multiprocessing" in Path(f"/proc/{p}/cmdline").read_bytes()}


def stop_when(proc: subprocess.Popen, ready: Callable[[], bool], how: str,
              timeout: float = 120.0) -> tuple[set[int], str]:
    """Once `ready()` holds, send signal `how` to `proc` (started with start_new_session) and
    wait for it: the processes that were below it and still run 30 s later, and its stderr.
    Whatever happens, nothing of it is left running."""
    everything: set[int] = set()
    try:
        deadline = time.monotonic() + timeout
        while not ready():
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline, "the job never got under way"
            everything |= descendants(proc.pid)
            time.sleep(0.1)
        everything |= descendants(proc.pid)
        os.kill(proc.pid, getattr(signal, how))
        _, err = proc.communicate(timeout=60)
        deadline = time.monotonic() + 30
        while alive(everything) and time.monotonic() < deadline:
            time.sleep(0.1)
        return alive(everything), err or ""
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        for pid in alive(everything | descendants(proc.pid)):  # never leave any behind
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)


def terminate(proc: subprocess.Popen, timeout: float) -> None:
    """SIGTERM, then SIGKILL if it has not exited within `timeout` s; its pipes drained."""
    proc.terminate()
    try:
        proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
