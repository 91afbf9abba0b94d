"""`idiotypic report DIR [DIR ...]`: tables (report.md, report.json), the per-run table
(runs.csv) and figures from results."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "report",
        help="statistics, the paper's Tables VII-XIV and Figs. 3-7 from experiment results",
        description="Read one or more results dirs written by `idiotypic experiment` and write "
        "report.md, report.json, runs.csv (one row per run) and PNG figures. Give `main` "
        "beside `params` or `weak` for the S1/S3 baselines of Tables XI-XIV, and `k1-sweep` "
        "beside `b-sweep` for S1's band.",
    )
    p.add_argument("results", nargs="+", type=Path, help="results dirs, e.g. results/main")
    p.add_argument("--out", type=Path, help="where to write (default: the first results dir)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from idiotypic_robot.experiments.protocol import load_settings
    from idiotypic_robot.experiments.report import build_report

    path, data = build_report(args.results, args.out, load_settings())
    if data["runs_not_run"]:
        print(f"report: warning: {data['runs_not_run']} of the {data['runs_planned']} planned "
              "runs are not in the results yet (an interrupted protocol: `idiotypic experiment "
              "... --resume` runs them); the tables cover the runs recorded", file=sys.stderr)
    print(path, file=sys.stderr)
    return 0
