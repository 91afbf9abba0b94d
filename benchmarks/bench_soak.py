"""Soak: recorded lockstep launches back to back while an experiment keeps another core busy.

Each launch is `idiotypic launch --lockstep --real-time-factor 0 --record BAG --json` of S3 in
Maze World with P1, seed i (i = 0, 1, ...), SIM_S simulated seconds, on a free ROS domain
(`--domain-id auto`). Meanwhile `idiotypic experiment --workers 1` runs long headless runs in
the background (started again whenever it has finished all its runs, so the other core stays
busy however fast the runs end; stopped with SIGTERM at the end). Reported:
- failures: launches that exited non-zero (target 0);
- bags complete: recordings read whole, with a summary section (target: every launch);
- summaries equal to headless: the launch's summary equals `run_headless` of the same run
  (every key but the trajectory; the trajectory's length and antibodies, poses to 1e-4);
- the launches' wall times: min, median, p90, max.

Run: .venv/bin/python -m benchmarks soak [--launches N] [--sim-s S]   (defaults 50, 60)
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from idiotypic_robot.argparsing import Parser
from idiotypic_robot.lifetime import die_with_parent
from idiotypic_robot.paths import config_path, world_path

LAUNCHES = 50
SIM_S = 60.0
CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]
LOAD_RUNS = 400  # background runs: more than the soak outlasts
LOAD_RUN_S = 600.0
POSE_TOLERANCE = 1.01e-4  # the 4 decimals kept; yaw goes through a quaternion


def _options(argv: list[str]) -> argparse.Namespace:
    p = Parser(prog="python -m benchmarks soak")
    p.add_argument("--launches", type=int, default=LAUNCHES, metavar="N")
    p.add_argument("--sim-s", type=float, default=SIM_S, metavar="S",
                   help="simulated seconds of each launch")
    args = p.parse_args(argv)
    if args.launches < 1 or args.sim_s <= 0:
        p.error("--launches must be >= 1 and --sim-s > 0")
    return args


def _run_args(seed: int, sim_s: float) -> list[str]:
    return ["--world", str(world_path("maze.yaml")), "--system", "S3", "--paratope",
            str(config_path("paratope", "P1.csv")), "--seed", str(seed), "--timeout",
            repr(sim_s), "--json"]


def _headless(seed: int, sim_s: float) -> dict[str, Any]:
    from idiotypic_robot.headless.runner import run_headless

    return run_headless({"world": str(world_path("maze.yaml")), "system": "S3",
                         "paratope": str(config_path("paratope", "P1.csv")), "seed": seed,
                         "timeout": sim_s})


def same_as_headless(graph: dict[str, Any], headless: dict[str, Any]) -> bool:
    """The lockstep graph's summary is the headless run's (see the module docstring)."""
    rest = {k: v for k, v in graph.items() if k != "trajectory"}
    if rest != {k: v for k, v in headless.items() if k != "trajectory"}:
        return False
    a, b = graph["trajectory"], headless["trajectory"]
    return len(a) == len(b) and all(
        g[0] == h[0] and g[4] == h[4] and all(abs(x - y) <= POSE_TOLERANCE
                                              for x, y in zip(g[1:4], h[1:4], strict=True))
        for g, h in zip(a, b, strict=True))


def bag_complete(bag: Path) -> bool:
    """Whether a recording is whole: read to its summary (an unreadable one is not)."""
    from idiotypic_robot.bag.reader import BagReader
    from idiotypic_robot.errors import InputError

    try:
        with BagReader(bag) as reader:
            return bool(reader.info().recovery.complete)
    except InputError:
        return False


def _start_load(folder: Path, env: dict[str, str], n: int = 0) -> subprocess.Popen:
    doc = {"name": "soak-load", "phi": 9.0, "groups": [
        {"id": "load", "system": "S3", "world": "maze.yaml", "paratopes": ["P1"],
         "seeds": LOAD_RUNS, "timeout": LOAD_RUN_S}]}
    protocol = folder / "load.yaml"
    protocol.write_text(json.dumps(doc))
    return subprocess.Popen([*CLI, "experiment", str(protocol), "--out", str(folder / f"load{n}"),
                             "--workers", "1", "--no-progress"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            preexec_fn=lambda: die_with_parent(watchdog=False))  # killed with us


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def soak(launches: int, sim_s: float) -> dict[str, Any]:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    failures, complete, equal, walls = 0, 0, 0, []
    notes: list[str] = []
    restarts, load_failures = 0, 0
    with tempfile.TemporaryDirectory(prefix="idiotypic-soak-") as tmp:
        folder = Path(tmp)
        load = _start_load(folder, env)
        try:
            for i in range(launches):
                if load.poll() is not None:  # finished its runs (or failed): keep the core busy
                    load_failures += load.returncode != 0
                    restarts += 1
                    load = _start_load(folder, env, restarts)
                bag = folder / f"run-{i}.mcap"
                started = time.monotonic()
                proc = subprocess.run([*CLI, "launch", *_run_args(i, sim_s), "--lockstep",
                                       "--real-time-factor", "0", "--domain-id", "auto",
                                       "--record", str(bag)], env=env, capture_output=True,
                                      text=True, timeout=sim_s + 300)
                walls.append(time.monotonic() - started)
                ok = proc.returncode == 0
                failures += not ok
                whole = bag.is_file() and bag_complete(bag)
                complete += whole
                lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
                same = bool(lines) and same_as_headless(json.loads(lines[-1]),
                                                               _headless(i, sim_s))
                equal += same
                if not (ok and whole and same):
                    tail = proc.stderr.strip().splitlines()[-1:] or [""]
                    notes.append(f"launch {i}: exit {proc.returncode}, bag complete {whole}, "
                                 f"summary equal {same}: {tail[0][:200]}")
                print(f"  launch {i + 1}/{launches}: {walls[-1]:.1f} s, exit {proc.returncode}"
                      f", bag {'complete' if whole else 'INCOMPLETE'}, summary "
                      f"{'= headless' if same else 'DIFFERS'}", flush=True)
                bag.unlink(missing_ok=True)
            load_alive = load.poll() is None or load.returncode == 0
        finally:
            _stop(load)
    return {"launches": launches, "failures": failures, "complete": complete, "equal": equal,
            "walls": walls, "notes": notes, "load_alive": load_alive,
            "restarts": restarts, "load_failures": load_failures}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = _options(argv or [])
    print(f"  {args.launches} recorded lockstep launches of {args.sim_s:g} simulated s, an "
          f"experiment (--workers 1) running alongside; load average before "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", flush=True)
    r = soak(args.launches, args.sim_s)
    walls = sorted(r["walls"])
    p90 = walls[min(len(walls) - 1, int(0.9 * len(walls)))]
    for note in r["notes"]:
        print(f"  {note}")
    n = r["launches"]
    print(f"soak: {r['failures']} failures (target 0), {r['complete']}/{n} bags complete, "
          f"{r['equal']}/{n} summaries equal to headless; wall s per launch min "
          f"{walls[0]:.1f}, median {statistics.median(walls):.1f}, p90 {p90:.1f}, max "
          f"{walls[-1]:.1f}; background experiment "
          f"{'ran throughout' if r['load_alive'] else 'ENDED EARLY'} (started again "
          f"{r['restarts']} times after finishing its runs; {r['load_failures']} of those "
          f"ended with an error)")
    return {"soak failures": r["failures"], "soak bags complete": f"{r['complete']}/{n}",
            "soak summaries = headless": f"{r['equal']}/{n}",
            "soak wall s (min/median/max)": f"{walls[0]:.1f}/{statistics.median(walls):.1f}/"
                                            f"{walls[-1]:.1f}"}


if __name__ == "__main__":
    main(sys.argv[1:])
