"""`idiotypic experiment PROTOCOL --out DIR`: run a protocol's headless runs, resumably."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path

from idiotypic_robot.errors import InputError


def add_executor_options(parser: argparse.ArgumentParser | argparse._ActionsContainer) -> None:
    """--workers and --scheduler: where runs go (also `idiotypic calibrate`)."""
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="local worker processes (default: CPU count)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="Dask scheduler address")


def add_search_options(parser: argparse.ArgumentParser, what: str, example: str, out: str,
                       count: str, count_help: str, resume_help: str) -> None:
    """The options of a search over many runs (`calibrate`, `evolve`): its file, --out, how
    many rounds (`count`), where runs go, --resume and --no-progress."""
    parser.add_argument(what, help=f"{what} file ({example}) or its name ({Path(example).stem})")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help=f"output dir, e.g. {out}")
    parser.add_argument(f"--{count}", type=int, metavar="N", help=count_help)
    add_executor_options(parser.add_mutually_exclusive_group())
    parser.add_argument("--resume", action="store_true", help=resume_help)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def check_executor_options(args: argparse.Namespace) -> None:
    if args.workers < 1:
        raise InputError(f"--workers {args.workers}: must be >= 1")
    if args.scheduler and "://" not in args.scheduler:
        raise InputError(f"--scheduler {args.scheduler!r}: expected tcp://HOST:PORT")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "experiment",
        help="run an experiment protocol (config/experiments/NAME.yaml) into a results dir",
        description="Run every run of a protocol on a local process pool (default) or a Dask "
        "cluster (--scheduler); each finished run is appended to DIR/results.jsonl at once. "
        "Exit 0: all runs ok; 1: some runs in the results dir failed (recorded; rerun them with "
        "--resume --retry-failed); 2: bad input; 130: stopped (Ctrl-C).",
    )
    from idiotypic_robot.experiments.protocol import available_protocols

    p.add_argument("protocol", help=f"protocol name ({', '.join(available_protocols())}: "
                   "config/experiments/NAME.yaml) or a path to a protocol YAML")
    p.add_argument("--out", required=True, type=Path, help="results dir, e.g. results/main")
    add_executor_options(p)
    p.add_argument("--resume", action="store_true",
                   help="continue a results dir of the same protocol, skipping recorded runs")
    p.add_argument("--retry-failed", action="store_true",
                   help="with --resume: run again the runs recorded as failed")
    p.add_argument("--keep-trajectories", action="store_true",
                   help="store each run's trajectory and selections too (large)")
    p.add_argument("--max-runs", type=int, metavar="N",
                   help="stop after N new runs (the rest is left for --resume)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, runner: Callable[[dict], dict] | None = None) -> int:
    """Run the protocol; `runner` (a module-level function) replaces run_headless (tests inject
    it)."""
    from idiotypic_robot.experiments import generated_worlds
    from idiotypic_robot.experiments.executor import DEFAULT_RUNNER, run_protocol
    from idiotypic_robot.experiments.inputs import check_inputs
    from idiotypic_robot.experiments.protocol import load_protocol, load_settings
    from idiotypic_robot.experiments.stopping import Stopped, stop_signals, stopped_status
    from idiotypic_robot.experiments.store import ResultsStore

    check_executor_options(args)
    if args.max_runs is not None and args.max_runs < 0:
        raise InputError(f"--max-runs {args.max_runs}: must be >= 0")
    settings = load_settings()
    protocol = load_protocol(args.protocol, settings)
    check_inputs(protocol)
    protocol, worlds = generated_worlds.materialise(protocol, args.out)
    meta = {
        "protocol": protocol.name,
        "protocol_hash": protocol.hash,
        "protocol_file": protocol.source,
        "protocol_document": protocol.document,
        "report": protocol.report,
        "phi": protocol.phi,
        "n_runs": len(protocol.runs),
        "run_ids": [r.run_id for r in protocol.runs],
        "keep_trajectories": bool(args.keep_trajectories),
    }
    if worlds:
        meta["generated_worlds"] = generated_worlds.meta_entries(worlds)
    store = ResultsStore(args.out, meta, resume=args.resume)
    try:
        generated_worlds.write_worlds(args.out, worlds)
    except InputError:
        store.close()
        raise
    try:
        with stop_signals():
            outcome = run_protocol(
                protocol,
                store,
                workers=args.workers,
                scheduler=args.scheduler,
                settings=settings,
                keep_trajectories=args.keep_trajectories,
                max_runs=args.max_runs,
                retry_failed=args.retry_failed,
                runner=runner or DEFAULT_RUNNER,
                progress=not args.no_progress,
            )
    except Stopped as stop:
        ok = sum(rec["status"] == "ok" for rec in store.records.values())
        resume = f"idiotypic experiment {args.protocol} --out {args.out} --resume" + (
            " --keep-trajectories" if args.keep_trajectories else "")
        return stopped_status(stop, protocol.name, f"{ok} ok and {len(store.records) - ok} "
                              f"failed of {len(protocol.runs)} runs in {store.path}", resume)
    finally:
        store.close()
    failed_total = sum(rec["status"] != "ok" for rec in store.records.values())
    left = outcome.total - outcome.skipped - outcome.ok - outcome.failed
    print(
        f"{protocol.name}: {outcome.ok} ok, {outcome.failed} failed, {outcome.skipped} already "
        f"recorded, {left} left, {failed_total} failed in all; {outcome.wall_s:.1f} s -> "
        f"{args.out / 'results.jsonl'}",
        file=sys.stderr,
    )
    if outcome.stopped_early:
        print(f"stopped early: rerun with --resume to finish {left} runs", file=sys.stderr)
    return 1 if failed_total else 0
