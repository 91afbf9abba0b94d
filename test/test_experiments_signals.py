"""`idiotypic experiment` and `idiotypic calibrate` stopped by SIGTERM, SIGINT or their own
death leave no worker behind."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]


def _descendants(pid: int) -> set[int]:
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


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":  # a zombie has exited (its parent just has not reaped it yet)
            alive.add(pid)
    return alive


def _protocol(tmp: Path) -> Path:
    doc = {"name": "long", "phi": 9.0,
           "defaults": {"world": "maze.yaml", "paratopes": ["P1"], "seeds": 40,
                        "timeout": 1200.0},
           "groups": [{"id": "S1", "system": "S1"}]}
    path = tmp / "long.yaml"
    path.write_text(json.dumps(doc))
    return path


def _command(tmp: Path, command: str) -> list[str]:
    """A long job of `command` on a pool of two workers."""
    out = str(tmp / "results")
    if command == "experiment":
        return [*CLI, "experiment", str(_protocol(tmp)), "--out", out, "--workers", "2",
                "--no-progress"]
    # the paper's calibration file: 20 S1 runs of up to 1200 s per trial
    return [*CLI, "calibrate", "paper-s1", "--out", out, "--trials", "1", "--workers", "2",
            "--no-progress"]


@pytest.mark.timeout(240)
@pytest.mark.parametrize("command", ["experiment", "calibrate"])
@pytest.mark.parametrize("how", ["SIGTERM", "SIGINT", "SIGKILL"])
def test_no_worker_is_left_behind(tmp_path: Path, how: str, command: str) -> None:
    everything: set[int] = set()
    proc = subprocess.Popen(_command(tmp_path, command), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        workers: set[int] = set()
        while len(workers) < 2:  # both pool workers started (spawned python processes)
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline, "the pool's workers never started"
            workers = {p for p in _descendants(proc.pid)
                       if b"multiprocessing" in Path(f"/proc/{p}/cmdline").read_bytes()}
            time.sleep(0.2)
        time.sleep(1.0)  # the workers are in their first runs
        everything = _descendants(proc.pid)
        os.kill(proc.pid, getattr(signal, how))
        proc.wait(timeout=60)
        _, err = proc.communicate(timeout=10)
        deadline = time.monotonic() + 30
        while _alive(everything) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = _alive(everything)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        for pid in _alive(everything | _descendants(proc.pid)):  # never leave any behind
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
    assert not left, f"left running after {how}: {sorted(left)}"
    if how == "SIGTERM":
        assert proc.returncode == 128 + signal.SIGTERM, err
        assert "stopped by SIGTERM" in err and "--resume" in err, err
    elif how == "SIGINT":
        assert proc.returncode == 130, err
    assert "Traceback" not in err, err
