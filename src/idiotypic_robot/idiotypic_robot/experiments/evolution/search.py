"""The evolution: each generation's individuals scored through the experiment executor.

An individual's fitness is the mean score S (eq. 16, lower is better) of its runs: one per
training world x seed, each starting from the individual's matrix. Runs go to the local
process pool or Dask cluster `idiotypic experiment` uses and each finished run is appended at
once to OUT/evaluations/results.jsonl; a run's id names its matrix (ga.matrix_id), so a matrix
met again (an elite, a repeated child) is never run twice. After each generation
OUT/generations/gen-NNNN.json holds its population, fitness, run scores and the generator's
state, and the stats, plot and best CSV are rewritten (output.py).

Resume: the next population is bred from the last checkpoint and its saved generator state,
exactly as the uninterrupted evolution bred it, and a generation cut off midway keeps every
run already recorded, so --resume ends with the same files an uninterrupted run writes.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from idiotypic_robot.core.files import output_dir
from idiotypic_robot.core.tables import read_paratope
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.evolution import ga
from idiotypic_robot.experiments.evolution.output import (
    atomic_write,
    best_so_far,
    generation_stats,
    read_generations,
    write_generation,
    write_outputs,
)
from idiotypic_robot.experiments.evolution.plan import EvolutionPlan
from idiotypic_robot.experiments.executor import DEFAULT_RUNNER, Runner, make_backend, run_protocol
from idiotypic_robot.experiments.protocol import Protocol, load_settings, resolve_paratope
from idiotypic_robot.experiments.stopping import held
from idiotypic_robot.experiments.store import ResultsStore, read_records

META_FILE = "evolution.json"
PLAN_COPY = "evolution.yaml"
EVALUATIONS_DIR = "evaluations"


@dataclass
class Outcome:
    generations: int  # generations checkpointed in OUT
    new_runs: int  # runs finished by this call
    failed: int  # individuals (of all generations) with a failed run
    wall_s: float
    best: dict[str, Any] | None


def open_evolution(plan: EvolutionPlan, out: Path, resume: bool) -> None:
    """Start OUT (meta and a copy of the file) or, with --resume, check it is this plan's."""
    output_dir(out)
    meta_path = out / META_FILE
    if not meta_path.is_file():
        if any(out.iterdir()):
            raise InputError(f"--out {out}: not empty and holds no evolution ({META_FILE}); "
                             "use another --out")
        atomic_write(out / PLAN_COPY, plan.text)
        atomic_write(meta_path, json.dumps({"name": plan.name, "source": plan.source,
                                            "plan_hash": plan.hash}, indent=1))
        return
    if not resume:
        raise InputError(f"{out}: an evolution is already there; pass --resume or another --out")
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{meta_path}: unreadable ({exc})") from None
    if meta.get("plan_hash") != plan.hash:
        raise InputError(f"{out}: was evolved from {meta.get('source')!r} with other contents "
                         f"(or other worlds, paratopes, phi or network values): plan "
                         f"{meta.get('plan_hash')}, not {plan.hash}; use another --out")


def kept(out: Path) -> str:
    """What a stopped evolution left in OUT: its checkpointed generations and recorded runs."""
    from idiotypic_robot.experiments.evolution.output import GENERATIONS_DIR
    from idiotypic_robot.experiments.store import RESULTS

    if not (out / META_FILE).is_file():
        return f"nothing: no evolution was started in {out}"
    generations = len(read_generations(out))
    results = out / EVALUATIONS_DIR / RESULTS
    runs = len(read_records(out / EVALUATIONS_DIR)) if results.is_file() else 0
    return (f"{generations} generation(s) in {out / GENERATIONS_DIR}, {runs} run(s) in "
            f"{results}")


def _fitness(plan: EvolutionPlan, store: ResultsStore, mid: str) -> dict[str, Any]:
    """One individual's fitness (None if a run failed) and its run scores."""
    runs: dict[str, float | None] = {}
    error = None
    for spec in plan.run_specs(mid, 0):
        rec = store.records[spec.run_id]
        ok = rec["status"] == "ok"
        runs[spec.run_id] = rec["result"]["score"] if ok else None
        error = error or (None if ok else rec["error"])
    scores = list(runs.values())
    fitness = None if error else float(np.mean(scores))
    return {"fitness": fitness, "runs": runs, "error": error}


def evaluate(
    plan: EvolutionPlan, store: ResultsStore, population: list[np.ndarray], generation: int,
    run: Callable[[Protocol, dict[str, list[list[float]]]], None], bar: Any,
) -> list[dict[str, Any]]:
    """Run what no earlier record holds, then every individual's fitness."""
    ids = [ga.matrix_id(m) for m in population]
    runs, matrices = [], {}
    for mid, matrix in dict(zip(ids, population, strict=True)).items():
        for spec in plan.run_specs(mid, generation):
            if spec.run_id not in store.records:
                runs.append(spec)
                matrices[spec.run_id] = matrix.tolist()
    bar.update(len(population) * plan.runs_per_individual - len(runs))
    if runs:
        run(Protocol(name=plan.name, source=plan.source, document={}, phi=plan.phi, runs=runs),
            matrices)
    return [{"id": mid, **_fitness(plan, store, mid)} for mid in ids]


def evolve(
    plan: EvolutionPlan,
    out: Path,
    *,
    generations: int | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    runner: Runner = DEFAULT_RUNNER,
    command: str = "",
) -> Outcome:
    """Evolve until OUT holds `generations` (default the file's ga.generations) generations."""
    from tqdm import tqdm

    started = time.time()
    goal = plan.generations if generations is None else generations
    if goal < 1:
        raise InputError(f"--generations {goal}: must be >= 1")
    command = command or f"idiotypic evolve {plan.source} --out {out}"
    settings = load_settings()
    backend = make_backend(workers, scheduler, settings)  # a bad --scheduler: nothing written
    try:
        open_evolution(plan, out, resume)
    except InputError:
        backend.close()
        raise
    records = read_generations(out)
    store = ResultsStore(out / EVALUATIONS_DIR, {"protocol": f"evolve/{plan.name}",
                                                 "protocol_hash": plan.hash}, resume=True)
    rng = np.random.default_rng(plan.seed)
    population: list[np.ndarray] = []
    fitness: list[float | None] = []
    if records:
        rng.bit_generator.state = records[-1]["rng_state"]
        population = [np.asarray(m, dtype=float) for m in records[-1]["population"]]
        fitness = list(records[-1]["fitness"])
    todo = max(0, goal - len(records))
    bar = tqdm(total=todo * plan.ga.population * plan.runs_per_individual, unit="run",
               file=sys.stderr, disable=not progress, dynamic_ncols=True, desc=plan.name)
    counts = {"new": 0}
    generation = [len(records)]

    def on_record(record: dict[str, Any]) -> None:
        counts["new"] += 1
        bar.update(1)
        best = best_so_far(records)
        bar.set_postfix_str(f"gen {generation[0]} best {best['fitness']:.1f}" if best else
                            f"gen {generation[0]}", refresh=False)

    def run(protocol: Protocol, matrices: dict[str, list[list[float]]]) -> None:
        run_protocol(protocol, store, settings=settings, runner=runner, progress=False,
                     backend=backend, on_record=on_record, matrices=matrices)

    try:
        for g in range(len(records), goal):
            generation[0] = g
            if g == 0:
                included = [read_paratope(resolve_paratope(p)) for p in plan.include]
                population = ga.initial_population(plan.ga, rng, included)
            else:
                population = ga.breed(plan.ga, rng, population, fitness)
            evaluations = evaluate(plan, store, population, g, run, bar)
            fitness = [e["fitness"] for e in evaluations]
            record = {"generation": g, "ids": [e["id"] for e in evaluations],
                      "population": [m.tolist() for m in population], "fitness": fitness,
                      "evaluations": evaluations, "stats": generation_stats(fitness),
                      "rng_state": rng.bit_generator.state}
            with held():  # a checkpoint and the outputs from it, together
                write_generation(out, record)
                records.append(record)
                write_outputs(out, plan, records, command)
    except KeyboardInterrupt:
        backend.close(cancel=True)
        raise
    finally:
        bar.close()
        store.close()
    backend.close()
    if records and not todo:
        write_outputs(out, plan, records, command)
    return Outcome(generations=len(records), new_runs=counts["new"],
                   failed=sum(f is None for r in records for f in r["fitness"]),
                   wall_s=time.time() - started, best=best_so_far(records))
