"""Chaos, on this machine only (every address 127.0.0.1) and bounded in time:

- a real `dask scheduler` with two `dask worker` processes runs a small protocol while one
  worker is SIGKILLed: the protocol completes, every run is recorded once, and the results are
  those of an uninterrupted run;
- `idiotypic calibrate` SIGKILLed mid-trial, then `--resume`: the same study (trials, values,
  distances) as an uninterrupted one;
- a recording launch whose recorder and then sim are SIGKILLed mid-run: `bag info` reads the
  bag up to its last intact record and what `bag recover` writes plays back with `bag play`.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from process_helpers import stop_when
from search_helpers import calibration_doc, write_yaml
from test_launch_reliability import RUN, Launch, _wait_for_sim_time

from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.cli.main import main as cli_main
from idiotypic_robot.experiments.store import read_records

BIN = Path(sys.executable).parent
CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]
HOST = "127.0.0.1"
DASK_RUNS = 8  # S3 in Maze World, seeds 0-7
DASK_RUN_S = 60.0  # simulated s a run (about half a second of wall time)
# Simulated s a calibration run: long enough that trial 0's 20 runs outlast the 0.1 s poll that
# kills it mid-trial (at 4 s a whole trial took 0.35 s and once ended between two polls).
CALIBRATION_RUN_S = 600.0
# Each test takes well under a minute on an idle machine; the limits leave room for a loaded
# one (a slow step is still bounded, and a hang fails).
LIMIT_S = 240.0
VOLATILE = ("worker", "elapsed_s", "recorded_at")  # what differs between two runs of a spec


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def _wait(cond, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


@contextlib.contextmanager
def dask_cluster(tmp: Path, workers: int) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """`dask scheduler` and `workers` x `dask worker` (one thread, no nanny: a killed worker
    stays dead) on 127.0.0.1; every process is killed at the end."""
    import distributed

    address = f"tcp://{HOST}:{_free_port()}"
    common = {"stdout": subprocess.DEVNULL, "start_new_session": True}
    procs = []
    log = open(tmp / "dask.log", "w")  # noqa: SIM115 - closed below
    try:
        procs.append(subprocess.Popen(
            [str(BIN / "dask"), "scheduler", "--host", HOST, "--port", address.rsplit(":", 1)[1],
             "--no-dashboard"], stderr=log, **common))
        for i in range(workers):
            procs.append(subprocess.Popen(
                [str(BIN / "dask"), "worker", address, "--host", HOST, "--nthreads", "1",
                 "--no-nanny", "--no-dashboard", "--name", f"w{i}", "--local-directory",
                 str(tmp / f"w{i}")], stderr=log, **common))
        with distributed.Client(address, timeout=60, set_as_default=False) as client:
            client.wait_for_workers(workers, timeout=60)
        yield address, procs[1:]
    finally:
        for proc in procs:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        log.close()


def _results(folder: Path) -> list[dict]:
    path = folder / "results.jsonl"
    return [json.loads(x) for x in path.read_text().splitlines()] if path.is_file() else []


def _comparable(record: dict) -> dict:
    return {k: v for k, v in record.items() if k not in VOLATILE}


@pytest.mark.timeout(600)
def test_dask_worker_killed_mid_protocol(tmp_path: Path) -> None:
    doc = {"name": "chaos", "phi": 9.0, "groups": [
        {"id": "S3", "system": "S3", "world": "maze.yaml", "paratopes": ["P1"],
         "seeds": DASK_RUNS, "timeout": DASK_RUN_S}]}
    protocol = write_yaml(tmp_path, "chaos.yaml", doc)
    straight = tmp_path / "straight"
    assert cli_main(["experiment", str(protocol), "--out", str(straight), "--workers", "2",
                     "--no-progress"]) == 0
    out = tmp_path / "killed"
    with dask_cluster(tmp_path, 2) as (address, workers):
        victim = workers[0]
        proc = subprocess.Popen([*CLI, "experiment", str(protocol), "--out", str(out),
                                 "--scheduler", address, "--no-progress"],
                                stderr=subprocess.PIPE, text=True, start_new_session=True)
        try:
            # the victim has finished a run and holds its next one when it is killed
            _wait(lambda: any(r["worker"].endswith(f":{victim.pid}") for r in _results(out)),
                  LIMIT_S, "a run on the victim worker")
            os.kill(victim.pid, signal.SIGKILL)
            recorded_at_kill = len(_results(out))
            _, err = proc.communicate(timeout=LIMIT_S)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    assert proc.returncode == 0, err
    records = _results(out)
    ids = [r["run_id"] for r in records]
    assert len(ids) == len(set(ids)) == DASK_RUNS  # every run recorded exactly once
    assert recorded_at_kill < DASK_RUNS  # runs were left when the worker died
    survivor = [r for r in records[recorded_at_kill:] if not r["worker"].endswith(
        f":{victim.pid}")]
    assert survivor, "the runs after the kill ran on the other worker"
    reference = {r["run_id"]: _comparable(r) for r in _results(straight)}
    assert {r["run_id"]: _comparable(r) for r in records} == reference


def _study(out: Path) -> list[tuple]:
    """The study in OUT/study.db: each trial's number, state, parameters, distance, values
    and per-target rows."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.load_study(study_name=None, storage=f"sqlite:///{out / 'study.db'}")
    return [(t.number, t.state.name, t.params, t.value, t.user_attrs.get("values"),
             t.user_attrs.get("targets")) for t in study.get_trials()]


@pytest.mark.timeout(600)
def test_calibrate_killed_mid_trial_resumes_to_the_same_study(tmp_path: Path) -> None:
    path = write_yaml(tmp_path, "tiny.yaml", calibration_doc(timeout=CALIBRATION_RUN_S,
                                                             trials=2))
    cmd = [*CLI, "calibrate", str(path), "--workers", "2", "--no-progress"]
    straight = tmp_path / "straight"
    assert cli_main([*cmd[len(CLI):], "--out", str(straight)]) == 0
    out = tmp_path / "killed"
    first = out / "trials" / "trial-0000"
    proc = subprocess.Popen([*cmd, "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    left, _ = stop_when(proc, lambda: len(_results(first)) >= 3, "SIGKILL", LIMIT_S)
    assert not left, f"left running after SIGKILL: {sorted(left)}"
    cut = len(read_records(first))
    print(f"killed with {cut} of trial 0's 20 runs recorded")
    assert 3 <= cut < 20, cut  # killed mid-trial: some of trial 0's runs are recorded
    assert [state for _, state, *_ in _study(out)] == ["RUNNING"]
    resumed = subprocess.run([*cmd, "--out", str(out), "--resume"], capture_output=True,
                             text=True, timeout=LIMIT_S)
    assert resumed.returncode == 0, resumed.stderr
    assert _study(out) == _study(straight)
    ids = [r["run_id"] for r in _results(first)]
    assert len(ids) == len(set(ids)) == 20  # the runs kept were not run again


@pytest.mark.ros
@pytest.mark.timeout(600)
def test_recorder_then_sim_killed_mid_run(ros_env: dict[str, str], tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "killed.mcap"
    launch = Launch([*RUN, "--lockstep", "--real-time-factor", "1", "--timeout", "120",
                     "--record", str(bag)], ros_env)
    recorder, sim = launch.child("recorder_node"), launch.child("sim_node")
    _wait_for_sim_time(launch, 4.0, 120)
    # Back to back: the launcher stops the other nodes once it sees the recorder gone, so
    # a pause here would let the sim end cleanly instead of being killed.
    os.kill(recorder, signal.SIGKILL)
    os.kill(sim, signal.SIGKILL)
    code, _out, log = launch.finish(timeout=90)
    assert code != 0, log[-3000:]
    assert "launch: recorded" not in log

    assert cli_main(["bag", "info", str(bag)]) == 0
    out, err = capsys.readouterr()
    assert "warning: " in err and "Traceback" not in err, err
    count = int(next(ln for ln in out.splitlines() if ln.startswith("Messages:")).split()[1])
    assert count > 0, out

    fixed = tmp_path / "fixed.mcap"
    assert cli_main(["bag", "recover", str(bag), "-o", str(fixed)]) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith(f"recovered {count} messages"), line  # all that info read
    assert cli_main(["bag", "info", str(fixed)]) == 0
    out, err = capsys.readouterr()
    assert "warning" not in err and f"Messages:          {count}" in out, (out, err)
    play = subprocess.run([str(BIN / "idiotypic"), "bag", "play", str(fixed), "--rate", "10",
                           "--no-progress", "--delay", "0.2"], env=ros_env,
                          capture_output=True, text=True, timeout=120)
    assert play.returncode == 0, play.stderr
    with BagReader(fixed) as reader:
        per_topic = {name: t.count for name, t in reader.info().topics.items()}
    skipped = {ln.split()[5].rstrip(":") for ln in play.stderr.splitlines()
               if ln.startswith("idiotypic bag play: not playing ")}  # types not installed
    assert skipped <= {"/tf", "/tf_static"}, play.stderr
    playable = sum(n for name, n in per_topic.items() if name not in skipped)
    assert f"published {playable} messages" in play.stderr, play.stderr
