"""`idiotypic demo` (what `make demo` runs): the project in three steps.

1. the explain table of SPEC's worked example (paratope example.csv, antigens 1, 3, 5, S2);
2. a Maze World S3 run through the ROS 2 node graph in lockstep, as fast as it goes, recorded
   to bags/demo-<time>.mcap, with its summary as `idiotypic run` prints it;
3. `idiotypic bag info` of the recording.

Each step is the ordinary sub-command, so the demo shows exactly what a user would type.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from datetime import datetime
from pathlib import Path

from idiotypic_robot.cli.argtypes import param_type, paratope_file, world_file
from idiotypic_robot.discovery import default_discovery_range
from idiotypic_robot.params import table

DEMO_WORLD, DEMO_PARATOPE, DEMO_SYSTEM = "maze", "P4", "S3"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demo", help="worked example, a recorded Maze World S3 graph run, and its bag info",
        description="Explain table of the SPEC worked example, then a full Maze World S3 run "
        "through the node graph (lockstep) recorded to bags/demo-<time>.mcap, its summary and "
        "the bag's info.")
    parser.add_argument("--timeout", type=param_type("timeout"), metavar="S",
                        help="simulated seconds of the run (default: the full run, "
                        f"{table.default('timeout'):g})")
    parser.add_argument("--world", type=world_file, default=world_file(DEMO_WORLD),
                        help=f"world of the run: a name or a YAML file (default {DEMO_WORLD})")
    parser.add_argument("--paratope", type=paratope_file, default=paratope_file(DEMO_PARATOPE),
                        help="starting paratope: a name (config/paratope/NAME.csv) or a CSV "
                        f"file (default {DEMO_PARATOPE})")
    parser.add_argument("--seed", type=param_type("seed"), default=2,
                        help="simulator noise seed (default 2)")
    parser.add_argument("--no-record", action="store_true", help="do not record a bag")
    parser.add_argument("--bags", default="bags", metavar="DIR",
                        help="folder for the recording (default bags/)")
    parser.set_defaults(func=demo)


def _step(title: str, argv: list[str]) -> int:
    from idiotypic_robot.cli.main import main

    print(f"\n== {title}\n$ idiotypic {shlex.join(argv)}", flush=True)
    code = main(argv)
    sys.stdout.flush()
    return code


def demo(args: argparse.Namespace) -> int:
    from idiotypic_robot.paths import config_path

    default_discovery_range()

    code = _step("SPEC worked example: how the network picks an antibody", [
        "explain", "--paratope", str(config_path("paratope", "example.csv")),
        "--antigens", "1,3,5", "--system", "S2"])
    if code:
        return code

    run = ["launch", "--world", args.world, "--system", DEMO_SYSTEM, "--paratope", args.paratope,
           "--seed", str(args.seed),
           "--lockstep", "--real-time-factor", "0"]
    if args.timeout is not None:
        run += ["--timeout", repr(float(args.timeout))]
    bag: Path | None = None
    if not args.no_record:
        bag = Path(args.bags) / f"demo-{datetime.now():%Y%m%d-%H%M%S}.mcap"
        run += ["--record", str(bag)]
    code = _step(f"{Path(args.world).stem}, system {DEMO_SYSTEM}, through the node graph "
                 "(lockstep)", run)
    if code or bag is None:
        return code
    return _step("The recording", ["bag", "info", str(bag)])
