"""Run a protocol's runs on a local process pool or a Dask cluster, recording each at once.

Mirror runs wait for their Maze run and start from its final paratope. A run that raises is
recorded as failed (with its error) and the experiment goes on; so is a Mirror run whose Maze
run failed. Runs already in results.jsonl are skipped on --resume.

No worker outlives the experiment: each worker of the local pool dies with its parent
(lifetime.die_with_parent: a SIGKILLed experiment leaves no orphan) and ignores SIGINT (Ctrl-C
reaches the whole process group: the parent decides), and an experiment stopped by SIGINT or
SIGTERM (stopping.Stopped) terminates its workers before it returns. A record is appended
whole (stopping.held).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import math
import multiprocessing
import os
import socket
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.protocol import Protocol, RunSpec, runner_config
from idiotypic_robot.experiments.stopping import held, ignore_interrupts, workers_deaf
from idiotypic_robot.experiments.store import ResultsStore
from idiotypic_robot.headless.runner import run_headless

# The run of one RunSpec config (a module-level function: pickled by reference to workers).
Runner = Callable[[dict], dict]
DEFAULT_RUNNER: Runner = run_headless
WORKER_STOP_S = 5.0  # wall s a terminated worker gets before it is killed


def _clean(value: Any) -> Any:
    """JSON-safe copy: NaN/inf -> None, numpy scalars/arrays -> Python (runners may use numpy)."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if hasattr(value, "tolist"):
        return _clean(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def execute_run(
    spec: dict[str, Any],
    paratope_matrix: list[list[float]] | None,
    runner: Runner,
    drop_keys: list[str],
) -> dict[str, Any]:
    """Worker entry point (top level: picklable, spawn-safe). Never raises for a run's error."""
    started = time.time()
    record: dict[str, Any] = {
        "run_id": spec["run_id"],
        "spec": spec,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    try:
        config = runner_config(RunSpec(**spec), paratope_matrix, "trajectory" not in drop_keys)
        summary = runner(config)
        if not isinstance(summary, dict):
            raise TypeError(f"runner returned {type(summary).__name__}, not a dict")
        result = {k: v for k, v in summary.items() if k not in drop_keys}
        record.update(status="ok", error=None, result=_clean(result))
    except Exception as exc:  # a run's failure is data, not a crash of the experiment
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" at {Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else ""
        record.update(status="failed", error=f"{type(exc).__name__}: {exc}{where}", result=None)
    record["elapsed_s"] = time.time() - started
    return record


@dataclass
class ExperimentOutcome:
    """How `run_protocol` ended: runs in the protocol, skipped (already recorded), ok, failed,
    wall seconds, and whether runs were left unscheduled (`max_runs` reached)."""

    total: int
    skipped: int
    ok: int
    failed: int
    wall_s: float
    stopped_early: bool


def _worker_init(parent: int) -> None:
    """In each pool worker: ignore Ctrl-C, die with the experiment (no orphan if it is
    SIGKILLed)."""
    from idiotypic_robot.lifetime import die_with_parent

    ignore_interrupts()
    die_with_parent(parent)


class LocalBackend:
    """concurrent.futures process pool (spawn: no forked ROS/pymunk state in workers)."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._make()

    def _make(self) -> None:
        ctx = multiprocessing.get_context("spawn")
        self.pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx,
                                           initializer=_worker_init, initargs=(os.getpid(),))
        self.pending: dict[cf.Future, str] = {}

    def submit(self, run_id: str, *args: Any) -> None:
        with workers_deaf():  # a worker the pool starts here begins deaf to SIGINT
            self.pending[self.pool.submit(execute_run, *args)] = run_id

    def wait(self) -> Iterator[tuple[str, dict[str, Any] | None, str | None]]:
        """Yield (run_id, record, None) or (run_id, None, crash message) as runs finish."""
        done, _ = cf.wait(list(self.pending), return_when=cf.FIRST_COMPLETED)
        for fut in done:
            run_id = self.pending.pop(fut)
            try:
                yield run_id, fut.result(), None
            except cf.process.BrokenProcessPool as exc:
                yield run_id, None, f"worker process died ({exc})"

    def broken(self) -> bool:
        return bool(getattr(self.pool, "_broken", False))

    def restart(self) -> list[str]:
        """After a worker death: new pool; the in-flight run ids must be resubmitted."""
        lost = list(self.pending.values())
        self.pool.shutdown(wait=False, cancel_futures=True)
        self._make()
        return lost

    def close(self, cancel: bool = False) -> None:
        """Shut the pool down; with `cancel`, terminate the workers too (a run in flight is
        lost, as it would be to a kill: --resume runs it again)."""
        if not cancel:
            self.pool.shutdown(wait=True)
            return
        workers = list((getattr(self.pool, "_processes", None) or {}).values())
        manager = getattr(self.pool, "_executor_manager_thread", None)
        self.pool.shutdown(wait=False, cancel_futures=True)
        for proc in workers:
            with contextlib.suppress(Exception):
                proc.terminate()
        deadline = time.monotonic() + WORKER_STOP_S
        for proc in workers:
            with contextlib.suppress(Exception):
                proc.join(max(0.0, deadline - time.monotonic()))
                if proc.is_alive():
                    proc.kill()
                    proc.join(WORKER_STOP_S)
        if manager is not None:  # it ends once it sees the workers gone (no noise at exit)
            manager.join(WORKER_STOP_S)


class DaskBackend:
    """distributed.Client on an existing scheduler; runs are submitted as they become ready."""

    def __init__(self, address: str, timeout_s: float) -> None:
        import distributed

        self._distributed = distributed
        try:
            self.client = distributed.Client(address, timeout=timeout_s, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler {address}: cannot reach the scheduler ({exc})") from None
        self.pending: dict[Any, str] = {}
        # the client's loop, not a default client: set_as_default=False keeps globals clean
        self.completed = distributed.as_completed(loop=self.client.loop)
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def submit(self, run_id: str, *args: Any) -> None:
        fut = self.client.submit(execute_run, *args, pure=False, key=f"run-{run_id}-{time.time()}")
        self.pending[fut] = run_id
        self.completed.add(fut)

    def wait(self) -> Iterator[tuple[str, dict[str, Any] | None, str | None]]:
        fut = next(self.completed)
        run_id = self.pending.pop(fut)
        try:
            yield run_id, fut.result(), None
        except Exception as exc:  # KilledWorker, lost connection, ...
            yield run_id, None, f"{type(exc).__name__}: {exc}"

    def broken(self) -> bool:
        return False

    def restart(self) -> list[str]:
        return []

    def close(self, cancel: bool = False) -> None:
        if cancel:
            self.client.cancel(list(self.pending))
        self.client.close()


def make_backend(
    workers: int, scheduler: str | None, settings: dict[str, Any]
) -> LocalBackend | DaskBackend:
    """A Dask client on `scheduler`, else a local pool of `workers` processes."""
    if scheduler:
        return DaskBackend(scheduler, float(settings["scheduler_timeout_s"]))
    return LocalBackend(workers)


def run_protocol(
    protocol: Protocol,
    store: ResultsStore,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    settings: dict[str, Any],
    keep_trajectories: bool = False,
    max_runs: int | None = None,
    retry_failed: bool = False,
    runner: Runner = DEFAULT_RUNNER,
    progress: bool = True,
    backend: LocalBackend | DaskBackend | None = None,
    on_record: Callable[[dict[str, Any]], None] | None = None,
    matrices: Mapping[str, list[list[float]]] | None = None,
) -> ExperimentOutcome:
    """Schedule every run not yet recorded; append each record as soon as it arrives.

    `backend` (from `make_backend`) lets a caller keep one pool across several calls (the
    calibration's trials); it is then left open. `on_record` sees each record once stored.
    `matrices` (run id -> starting paratope) replaces the paratope file of those first-stage
    runs (an evolution's individuals).
    """
    from tqdm import tqdm

    started = time.time()
    drop = [] if keep_trajectories else list(settings["drop_keys"])
    done = {
        rid: rec
        for rid, rec in store.records.items()
        if rec["status"] == "ok" or (rec["status"] == "failed" and not retry_failed)
    }
    todo = [r for r in protocol.runs if r.run_id not in done]
    skipped = len(protocol.runs) - len(todo)
    specs = {r.run_id: r for r in protocol.runs}
    waiting = {r.run_id: r for r in todo}  # not yet submitted
    # When a worker process dies the pool cannot say which run killed it: every run that was
    # in flight is rerun alone; one that kills its worker alone is recorded as failed.
    suspects: list[str] = []
    alone: list[str | None] = [None]
    budget = max_runs if max_runs is not None else len(todo)
    given = matrices or {}
    counts = {"ok": 0, "failed": 0}

    own_backend = backend is None
    if backend is None:
        backend = make_backend(workers, scheduler, settings)
    bar = tqdm(
        total=len(protocol.runs),
        initial=skipped,
        unit="run",
        file=sys.stderr,
        disable=not progress,
        dynamic_ncols=True,
        desc=protocol.name,
    )
    submitted = 0

    def record(rec: dict[str, Any]) -> None:
        with held():
            store.append(rec)
            if on_record is not None:
                on_record(rec)
        counts[rec["status"]] += 1
        bar.update(1)
        bar.set_postfix(failed=counts["failed"], refresh=False)

    def fail(spec: RunSpec, error: str) -> None:
        record({"run_id": spec.run_id, "spec": spec.to_dict(), "status": "failed",
                "error": error, "result": None, "elapsed_s": 0.0, "worker": None})

    def submit_ready() -> None:
        nonlocal submitted
        if suspects:
            if not backend.pending:
                rid = suspects.pop(0)
                alone[0] = rid
                spec = specs[rid]
                parent = store.records.get(spec.depends_on) if spec.depends_on else None
                matrix = ((parent or {}).get("result") or {}).get("final_paratope")
                if spec.depends_on is None:
                    matrix = given.get(rid)
                backend.submit(rid, spec.to_dict(), matrix, runner, drop)
            return
        for rid in list(waiting):
            if submitted >= budget:
                return
            spec = waiting[rid]
            matrix = given.get(rid)
            if spec.depends_on is not None:
                parent = store.records.get(spec.depends_on)
                if parent is None or (
                    parent["status"] == "failed" and spec.depends_on in waiting_or_pending()
                ):
                    continue  # parent still to run
                if parent["status"] != "ok":
                    del waiting[rid]
                    submitted += 1
                    fail(spec, f"depends on {spec.depends_on}, which failed")
                    continue
                matrix = (parent.get("result") or {}).get("final_paratope")
                if matrix is None:
                    del waiting[rid]
                    submitted += 1
                    fail(spec, f"depends on {spec.depends_on}, whose result has no final_paratope")
                    continue
            del waiting[rid]
            submitted += 1
            backend.submit(rid, spec.to_dict(), matrix, runner, drop)

    def waiting_or_pending() -> set[str]:
        return set(waiting) | set(backend.pending.values())

    stopped = False
    try:
        submit_ready()
        while backend.pending:
            for rid, rec, crash in backend.wait():
                if rec is not None:
                    record(rec)
                elif alone[0] == rid:
                    fail(specs[rid], f"{crash or 'worker lost'} (also when run alone)")
                elif rid not in suspects:
                    suspects.append(rid)
                if alone[0] == rid:
                    alone[0] = None
            if backend.broken():
                for rid in backend.restart():
                    if rid not in suspects:
                        suspects.append(rid)
            submit_ready()
        stopped = bool(waiting)
    except KeyboardInterrupt:
        backend.close(cancel=True)
        raise
    finally:
        bar.close()
    if own_backend:
        backend.close()
    return ExperimentOutcome(
        total=len(protocol.runs),
        skipped=skipped,
        ok=counts["ok"],
        failed=counts["failed"],
        wall_s=time.time() - started,
        stopped_early=stopped,
    )
