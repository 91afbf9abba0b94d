"""The search: an Optuna study in OUT/study.db, each trial's runs through the experiment executor.

A trial is one set of parameter values; its runs (paratopes x seeds, S1) go to the same local
process pool or Dask cluster `idiotypic experiment` uses, `search.batch` trials at a time, and
each finished run is appended to OUT/trials/trial-NNNN/results.jsonl at once. The sampler is
re-seeded from `search.seed` and the trial's number before every trial is asked, so a study's
trial sequence depends only on the calibration file and the results: an interrupted study
resumed with --resume continues exactly as an uninterrupted one would (a trial cut off midway
is finished first, its recorded runs kept).
"""

from __future__ import annotations

import sys
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration.objective import trial_value
from idiotypic_robot.experiments.calibration.parameters import FreeParameter, base_sample, resolve
from idiotypic_robot.experiments.calibration.plan import CalibrationPlan, trial_id
from idiotypic_robot.experiments.executor import (
    DEFAULT_RUNNER,
    Runner,
    make_backend,
    run_protocol,
)
from idiotypic_robot.experiments.protocol import Protocol, load_settings
from idiotypic_robot.experiments.stopping import held
from idiotypic_robot.experiments.store import ResultsStore

STUDY_FILE = "study.db"
TRIALS_DIR = "trials"
PLAN_COPY = "calibration.yaml"


@dataclass
class Outcome:
    finished: int  # trials of the study that are complete or failed
    new: int  # trials finished by this call
    failed: int  # failed trials in the study
    wall_s: float


class TrialStores:
    """One results store per trial, seen by the executor as one (records by run id prefix)."""

    def __init__(self, stores: Mapping[str, ResultsStore]) -> None:
        self.stores = dict(stores)

    @property
    def records(self) -> dict[str, dict[str, Any]]:
        return {rid: rec for s in self.stores.values() for rid, rec in s.records.items()}

    def append(self, record: dict[str, Any]) -> None:
        self.stores[record["run_id"].split("/", 1)[0]].append(record)

    def close(self) -> None:
        for store in self.stores.values():
            store.close()


def study_url(out: Path) -> str:
    return f"sqlite:///{(out / STUDY_FILE).resolve()}"


def _optuna() -> Any:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


def open_study(plan: CalibrationPlan, out: Path, resume: bool) -> Any:
    """Create OUT/study.db, or (--resume) reopen it if it holds a study of this same plan."""
    optuna = _optuna()
    path = out / STUDY_FILE
    if path.exists():
        if not resume:
            raise InputError(f"{path}: a study is already there; pass --resume or another --out")
        try:
            study = optuna.load_study(study_name=plan.name, storage=study_url(out),
                                      pruner=make_pruner(plan))
        except KeyError:
            raise InputError(f"{path}: holds no study named {plan.name!r}; use another --out") \
                from None
        if study.user_attrs.get("plan_hash") != plan.hash:
            raise InputError(
                f"{path}: was made from {study.user_attrs.get('calibration_file')!r} with other "
                f"contents (or other base config files): plan {study.user_attrs.get('plan_hash')}"
                f", not {plan.hash}; use another --out"
            )
        return study
    out.mkdir(parents=True, exist_ok=True)
    study = optuna.create_study(study_name=plan.name, storage=study_url(out), direction="minimize",
                                pruner=make_pruner(plan))
    study.set_user_attr("plan_hash", plan.hash)
    study.set_user_attr("calibration_file", plan.source)
    study.set_user_attr("objective", "normalised distance to the target table (see "
                        f"{PLAN_COPY}: targets, objective)")
    (out / PLAN_COPY).write_text(plan.text)
    return study


def make_sampler(plan: CalibrationPlan, next_number: int) -> Any:
    """The sampler that asks for trial `next_number` (seeded from search.seed and it)."""
    optuna = _optuna()
    seed = plan.search.seed + next_number
    if plan.search.sampler == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=plan.search.startup_trials,
                                      multivariate=plan.search.multivariate)


def suggest(trial: Any, params: list[FreeParameter]) -> dict[str, Any]:
    """Ask the trial for a value of every sampled parameter (the study's view of it)."""
    out: dict[str, Any] = {}
    for p in params:
        if not p.sampled:
            continue
        if p.kind == "choice":
            out[p.name] = trial.suggest_categorical(p.name, list(p.choices or {}))
        elif p.kind == "int":
            out[p.name] = trial.suggest_int(p.name, int(p.low or 0), int(p.high or 0), log=p.log)
        else:
            out[p.name] = trial.suggest_float(p.name, float(p.low or 0.0), float(p.high or 0.0),
                                              log=p.log)
    return out


def _trial_handle(study: Any, frozen: Any) -> Any:
    """A live handle on a trial left RUNNING by an interrupted call (to set attrs and tell)."""
    import optuna

    return optuna.trial.Trial(study, frozen._trial_id)  # the handle study.ask() would return


def calibrate(
    plan: CalibrationPlan,
    out: Path,
    *,
    trials: int | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    runner: Runner = DEFAULT_RUNNER,
) -> Outcome:
    """Run the study until it holds `trials` finished trials (default search.trials)."""
    from tqdm import tqdm

    optuna = _optuna()
    started = time.time()
    goal = plan.search.trials if trials is None else trials
    if goal < 1:
        raise InputError(f"--trials {goal}: must be >= 1")
    settings = load_settings()
    study = open_study(plan, out, resume)
    if plan.search.start_at_base and not study.get_trials(deepcopy=False):
        study.enqueue_trial(base_sample(plan.parameters))  # trial 0: the base files' values
    done_states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.FAIL,
                   optuna.trial.TrialState.PRUNED)
    all_trials = study.get_trials(deepcopy=False)
    finished = sum(t.state in done_states for t in all_trials)
    stale = [t for t in all_trials if t.state == optuna.trial.TrialState.RUNNING]
    to_ask = max(0, goal - finished - len(stale))
    bar = tqdm(total=(len(stale) + to_ask) * plan.runs_per_trial, unit="run", file=sys.stderr,
               disable=not progress, dynamic_ncols=True, desc=plan.name)
    best = [_best_value(study)]

    def on_record(record: dict[str, Any]) -> None:
        bar.update(1)
        bar.set_postfix_str(f"{record['spec']['group']} best {best[0]}", refresh=False)

    backend = make_backend(workers, scheduler, settings)
    new = 0
    try:
        pending = [(_trial_handle(study, t), t.params) for t in stale]
        while pending or to_ask > 0:
            if pending:
                batch, pending = pending[: plan.search.batch], pending[plan.search.batch:]
            else:
                count = min(plan.search.batch, to_ask)
                batch = []
                for _ in range(count):
                    with held():  # a trial is asked with all its values, or not at all
                        study.sampler = make_sampler(plan, len(study.get_trials(deepcopy=False)))
                        trial = study.ask()
                        batch.append((trial, suggest(trial, plan.parameters)))
                to_ask -= count
            _evaluate(plan, study, out, batch, settings, runner, backend, on_record)
            new += len(batch)
            best[0] = _best_value(study)
    except KeyboardInterrupt:
        backend.close(cancel=True)
        raise
    finally:
        bar.close()
    backend.close()
    all_trials = study.get_trials(deepcopy=False)
    return Outcome(
        finished=sum(t.state in done_states for t in all_trials),
        new=new,
        failed=sum(t.state == optuna.trial.TrialState.FAIL for t in all_trials),
        wall_s=time.time() - started,
    )


def kept(plan: CalibrationPlan, out: Path) -> str:
    """What an interrupted study left in OUT: its finished trials, the runs on disk, and the
    trials cut off midway (--resume finishes those first, keeping their runs)."""
    from idiotypic_robot.experiments.store import read_records

    if not (out / STUDY_FILE).is_file():
        return f"nothing: no study was started in {out}"
    optuna = _optuna()
    trials = optuna.load_study(study_name=plan.name, storage=study_url(out)).get_trials(
        deepcopy=False)
    running = sum(t.state == optuna.trial.TrialState.RUNNING for t in trials)
    folders = sorted(p for p in (out / TRIALS_DIR).glob("trial-*") if p.is_dir())
    runs = sum(len(read_records(p)) for p in folders)
    text = (f"{len(trials) - running} finished trial(s) in {out / STUDY_FILE} and {runs} run(s) "
            f"in {out / TRIALS_DIR}")
    if running:
        text += f" ({running} trial(s) cut off midway: --resume finishes them first)"
    return text


def _best_value(study: Any) -> str:
    try:
        return f"{study.best_value:.4f}"
    except ValueError:  # no complete trial yet
        return "-"


def trial_store(
    plan: CalibrationPlan, out: Path, number: int, values: Mapping[str, Any]
) -> tuple[ResultsStore, list[Any]]:
    """The results store of trial `number` (its runs so far kept) and the runs it needs."""
    specs = plan.run_specs(number, values)
    proto = Protocol(name=f"{plan.name}/{trial_id(number)}", source=plan.source, document={},
                     phi=plan.phi, runs=specs)
    meta = {"protocol": proto.name, "protocol_hash": proto.hash, "calibration": plan.source,
            "trial": number, "values": dict(values), "n_runs": len(specs)}
    return ResultsStore(out / TRIALS_DIR / trial_id(number), meta, resume=True), specs


def make_pruner(plan: CalibrationPlan) -> Any:
    """search.prune's pruner: Optuna's MedianPruner (a trial whose value after a rung is worse
    than the median of earlier trials' at that rung stops there), or none."""
    optuna = _optuna()
    if plan.search.pruner == "median":
        return optuna.pruners.MedianPruner(n_startup_trials=plan.search.prune_startup_trials,
                                           n_warmup_steps=0)
    return optuna.pruners.NopPruner()


def _world_problem(world: str) -> str | None:
    """Why a trial's world cannot be run (the loader's message), or None."""
    from idiotypic_robot.sim import load_world

    try:
        load_world(world)
    except InputError as exc:
        return str(exc)
    return None


def _evaluate(
    plan: CalibrationPlan,
    study: Any,
    out: Path,
    batch: list[tuple[Any, Mapping[str, Any]]],
    settings: dict[str, Any],
    runner: Runner,
    backend: Any,
    on_record: Any,
) -> None:
    """Run the batch's trials together rung by rung (search.prune.after_runs, then all runs);
    after each rung a trial reports its value and may be pruned; then tell the study."""
    import optuna

    from idiotypic_robot.sim import load_world

    stores: dict[str, ResultsStore] = {}
    specs: dict[str, list[Any]] = {}
    trials: dict[str, Any] = {}
    worlds: dict[str, Any] = {}
    for trial, sampled in batch:
        missing = [p.name for p in plan.parameters if p.sampled and p.name not in sampled]
        if missing:  # cut off between ask() and its last suggestion: nothing was run
            trial.set_user_attr("error", f"interrupted before {missing[0]!r} was sampled")
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
            continue
        values = resolve(plan.parameters, sampled)
        trial.set_user_attr("values", values)
        world = plan.trial_world(values)
        problem = _world_problem(world)
        if problem is not None:  # the sampled layout cannot be run: the worst value there is
            trial.set_user_attr("error", f"world refused: {problem}")
            trial.set_user_attr("world", world)
            study.tell(trial, plan.gate.offset + 1.0)
            continue
        name = trial_id(trial.number)
        stores[name], specs[name] = trial_store(plan, out, trial.number, values)
        trials[name] = trial
        worlds[name] = load_world(world)
        trial.set_user_attr("world", world)
    if not stores:
        return
    combined = TrialStores(stores)
    for record in combined.records.values():  # runs of an interrupted trial already recorded
        on_record(record)
    alive = list(stores)
    try:
        for upto in (*plan.search.after_runs, plan.runs_per_trial):
            runs = [spec for name in alive for spec in specs[name][:upto]]
            run_protocol(
                Protocol(name=plan.name, source=plan.source, document={}, phi=plan.phi,
                         runs=runs),
                combined, settings=settings, runner=runner, progress=False, backend=backend,
                on_record=on_record,
            )
            for name in list(alive):
                with held():  # a trial's verdict is told whole
                    if _judge(plan, study, trials[name], stores[name], specs[name][:upto],
                              worlds[name], final=upto == plan.runs_per_trial):
                        alive.remove(name)
    finally:
        combined.close()


def _judge(plan: CalibrationPlan, study: Any, trial: Any, store: ResultsStore, specs: list[Any],
           world: Any, final: bool) -> bool:
    """Score a trial on its runs so far; tell the study if it is done (failed, pruned or
    final). True when it is done."""
    import optuna

    records = [store.records[s.run_id] for s in specs if s.run_id in store.records]
    failed = [r for r in records if r["status"] != "ok"]
    if failed or len(records) < len(specs):
        error = failed[0]["error"] if failed else "runs missing"
        trial.set_user_attr("error", f"{len(failed)} run(s) failed, e.g. {error}")
        study.tell(trial, state=optuna.trial.TrialState.FAIL)
        return True
    results = [r["result"] for r in records]
    value, rows, info = trial_value(plan.targets, results, plan.missing_error, plan.gate, world)
    trial.set_user_attr("targets", rows)
    trial.set_user_attr("finished_runs", sum(bool(r["finished"]) for r in results))
    trial.set_user_attr("runs", len(results))
    for key, number in info.items():
        trial.set_user_attr(key, number)
    if final:
        study.tell(trial, value)
        return True
    trial.report(value, step=len(results))
    if trial.should_prune():
        study.tell(trial, state=optuna.trial.TrialState.PRUNED)
        return True
    return False
