"""`idiotypic evolve FILE --out DIR`: evolve starting paratopes with a genetic algorithm."""

from __future__ import annotations

import argparse
import sys

from idiotypic_robot.cli.experiment import add_search_options, check_executor_options
from idiotypic_robot.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "evolve",
        help="evolve starting paratopes with a genetic algorithm (config/evolution/NAME.yaml)",
        description="Evolve 16 x 8 starting paratopes: a genetic algorithm (tournament "
        "selection, crossover, mutation, elitism; every rate in the file) whose fitness is the "
        "mean score S of an individual's runs over the file's training worlds x seeds (lower is "
        "better). Runs go to a local process pool (default) or a Dask cluster (--scheduler); "
        "each is appended to DIR/evaluations/results.jsonl at once and every generation is "
        "checkpointed in DIR/generations/ (--resume continues exactly). DIR/best.csv is the "
        "fittest matrix (a paratope CSV for `idiotypic run --paratope` and protocols), "
        "DIR/stats.csv and DIR/fitness.png the fitness per generation. "
        "Exit 0: done; 1: some runs failed (recorded); 2: bad input; 130: stopped (Ctrl-C).",
    )
    add_search_options(p, "evolution", "config/evolution/paratopes.yaml", "results/evolve",
                       "generations",
                       "generations DIR should hold when done (default: the file's "
                       "ga.generations); with --resume, a larger N extends an evolution",
                       "continue the evolution in DIR (same evolution file and inputs)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from idiotypic_robot.experiments.evolution.plan import load_plan
    from idiotypic_robot.experiments.evolution.search import evolve, kept
    from idiotypic_robot.experiments.stopping import Stopped, stop_signals, stopped_status

    check_executor_options(args)
    if args.generations is not None and args.generations < 1:
        raise InputError(f"--generations {args.generations}: must be >= 1")
    plan = load_plan(args.evolution)
    goal = args.generations if args.generations is not None else plan.generations
    command = f"idiotypic evolve {args.evolution} --out {args.out} --generations {goal}"
    try:
        with stop_signals():
            outcome = evolve(plan, args.out, generations=goal, workers=args.workers,
                             scheduler=args.scheduler, resume=args.resume,
                             progress=not args.no_progress, command=command)
    except Stopped as stop:
        return stopped_status(stop, plan.name, kept(args.out), f"{command} --resume")
    best = outcome.best
    print(f"{plan.name}: {outcome.generations} generation(s) in {args.out}, {outcome.new_runs} "
          f"run(s) this time, {outcome.failed} individual evaluation(s) failed; "
          f"{outcome.wall_s:.1f} s", file=sys.stderr)
    if best is None:
        print("no individual was scored: no best.csv", file=sys.stderr)
    else:
        print(f"best: fitness {best['fitness']:.4f} (generation {best['generation']}, "
              f"individual {best['individual']}) -> {args.out / 'best.csv'}; "
              f"stats {args.out / 'stats.csv'}, plot {args.out / 'fitness.png'}")
    return 1 if outcome.failed else 0
