"""Entry point of `idiotypic`. Sub-commands live in sibling modules exposing `register()`."""

import argparse
import importlib
import sys
from collections.abc import Sequence

from idiotypic_robot.argparsing import Parser
from idiotypic_robot.errors import InputError

# Each module defines `register(subparsers)`; its parsers set `func(args) -> int`. Every parser
# is an argparsing.Parser (one-line errors, no abbreviations, suggestions for typos).
COMMAND_MODULES = (
    "explain",  # idiotypic explain
    "paratope",  # idiotypic paratope generate
    "run",  # idiotypic run
    "render",  # idiotypic render
    "world",  # idiotypic world generate
    "launch",  # idiotypic launch
    "topic",  # idiotypic topic list|echo|hz|info
    "bag",  # idiotypic bag info|play|report|recover
    "experiment",  # idiotypic experiment
    "report",  # idiotypic report
    "calibrate",  # idiotypic calibrate
    "evolve",  # idiotypic evolve
    "demo",  # idiotypic demo (the `make demo` job)
)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="idiotypic",
        description="Idiotypic immune-network robot: core, simulator, graph, bags, experiments.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"idiotypic_robot.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"idiotypic_robot.cli.{name}":
                continue
            raise
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # bad options (one line, status 2) or --help (status 0)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"idiotypic {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
