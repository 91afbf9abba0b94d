"""Shorthands for the parameter table's entries (params/table.py, params/tool_table.py): a
double with an optional range, an int, a string with choices, a positive or non-negative
double."""

from __future__ import annotations

import math

from idiotypic_robot.params.group import Entry

INF = math.inf


def _d(name: str, description: str, low: float = -INF, high: float = INF,
       bounds: str = "[]") -> Entry:
    rng = None if (low, high) == (-INF, INF) else (low, high)
    return Entry(name, "double", description, rng, bounds)


def _i(name: str, description: str, low: float, high: float = INF) -> Entry:
    return Entry(name, "int", description, (low, high))


def _s(name: str, description: str, choices: tuple[str, ...] = ()) -> Entry:
    return Entry(name, "string", description, choices=choices)


def _positive(name: str, description: str) -> Entry:
    return _d(name, description, 0.0, INF, "()")


def _non_negative(name: str, description: str) -> Entry:
    return _d(name, description, 0.0, INF, "[)")
