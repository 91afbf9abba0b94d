"""A typed parameter: ROS type name, default, allowed range or choices, and the one check.

No ROS import: the core dataclasses, the CLI's argparse checkers, the protocol checker and
the nodes' declarations all judge a value with `check_value`, so they accept and refuse the
same values. An integer given for a double (`-p b:=80`) is accepted as 80.0, as users expect.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from idiotypic_robot.errors import InputError

PARAM_TYPES = ("bool", "int", "double", "string", "bool[]", "int[]", "double[]", "string[]")
NUMERIC_TYPES = ("int", "double", "int[]", "double[]")
BOUNDS = ("[]", "[)", "(]", "()")  # closed / open ends of a range, as in interval notation


class ParameterError(InputError):
    """A parameter value that cannot be used; the message is one line naming it."""


class Checkable(Protocol):
    """What `check_value` reads of a spec (a ParamSpec, or a table entry without default)."""

    name: str
    type: str
    range: tuple[float, float] | None
    choices: tuple[str, ...]
    bounds: str


def interval(spec: Checkable) -> str:
    """The range as written in messages and docs, e.g. '[0.0, 1.0)' ('' without a range)."""
    if spec.range is None:
        return ""
    return f"{spec.bounds[0]}{spec.range[0]}, {spec.range[1]}{spec.bounds[1]}"


def in_range(spec: Checkable, value: float) -> bool:
    """Whether a number lies in the spec's range (True without a range)."""
    if spec.range is None:
        return True
    low, high = spec.range
    above = value > low if spec.bounds[0] == "(" else value >= low
    below = value < high if spec.bounds[1] == ")" else value <= high
    return above and below


@dataclass(frozen=True, slots=True)
class ParamSpec:
    """A parameter: ROS type name, default, range (with open or closed ends), choices, doc."""

    name: str
    type: str  # one of PARAM_TYPES
    default: Any
    description: str
    range: tuple[float, float] | None = None  # elementwise for arrays; ends per `bounds`
    choices: tuple[str, ...] = ()  # allowed values of a string parameter
    read_only: bool = False
    bounds: str = "[]"  # "[)" = low <= v < high, "(]" = low < v <= high, ...

    def __post_init__(self) -> None:
        if self.type not in PARAM_TYPES:
            raise ValueError(f"parameter {self.name}: unknown type {self.type!r}")
        if self.range is not None and self.type not in NUMERIC_TYPES:
            raise ValueError(f"parameter {self.name}: a range needs a numeric type")
        if self.bounds not in BOUNDS:
            raise ValueError(f"parameter {self.name}: bounds must be one of {BOUNDS}")
        check_value(self, self.default)  # a bad default is a programming error: fail loudly

    def doc(self) -> str:
        """One line for `--help` style listings and docs/parameters.md."""
        extra = []
        if self.range is not None:
            extra.append(f"range {interval(self)}")
        if self.choices:
            extra.append("one of " + "|".join(self.choices))
        if self.read_only:
            extra.append("read-only")
        tail = f" ({'; '.join(extra)})" if extra else ""
        return f"{self.name} ({self.type}, default {self.default!r}){tail}: {self.description}"


def kind_of(value: Any) -> str:
    """The ROS type name of a Python value, as a user would read it."""
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "double"
    if isinstance(value, str):
        return "string"
    if isinstance(value, Sequence | bytes) or hasattr(value, "tolist"):
        items = list(value.tolist() if hasattr(value, "tolist") else value)
        inner = {kind_of(v) for v in items}
        if not inner:
            return "empty array"
        return f"{inner.pop()}[]" if len(inner) == 1 else "mixed array"
    return type(value).__name__


def _coerce_scalar(spec: Checkable, base: str, value: Any) -> Any:
    kind = kind_of(value)
    if base == "double" and kind == "int":
        value = float(value)
    elif kind != base:
        raise ParameterError(
            f"parameter '{spec.name}' must be {spec.type}, got {kind} {value!r}"
        )
    if base == "double" and not math.isfinite(value):
        raise ParameterError(f"parameter '{spec.name}' must be a finite number, got {value!r}")
    if not in_range(spec, value):
        raise ParameterError(
            f"parameter '{spec.name}' = {value!r} is out of range {interval(spec)}"
        )
    if spec.choices and value not in spec.choices:
        raise ParameterError(
            f"parameter '{spec.name}' = {value!r} is not one of {', '.join(spec.choices)}"
        )
    return value


def check_value(spec: Checkable, value: Any) -> Any:
    """Validate `value` for `spec`; return it normalised (ints widened to doubles, lists)."""
    if spec.type.endswith("[]"):
        base = spec.type[:-2]
        if isinstance(value, str | bytes) or not (
            isinstance(value, Sequence) or hasattr(value, "tolist")
        ):
            raise ParameterError(
                f"parameter '{spec.name}' must be {spec.type}, got {kind_of(value)} {value!r}"
            )
        items = list(value.tolist() if hasattr(value, "tolist") else value)
        return [_coerce_scalar(spec, base, v) for v in items]
    return _coerce_scalar(spec, spec.type, value)
