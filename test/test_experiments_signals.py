"""`idiotypic experiment` and `idiotypic calibrate` stopped by SIGTERM, SIGINT or their own
death leave no worker behind."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from process_helpers import pool_workers, stop_when

CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]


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
    proc = subprocess.Popen(_command(tmp_path, command), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    started: list[float] = []

    def ready() -> bool:  # both pool workers have been in their first runs for a second
        if not started and len(pool_workers(proc.pid)) >= 2:
            started.append(time.monotonic())
        return bool(started) and time.monotonic() - started[0] > 1.0

    left, err = stop_when(proc, ready, how)
    assert not left, f"left running after {how}: {sorted(left)}"
    if how == "SIGTERM":
        assert proc.returncode == 128 + signal.SIGTERM, err
        assert "stopped by SIGTERM" in err and "--resume" in err, err
    elif how == "SIGINT":
        assert proc.returncode == 130, err
    assert "Traceback" not in err, err
