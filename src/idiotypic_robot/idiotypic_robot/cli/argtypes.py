"""argparse `type=` checkers shared by the sub-commands (their errors become one line and exit
status 2). Options that set a parameter use `param_type`, which reads params.table."""

import argparse
import math
from collections.abc import Callable
from typing import Any


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def positive_float(text: str) -> float:
    value = _number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def non_negative_float(text: str) -> float:
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    value = _integer(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def param_type(name: str, node: str | None = None) -> Callable[[str], Any]:
    """An argparse `type=` for parameter `name` of params.table: the text parsed as the
    parameter's type and checked against its range and choices, as every node, the core
    dataclasses and the protocol checker check it."""
    from idiotypic_robot.params import table
    from idiotypic_robot.params.spec import ParameterError, check_value

    entry = table.entry(name, node)
    parse: Callable[[str], Any] = {"double": _number, "int": _integer}.get(entry.type, str)

    def check(text: str) -> Any:
        value = parse(text)
        try:
            return check_value(entry, value)
        except ParameterError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    check.__name__ = name  # argparse names the type in "invalid <name> value" messages
    return check


def param_help(name: str, node: str | None = None) -> str:
    """`--help` text of an option setting parameter `name`: its meaning and range."""
    from idiotypic_robot.params import table
    from idiotypic_robot.params.spec import interval

    entry = table.entry(name, node)
    return f"{entry.description}, range {interval(entry)}" if entry.range else entry.description


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def port_number(text: str) -> int:
    """A TCP port, 0 (any free port) to 65535."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"must be a port in 0..65535, got {text!r}")
    return value


def world_file(text: str) -> str:
    """A world file, or a world's name as protocols give it (`maze`, `maze.yaml`: worlds/)."""
    from idiotypic_robot.paths import WORLD_SUFFIX, world_path

    return _named(text, world_path(), WORLD_SUFFIX, "world")


def paratope_file(text: str) -> str:
    """A paratope CSV, or a paratope's name (`P1`: config/paratope/P1.csv)."""
    from idiotypic_robot.paths import PARATOPE_SUFFIX, config_path

    return _named(text, config_path("paratope"), PARATOPE_SUFFIX, "paratope")


def _named(text: str, folder: Any, suffix: str, what: str) -> str:
    from idiotypic_robot.errors import InputError
    from idiotypic_robot.params.files import named_data_file

    try:
        return str(named_data_file(text, folder, suffix, what))
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
