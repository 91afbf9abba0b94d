"""Ctrl-C (SIGINT to the whole process group) or a signal to the main process alone ends
`experiment`, `calibrate` and `evolve` with one line naming what was kept and the command that
continues, exit 128 + signal, no traceback, no worker left, and every record whole; the
command the line names continues the job (issue 27 friction 4).

Each job is tiny (runs of SHORT_RUN_S simulated s) but has far more runs than it can do before
the signal, which is sent once it has recorded its first run; its continuation is cut short
(--trials 1, --max-runs 2, --generations 1) to finish within a few seconds.
"""

from __future__ import annotations

import contextlib
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from process_helpers import alive, descendants

from idiotypic_robot.paths import config_path

CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]
SHORT_RUN_S = 20.0
SHORTER = {"calibrate": ["--trials", "1"], "experiment": ["--max-runs", "2"],
           "evolve": ["--generations", "1"]}


def _files(tmp: Path, command: str) -> list[str]:
    """The job's file and the options of its first invocation."""
    if command == "experiment":
        doc = {"name": "long", "phi": 9.0,
               "defaults": {"world": "maze.yaml", "paratopes": ["P1"], "seeds": 40,
                            "timeout": SHORT_RUN_S},
               "groups": [{"id": "S1", "system": "S1"}]}
        extra: list[str] = []
    elif command == "calibrate":
        doc = yaml.safe_load(config_path("calibration", "paper-s1.yaml").read_text())
        doc.update(name="tiny", paratopes=["P1", "P2", "P3", "P4", "P5"],
                   seeds=[100, 101, 102, 103], runs_per_trial=20, timeout=SHORT_RUN_S)
        doc["search"]["prune"] = {"pruner": "none", "after_runs": [1], "startup_trials": 0}
        extra = ["--trials", "50"]
    else:
        doc = yaml.safe_load(config_path("evolution", "paratopes.yaml").read_text())
        doc["name"] = "tiny"
        doc["training"].update(seeds=[200, 201], timeout=SHORT_RUN_S)
        doc["ga"].update(population=4, generations=20, include=["P1"], elites=1, tournament=2)
        extra = []
    path = tmp / f"{command}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return [str(path), "--out", str(tmp / "out"), *extra]


def _results(out: Path) -> list[Path]:
    return sorted(out.rglob("results.jsonl")) if out.is_dir() else []


def _recorded(out: Path) -> int:
    return sum(len(p.read_text().splitlines()) for p in _results(out))


def _whole(out: Path) -> None:
    """Every record and checkpoint is complete JSON, every line ended."""
    for path in _results(out):
        text = path.read_text()
        assert not text or text.endswith("\n"), path
        ids = [json.loads(line)["run_id"] for line in text.splitlines()]
        assert len(ids) == len(set(ids)), path
    for path in sorted((out / "generations").glob("*.json")):
        json.loads(path.read_text())


def _stop(cmd: list[str], out: Path, how: str) -> tuple[int, str, set[int]]:
    """Start `cmd` in its own process group, signal it (`how`) once it has recorded a run;
    its exit status, stderr and the processes of it still running 30 s later."""
    ignore_sigint = how == "sigint"  # as a shell's background job starts it (`cmd &`)
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
        preexec_fn=(lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)) if ignore_sigint
        else None)
    everything: set[int] = set()
    try:
        deadline = time.monotonic() + 120
        while _recorded(out) < 1:
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline, "the job never got under way"
            everything |= descendants(proc.pid)
            time.sleep(0.05)
        everything |= descendants(proc.pid)
        assert everything, "no worker started"
        if how == "ctrl-c":
            os.killpg(proc.pid, signal.SIGINT)
        else:
            os.kill(proc.pid, signal.SIGINT if how == "sigint" else signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
        deadline = time.monotonic() + 30
        while alive(everything) and time.monotonic() < deadline:
            time.sleep(0.1)
        return proc.returncode, err, alive(everything)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
        for pid in alive(everything | descendants(proc.pid)):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)


def _closing_line(err: str, how: str) -> str:
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    name = "SIGTERM" if how == "sigterm" else "SIGINT"
    assert f"stopped by {name}: kept " in lines[0], lines[0]
    assert lines[0].split("continue with ", 1)[1].endswith(" --resume"), lines[0]
    return lines[0]


@pytest.mark.timeout(300)
@pytest.mark.parametrize("command", ["experiment", "calibrate", "evolve"])
def test_ctrl_c_ends_with_one_line_and_the_job_continues(tmp_path: Path, command: str) -> None:
    out = tmp_path / "out"
    args = _files(tmp_path, command)
    code, err, left = _stop([*CLI, command, *args, "--workers", "2", "--no-progress"], out,
                            "ctrl-c")
    assert code == 130, err
    assert not left, f"left running: {sorted(left)}"
    line = _closing_line(err, "ctrl-c")
    assert str(out) in line, line
    _whole(out)
    kept = _recorded(out)
    resume = shlex.split(line.split("continue with ", 1)[1])
    assert resume[:2] == ["idiotypic", command], line
    done = subprocess.run([*CLI, *resume[1:], *SHORTER[command], "--workers", "2",
                           "--no-progress"], capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    _whole(out)
    assert _recorded(out) > kept  # it went on from what was kept (nothing run twice: _whole)
    if command == "calibrate":  # the trials cut off were finished, their runs kept
        from idiotypic_robot.experiments.calibration.plan import load_plan
        from idiotypic_robot.experiments.calibration.search import open_study

        plan = load_plan(args[0])
        states = [t.state.name for t in open_study(plan, out, resume=True).get_trials()]
        assert states and "RUNNING" not in states, states
    if command == "evolve":
        assert (out / "generations" / "gen-0000.json").is_file()


@pytest.mark.timeout(300)
@pytest.mark.parametrize("command", ["experiment", "calibrate", "evolve"])
@pytest.mark.parametrize("how", ["sigint", "sigterm"])
def test_a_signal_to_the_main_process_alone_stops_it(tmp_path: Path, command: str,
                                                      how: str) -> None:
    """SIGINT to the job alone, though it was started with SIGINT ignored (a background job
    of a shell), and SIGTERM: the same one line."""
    out = tmp_path / "out"
    code, err, left = _stop([*CLI, command, *_files(tmp_path, command), "--workers", "2",
                             "--no-progress"], out, how)
    assert code == 128 + (signal.SIGINT if how == "sigint" else signal.SIGTERM), err
    assert not left, f"left running: {sorted(left)}"
    _closing_line(err, how)
    _whole(out)
