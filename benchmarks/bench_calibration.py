"""Calibration throughput: simulated seconds per wall second and trials per minute with 2
workers, one trial at a time or two at once.

The study of config/calibration/paper-s1-raster.yaml (its parameters, its world layouts, targets,
30 runs a trial on Stage 2.0.1's raster contacts, the protocols' full 1200 s runs; pruning off so
every trial runs whole), TRIALS trials, through the real executor and headless runner (each
trial's world written and proved as in a real study):

- batch 1: a trial's 20 runs are spread over the 2 workers, the next trial starts when the
  last run of this one ends (the other worker idles meanwhile);
- batch 2: two trials are asked at once and their 40 runs share the workers.

All trials are in the sampler's random phase (startup_trials > TRIALS), so both settings run
the same parameter values (trial k is sampled with seed search.seed + k); the two settings are
timed alternately REPEATS times each and the medians compared.
"""

from __future__ import annotations

import statistics
import tempfile
from pathlib import Path

import yaml

from idiotypic_robot.experiments.calibration.plan import load_plan
from idiotypic_robot.experiments.calibration.search import calibrate
from idiotypic_robot.experiments.store import read_records
from idiotypic_robot.paths import config_path

WORKERS = 2
TRIALS = 2
TARGET_X = 1700.0  # issues 18 and 25: trials at >= 1700x real time in all on 2 workers
STUDY = "paper-s1-raster.yaml"
BATCHES = (1, 2)
REPEATS = 3


def timed(batch: int, folder: Path) -> tuple[float, int, float, int, float]:
    """Wall s, trials run, the workers' busy fraction (run time / (workers x wall)), runs a
    trial, simulated s run."""
    doc = yaml.safe_load(config_path("calibration", STUDY).read_text())
    doc["search"].update(batch=batch, trials=TRIALS, startup_trials=TRIALS + 1)
    doc["search"].pop("prune", None)
    path = folder / f"batch{batch}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    plan = load_plan(str(path))
    with tempfile.TemporaryDirectory(dir=folder) as out:
        result = calibrate(plan, Path(out), workers=WORKERS, progress=False)
        records = [r for d in (Path(out) / "trials").iterdir() for r in read_records(d).values()]
        busy = sum(r["elapsed_s"] for r in records)
        simulated = sum(r["result"]["t"] for r in records if r["status"] == "ok")
    return (result.wall_s, result.new, busy / (WORKERS * result.wall_s), plan.runs_per_trial,
            simulated)


def main() -> None:
    walls: dict[int, list[float]] = {b: [] for b in BATCHES}
    busy: dict[int, list[float]] = {b: [] for b in BATCHES}
    speed: dict[int, list[float]] = {b: [] for b in BATCHES}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(REPEATS):
            for batch in BATCHES:
                wall, trials, fraction, runs, simulated = timed(batch, Path(tmp))
                if trials != TRIALS:
                    raise RuntimeError(f"batch {batch}: {trials} trials run, not {TRIALS}")
                walls[batch].append(wall)
                busy[batch].append(fraction)
                speed[batch].append(simulated / wall)
    rates = {}
    for batch in BATCHES:
        wall = statistics.median(walls[batch])
        rates[batch] = 60.0 * TRIALS / wall
        x = statistics.median(speed[batch])
        print(f"{TRIALS} trials x {runs} runs (up to 1200 s sim each), "
              f"{WORKERS} workers, batch {batch}: median {wall:.1f} s wall of {REPEATS} "
              f"({', '.join(f'{w:.1f}' for w in walls[batch])}), {rates[batch]:.2f} trials/min, "
              f"{x:.0f}x real time in all ({'met' if x >= TARGET_X else 'MISSED'}: target "
              f">= {TARGET_X:g}x), workers busy {100 * statistics.median(busy[batch]):.0f}% of "
              f"the wall time")
    print(f"batch 2 / batch 1 throughput: {rates[2] / rates[1]:.2f}x")
