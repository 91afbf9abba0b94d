"""`idiotypic run`: one headless run of the task, summary as text or one JSON line."""

import argparse
import json
import sys
from typing import Any

from idiotypic_robot.cli.argtypes import param_help, param_type, paratope_file, world_file
from idiotypic_robot.outputs import checked_output
from idiotypic_robot.params import table


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The options `idiotypic run` and `idiotypic launch` share (checked by params.table)."""
    timeout = table.default("timeout")
    parser.add_argument("--world", required=True, type=world_file,
                        help="world: a name (maze, mirror: worlds/NAME.yaml) or a YAML file")
    parser.add_argument("--system", choices=table.SYSTEMS, type=param_type("system"),
                        help="S1, S2 or S3 (default from params)")
    parser.add_argument("--paratope", required=True, type=paratope_file,
                        help="starting 16 x 8 paratope: a name (P1: config/paratope/P1.csv) "
                        "or a CSV file")
    parser.add_argument("--seed", type=param_type("seed"), default=table.default("seed"),
                        help="simulator noise seed")
    parser.add_argument("--weak", action="store_true", help="weak learning scheme")
    parser.add_argument("--idiotope", choices=table.IDIOTOPE_MODES, type=param_type("idiotope"),
                        help="fixed (Table IV) or variable (random start developed by negative "
                        "scores, paper VII-B; S2/S3); default from params")
    parser.add_argument("--k1", type=param_type("k1"), help=param_help("k1"))
    parser.add_argument("--b", type=param_type("b"), help=param_help("b"))
    parser.add_argument("--k2", type=param_type("k2"), help=param_help("k2"))
    parser.add_argument("--timeout", type=param_type("timeout"),
                        help=f"simulated seconds (default {timeout:g}, config/params/control.yaml)")
    parser.add_argument("--params", metavar="F", action="append", default=[],
                        help="ROS 2 params file of the graph's nodes (repeatable; later files "
                        "win, options win over files): `launch` passes it to every node, "
                        "`run` reads the same values")
    parser.add_argument("--save-paratope", metavar="F", help="write the final paratope here")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON line")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("run", help="one headless run of the task (no ROS)")
    add_run_arguments(parser)
    parser.set_defaults(func=run)


def run_config(args: argparse.Namespace) -> dict[str, Any]:
    """The headless run's config: the options, and what the --params files change
    (params.overlay: the graph's values, as `idiotypic launch --params` gives them)."""
    from idiotypic_robot.params.overlay import run_overlay

    overlay = run_overlay(args.params)
    return {
        "config_files": overlay.documents or None,
        "idiotope": overlay.idiotope_file,
        "world": args.world,
        "system": args.system,
        "paratope": args.paratope,
        "seed": args.seed,
        "weak": args.weak,
        "idiotope_mode": args.idiotope,
        "k1": args.k1,
        "b": args.b,
        "k2": args.k2,
        "timeout": args.timeout,
    }


def report(summary: dict[str, Any], args: argparse.Namespace) -> None:
    """Print the summary, then write --save-paratope (an InputError after the summary is out,
    so a run is never lost to an unwritable path)."""
    print_summary(summary, args)
    sys.stdout.flush()
    if args.save_paratope:
        import numpy as np  # here: `launch` and `run` parse their options without numpy

        from idiotypic_robot.core.tables import write_matrix

        with checked_output(args.save_paratope, "paratope") as tmp:
            write_matrix(
                tmp,
                np.asarray(summary["final_paratope"]),
                f"Final paratope of a {summary['system']} run in {summary['world']} "
                f"(seed {summary['seed']}).",
            )


def print_summary(summary: dict[str, Any], args: argparse.Namespace) -> None:
    if args.json:
        print(json.dumps(summary, separators=(",", ":")))
        return
    overall = summary["rates"]["overall"]
    state = "finished" if summary["finished"] else "NOT finished (timeout)"
    print(
        f"{summary['system']} in {summary['world']}: {state} at t = {summary['t']:.1f} s, "
        f"stalls n_s = {summary['stalls']}, score S = {summary['score']:.1f} "
        f"(phi {summary['phi']:.2f}), doorways passed {summary['doorways_passed']}"
    )
    print(
        "rates: "
        + ", ".join(f"{k} {v:.1f}%" if v is not None else f"{k} -" for k, v in overall.items())
    )


def run(args: argparse.Namespace) -> int:
    from idiotypic_robot.headless.runner import run_headless

    summary = run_headless(run_config(args))
    if args.json:
        state = "finished" if summary["finished"] else "timed out"
        print(f"run: {state} at t = {summary['t']:.1f} s", file=sys.stderr)
    report(summary, args)
    return 0
