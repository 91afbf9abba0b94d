"""Entry point of `idiotypic`. Sub-commands live in sibling modules exposing `register()`.

`main` imports only the module of the sub-command named on the command line (the others get
an empty parser of their name, so the choice stays checked); `idiotypic --help`, a bad or a
missing sub-command build them all.
"""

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
    "daemon",  # idiotypic daemon status|start|stop (the topic tools' graph daemon)
    "bag",  # idiotypic bag info|record|play|report|recover
    "experiment",  # idiotypic experiment
    "report",  # idiotypic report
    "anatomy",  # idiotypic anatomy (where a run's time went)
    "calibrate",  # idiotypic calibrate
    "evolve",  # idiotypic evolve
    "demo",  # idiotypic demo (the `make demo` job)
)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The whole parser; with `only`, that sub-command's in full and the others' names."""
    parser = Parser(
        prog="idiotypic",
        description="Idiotypic immune-network robot: core, simulator, graph, bags, experiments.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        if only is not None and name != only:
            subparsers.add_parser(name)
            continue
        try:
            module = importlib.import_module(f"idiotypic_robot.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"idiotypic_robot.cli.{name}":
                continue
            raise
        module.register(subparsers)
    return parser


def command_named(argv: Sequence[str]) -> str | None:
    """The sub-command the arguments name (the first one not an option), if it is one."""
    first = next((a for a in argv if not a.startswith("-")), None)
    return first if first in COMMAND_MODULES else None


def _exit_at_once(code: int) -> None:
    """End the program now: a command whose ROS contexts are shut down (`exit_at_once` in its
    parser's defaults) skips the interpreter's teardown of the middleware (~0.2 s)."""
    import os

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    argv_given = argv
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(command_named(argv))
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # bad options (one line, status 2) or --help (status 0)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        code = int(args.func(args) or 0)
        if argv_given is None and getattr(args, "exit_at_once", False):
            _exit_at_once(code)
        return code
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
