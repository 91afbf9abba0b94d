"""`idiotypic calibrate FILE --out DIR`: fit S1's free values to the paper's S1 (Optuna study)."""

from __future__ import annotations

import argparse
import sys

from idiotypic_robot.cli.experiment import add_search_options, check_executor_options
from idiotypic_robot.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "calibrate",
        help="fit S1's free values to the paper's S1 figures (Optuna study in DIR/study.db)",
        description="Search the free parameters a calibration file names (reward scales, "
        "antigen thresholds, Table II speeds and turns) for the values whose S1 runs come "
        "closest to its target table. Trials run on a local process pool (default) or a Dask "
        "cluster (--scheduler); each run is appended to DIR/trials/ at once and the study lives "
        "in DIR/study.db (--resume continues it; optuna-dashboard sqlite:///DIR/study.db shows "
        "it). At the end DIR/best/ holds the best trial's config files and its target table. "
        "Exit 0: done; 1: some trials failed (recorded); 2: bad input; 130: stopped (Ctrl-C).",
    )
    add_search_options(p, "calibration", "config/calibration/paper-s1.yaml",
                       "results/calibration", "trials",
                       "finished trials the study should hold (default: the file's "
                       "search.trials); with --resume, a larger N extends a study",
                       "continue the study in DIR (same calibration file and base config)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from idiotypic_robot.experiments.calibration.output import write_best
    from idiotypic_robot.experiments.calibration.plan import load_plan
    from idiotypic_robot.experiments.calibration.search import (
        calibrate,
        kept,
        open_study,
        study_url,
    )
    from idiotypic_robot.experiments.stopping import Stopped, stop_signals, stopped_status

    check_executor_options(args)
    if args.trials is not None and args.trials < 1:
        raise InputError(f"--trials {args.trials}: must be >= 1")
    plan = load_plan(args.calibration)
    goal = args.trials if args.trials is not None else plan.search.trials
    command = f"idiotypic calibrate {args.calibration} --out {args.out} --trials {goal}"
    try:
        with stop_signals():
            outcome = calibrate(plan, args.out, trials=goal, workers=args.workers,
                                scheduler=args.scheduler, resume=args.resume,
                                progress=not args.no_progress)
    except Stopped as stop:
        return stopped_status(stop, plan.name, kept(plan, args.out), f"{command} --resume")
    table = write_best(plan, open_study(plan, args.out, resume=True), args.out, command)
    print(
        f"{plan.name}: {outcome.new} trial(s) run, {outcome.finished} finished in the study "
        f"({outcome.failed} failed); {outcome.wall_s:.1f} s -> {args.out}; view it with "
        f"optuna-dashboard {study_url(args.out)}",
        file=sys.stderr,
    )
    if table is None:
        print("no trial completed: nothing written to best/", file=sys.stderr)
    else:
        print(table, end="")
        print(f"best config files: {args.out / 'best' / 'config'} "
              f"(adopt with: cp -r {args.out / 'best' / 'config'}/. config/)", file=sys.stderr)
    return 1 if outcome.failed else 0
