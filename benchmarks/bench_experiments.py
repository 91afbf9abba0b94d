"""Experiment throughput: runs per minute with 1 and 2 workers, and the speed-up between them.

A small protocol (S1, S2, S3 x 8 seeds, 300 s simulated runs in Maze World) is run through the
real executor and headless runner with 1 and then 2 local workers. The full `main` protocol
(180 runs, issue target <= 10 min with 2 workers) is timed only with BENCH_EXPERIMENTS_FULL=1:

    BENCH_EXPERIMENTS_FULL=1 .venv/bin/python -m benchmarks experiments
    # or: time .venv/bin/idiotypic experiment main --out /tmp/main --workers 2
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from idiotypic_robot.experiments.executor import run_protocol
from idiotypic_robot.experiments.inputs import check_inputs
from idiotypic_robot.experiments.protocol import (
    Protocol,
    build_protocol,
    load_protocol,
    load_settings,
)
from idiotypic_robot.experiments.store import ResultsStore

SEEDS = 8  # 24 runs: long enough that starting the workers does not dominate
TIMEOUT_S = 300.0
FULL_TARGET_S = 600.0


def small_protocol(settings: dict) -> Protocol:
    doc = {
        "name": "bench",
        "phi": 9.08,
        "defaults": {"world": "maze.yaml", "paratopes": ["P1"], "seeds": SEEDS,
                     "timeout": TIMEOUT_S},
        "groups": [{"id": s, "system": s} for s in ("S1", "S2", "S3")],
    }
    return build_protocol(doc, "bench (in benchmarks/bench_experiments.py)", settings)


def timed(protocol: Protocol, workers: int, settings: dict) -> tuple[float, int, int]:
    with tempfile.TemporaryDirectory() as tmp:
        store = ResultsStore(Path(tmp), {"protocol": protocol.name,
                                         "protocol_hash": protocol.hash}, resume=False)
        try:
            out = run_protocol(protocol, store, workers=workers, settings=settings,
                               progress=False)
        finally:
            store.close()
        errors = {r["error"] for r in store.records.values() if r["status"] != "ok"}
    if errors:
        print(f"   failed runs: {sorted(errors)[:3]}")
    return out.wall_s, out.ok, out.failed


def main() -> dict[str, float]:
    settings = load_settings()
    proto = small_protocol(settings)
    check_inputs(proto)
    n = len(proto.runs)
    walls = {}
    figures = {}
    for workers in (1, 2):
        wall, ok, failed = timed(proto, workers, settings)
        walls[workers] = wall
        per_min = 60.0 * n / wall
        figures[f"experiment runs/min, {workers} worker(s)"] = round(per_min, 1)
        print(f"{n} runs ({TIMEOUT_S:g} s sim each), {workers} worker(s): {wall:.1f} s wall, "
              f"{ok} ok, {failed} failed, {per_min:.1f} runs/min ({per_min / workers:.1f} "
              "per worker)")
    print(f"speed-up 1 -> 2 workers: {walls[1] / walls[2]:.2f}x (cores: {os.cpu_count()})")
    if os.environ.get("BENCH_EXPERIMENTS_FULL") == "1":
        full = load_protocol("main", settings)
        check_inputs(full)
        wall, ok, failed = timed(full, 2, settings)
        verdict = "meets" if wall <= FULL_TARGET_S else "MISSES"
        print(f"main protocol: {len(full.runs)} runs, 2 workers, {wall:.0f} s wall, {ok} ok, "
              f"{failed} failed ({verdict} the {FULL_TARGET_S:.0f} s target)")
    else:
        print("full main protocol: set BENCH_EXPERIMENTS_FULL=1 to time it")
    return figures
