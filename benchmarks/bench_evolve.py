"""Evolution throughput: evaluations per minute of `idiotypic evolve` with 2 local workers.

The shipped evolution file (config/evolution/paratopes.yaml: S3, Maze World, seeds 200-203,
full-length runs) cut down to POPULATION individuals x GENERATIONS generations, through the
real executor and headless runner. An evaluation is one individual's fitness (its 4 runs);
the elites of generation 1 are not run again, so runs = 4 x (individuals that are new).
The real evolution's wall time is about its new individuals / the rate below.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import yaml

from idiotypic_robot.experiments.evolution.plan import load_plan
from idiotypic_robot.experiments.evolution.search import EVALUATIONS_DIR, evolve
from idiotypic_robot.experiments.store import read_records
from idiotypic_robot.paths import config_path

WORKERS = 2
POPULATION = 4
GENERATIONS = 2


def main() -> dict[str, float]:
    doc = yaml.safe_load(config_path("evolution", "paratopes.yaml").read_text())
    doc["ga"].update(population=POPULATION, generations=GENERATIONS, include=[])
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
        plan = load_plan(str(path))
        outcome = evolve(plan, Path(tmp) / "out", workers=WORKERS, progress=False)
        records = read_records(Path(tmp) / "out" / EVALUATIONS_DIR)
    if outcome.failed or outcome.generations != GENERATIONS:
        raise RuntimeError(f"{outcome.failed} failed evaluations, {outcome.generations} "
                           "generations")
    runs = len(records)
    evaluations = runs // plan.runs_per_individual
    busy = sum(r["elapsed_s"] for r in records.values())
    per_min = 60.0 * evaluations / outcome.wall_s
    print(f"{GENERATIONS} generations x {POPULATION} ({plan.system}, {', '.join(plan.worlds)}, "
          f"{plan.runs_per_individual} runs each, timeout {plan.timeout or 'default'}), "
          f"{WORKERS} workers: {evaluations} new evaluations = {runs} runs in "
          f"{outcome.wall_s:.1f} s wall ({busy / runs:.2f} s per run in a worker), "
          f"{per_min:.1f} evaluations/min, {60.0 * runs / outcome.wall_s:.1f} runs/min")
    return {f"evolve evaluations/min, {WORKERS} workers": round(per_min, 1),
            f"evolve runs/min, {WORKERS} workers": round(60.0 * runs / outcome.wall_s, 1)}
