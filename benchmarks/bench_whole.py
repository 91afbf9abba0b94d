"""Whole-process speed: the commands a user types, timed from exec to exit.

The other benchmarks time the work inside a warm process (the in-process figures); these time
what a user waits for, start-up included, with warm caches (the world's derived data and
the compiled ray kernels, as after the first use of a checkout):

- `idiotypic run` of a full 1200 s S3 Maze World run (issue target >= 1000x real time), and
  its start-up: exec to the first tick (target <= 0.5 s), from the kernel's process start time.
  The run is MEASURED_RUN, fixed by a rule before any speed was looked at: the first seed from
  1 whose S3 P1 Maze World run lasts the full 1200 s (seeds 1 and 2 finish the task earlier).
  The issue's literal command (seed 1, file paths) is timed too, with its simulated time;
- `idiotypic launch --lockstep --sensor-rate decision --real-time-factor 0` of the same
  MEASURED_RUN (target >= 80x), on a ROS domain of its own (a lock of nodes/isolation.py);
- `idiotypic experiment` of the 24-run protocol of bench_experiments.py, 2 workers.

Medians of BENCH_WHOLE_REPEAT (default 3) runs of each; the load average is printed with each.
Run: .venv/bin/python -m benchmarks whole [--parts run,launch,experiment]
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from benchmarks.bench_experiments import SEEDS, TIMEOUT_S
from idiotypic_robot.paths import config_path, world_path

REPEAT = int(os.environ.get("BENCH_WHOLE_REPEAT", "3"))
RUN_S = 1200.0  # the default timeout (config/params/control.yaml) the measured run lasts
TARGET_RUN_RATIO = 1000.0
TARGET_START_S = 0.5
TARGET_LAUNCH_RATIO = 80.0
WORKERS = 2
MEASURED_RUN = ["--world", "maze", "--system", "S3", "--paratope", "P1", "--seed", "3", "--json"]
ISSUE_RUN = ["--world", str(world_path("maze.yaml")), "--system", "S3", "--paratope",
             str(config_path("paratope", "P1.csv")), "--seed", "1", "--json"]
IDIOTYPIC = [sys.executable, "-m", "idiotypic_robot.cli.main"]

# `idiotypic run` in a process of its own, which notes the moment of its first tick.
FIRST_TICK = r"""
import os, sys
def since_exec():
    with open("/proc/self/stat") as f:
        start = int(f.read().rsplit(")", 1)[1].split()[19]) / os.sysconf("SC_CLK_TCK")
    with open("/proc/uptime") as f:
        return float(f.read().split()[0]) - start
import idiotypic_robot.headless.runner as runner
tick, first = runner.HeadlessRun.tick, []
def noted(self):
    if not first:
        first.append(since_exec())
    tick(self)
runner.HeadlessRun.tick = noted
from idiotypic_robot.cli.main import main
code = main(sys.argv[1:])
print(f"first-tick {first[0] if first else -1.0!r}", file=sys.stderr)
sys.exit(code)
"""


def load() -> str:
    return " ".join(f"{v:.1f}" for v in os.getloadavg())


def timed(argv: list[str], env: dict[str, str] | None = None) -> tuple[float, str, str]:
    start = time.perf_counter()
    out = subprocess.run(argv, capture_output=True, text=True, env=env, check=False,
                         timeout=3600)
    wall = time.perf_counter() - start
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(argv[:4])}...: exit {out.returncode}: "
                           f"{out.stderr.strip().splitlines()[-1:]}")
    return wall, out.stdout, out.stderr


def simulated(stdout: str) -> float:
    return float(json.loads(stdout.strip().splitlines()[-1])["t"])


def bench_run() -> dict[str, float]:
    # warms the caches (world, compiled kernels) if they are cold
    _wall, out, _err = timed([*IDIOTYPIC, "run", *MEASURED_RUN])
    if simulated(out) != RUN_S:
        print(f"note: the measured run now ends at t = {simulated(out):g} s, not {RUN_S:g} s: "
              f"the rule that chose it picks another seed now")
    walls, starts, plain = [], [], []
    for _ in range(REPEAT):
        wall, out, _err = timed([*IDIOTYPIC, "run", *MEASURED_RUN])
        walls.append(wall)
        plain.append(simulated(out) / wall)
        _wall, _out, err = timed([sys.executable, "-c", FIRST_TICK, "run", *MEASURED_RUN])
        starts.append(float(err.rsplit("first-tick ", 1)[1].split()[0]))
    ratio, start, wall = statistics.median(plain), statistics.median(starts), \
        statistics.median(walls)
    print(f"idiotypic run {' '.join(MEASURED_RUN)} ({simulated(out):g} simulated s), whole "
          f"process (median of {REPEAT}, load {load()}): {wall:.2f} s wall (all: "
          f"{', '.join(f'{w:.2f}' for w in walls)}) = {ratio:.0f}x real time (target >= "
          f"{TARGET_RUN_RATIO:.0f}x: {'met' if ratio >= TARGET_RUN_RATIO else 'MISSED'}); exec "
          f"to first tick {start:.2f} s (target <= {TARGET_START_S} s: "
          f"{'met' if start <= TARGET_START_S else 'MISSED'}; all: "
          f"{', '.join(f'{s:.2f}' for s in starts)})")
    issue = [timed([*IDIOTYPIC, "run", *ISSUE_RUN]) for _ in range(REPEAT)]
    issue_wall = statistics.median(w for w, _, _ in issue)
    issue_t = simulated(issue[0][1])
    print(f"  the issue's command (seed 1, file paths): {issue_t:g} simulated s in "
          f"{issue_wall:.2f} s wall = {issue_t / issue_wall:.0f}x (median of {REPEAT})")
    return {"whole-process run real-time factor": round(ratio),
            "whole-process run wall s": round(wall, 2),
            "whole-process run start-up s": round(start, 2)}


def bench_launch() -> dict[str, float]:
    from benchmarks.bench_startup import free_domain, timed_launch

    lock = free_domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(lock.domain))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    args = [*IDIOTYPIC, "launch", *MEASURED_RUN, "--lockstep", "--sensor-rate", "decision",
            "--real-time-factor", "0"]
    ratios, walls, windows, sims = [], [], [], []
    try:
        for _ in range(REPEAT):
            run = timed_launch(args[len(IDIOTYPIC) + 1:], env)
            sims.append(float(run.summary["t"]))
            walls.append(run.wall)
            windows.append(sims[-1] / run.window)
            ratios.append(sims[-1] / run.wall)
    finally:
        lock.close()
    ratio, wall = statistics.median(ratios), statistics.median(walls)
    sim_s, window = statistics.median(sims), statistics.median(windows)
    print(f"idiotypic launch {' '.join(MEASURED_RUN)} --lockstep --sensor-rate decision "
          f"--real-time-factor 0 ({sim_s:g} simulated s), whole process (median of {REPEAT}, "
          f"load {load()}): {wall:.1f} s wall = {ratio:.1f}x (target >= "
          f"{TARGET_LAUNCH_RATIO:.0f}x: {'met' if ratio >= TARGET_LAUNCH_RATIO else 'MISSED'}; "
          f"all: {', '.join(f'{w:.1f}' for w in walls)} s); in-run window of the same runs "
          f"(sim_node's tick 0 to its last tick): {window:.1f}x")
    return {"whole process: lockstep launch real-time factor": round(ratio, 1),
            "in-run window: the same launches' real-time factor": round(window, 1)}


def bench_experiment() -> dict[str, float]:
    doc = {"name": "bench", "phi": 9.08,
           "defaults": {"world": "maze.yaml", "paratopes": ["P1"], "seeds": SEEDS,
                        "timeout": TIMEOUT_S},
           "groups": [{"id": s, "system": s} for s in ("S1", "S2", "S3")]}
    per_min = []
    with tempfile.TemporaryDirectory() as tmp:
        protocol = Path(tmp) / "bench.yaml"
        protocol.write_text(yaml.safe_dump(doc))
        runs = 3 * SEEDS
        for i in range(REPEAT):
            wall, _out, _err = timed([*IDIOTYPIC, "experiment", str(protocol), "--out",
                                      str(Path(tmp) / f"out{i}"), "--workers", str(WORKERS),
                                      "--no-progress"])
            per_min.append(60.0 * runs / wall)
    rate = statistics.median(per_min)
    print(f"idiotypic experiment, {runs} runs of {TIMEOUT_S:g} s, {WORKERS} workers, whole "
          f"process (median of {REPEAT}, load {load()}): {rate:.1f} runs/min")
    return {f"whole-process experiment runs/min, {WORKERS} workers": round(rate, 1)}


PARTS = {"run": bench_run, "launch": bench_launch, "experiment": bench_experiment}


def main(argv: list[str] | None = None) -> dict[str, float]:
    """All parts, or those `--parts run,launch` names."""
    args = list(argv or [])
    names = list(PARTS)
    if "--parts" in args:
        names = args[args.index("--parts") + 1].split(",")
        unknown = sorted(set(names) - set(PARTS))
        if unknown:
            raise SystemExit(f"bench_whole: --parts: {unknown[0]!r} is not one of "
                             f"{', '.join(PARTS)}")
    figures = {}
    for name in names:
        figures.update(PARTS[name]())
    return figures


if __name__ == "__main__":
    main(sys.argv[1:])
