"""Free parameters of a calibration: where each lives in a config file, its range, how sampled.

A parameter names a value in a YAML file under config/: a key of a ROS 2 params file's node
section (`node` + `key`), a top-level key (`key` alone), or a field of one row of a table
(`table` + `row` + `field`; row = position in the list, which is the id in the id-indexed
tables). It is sampled in [low, high] (`log` for a log scale, `type: int` for integers), from
`choices` (a list, or a mapping label -> value), or as a factor of another parameter (`of`):
value = factor x that parameter's value, the factor sampled in [low, high] or fixed (`factor`).
A parameter with `enabled: false` is checked for its form only and left out of the search.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration import checks

PARAMETER_KEYS = {
    "file", "node", "key", "table", "row", "field", "low", "high", "log", "type", "of", "factor",
    "choices", "enabled", "note",
}
TYPES = ("float", "int")
ROS_SECTION = "ros__parameters"
SIGNIFICANT_DIGITS = 6  # sampled floats are rounded to this before use: files show what ran


@dataclass(frozen=True)
class Address:
    """Where a value lives: `file` under config/ and the path of keys/indices inside it."""

    file: str
    path: tuple[str | int, ...]

    def __str__(self) -> str:
        inner = ".".join(f"[{p}]" if isinstance(p, int) else str(p) for p in self.path)
        return f"{self.file} {inner.replace('.[', '[')}"


@dataclass(frozen=True)
class FreeParameter:
    name: str
    address: Address
    base: Any  # the value in the base config file
    kind: str  # "float", "int", "choice" or "factor" (value = factor x `of`)
    low: float | None = None
    high: float | None = None
    log: bool = False
    of: str | None = None
    factor: float | None = None  # a fixed factor: nothing sampled
    choices: Mapping[str, Any] | None = None
    enabled: bool = True

    @property
    def sampled(self) -> bool:
        """Whether the study holds a value for it (a fixed-factor parameter has none)."""
        return self.enabled and self.factor is None


def get_at(document: Any, path: Sequence[str | int]) -> Any:
    node = document
    for part in path:
        node = node[part]
    return node


def set_at(document: Any, path: Sequence[str | int], value: Any) -> None:
    get_at(document, path[:-1])[path[-1]] = value


def rounded(value: float) -> float:
    return float(f"{value:.{SIGNIFICANT_DIGITS}g}")


def _address(where: str, entry: Mapping[str, Any], bases: Mapping[str, Any]) -> Address:
    """The entry's address, checked against the base file (which must hold the value)."""
    file = entry.get("file")
    if not isinstance(file, str) or not file:
        raise InputError(f"{where}.file: {file!r} must name a YAML file under config/")
    if file not in bases:
        raise InputError(f"{where}.file: {file!r}: no such file under config/")
    document = bases[file]
    has_key, has_table = "key" in entry, "table" in entry
    if has_key == has_table:
        raise InputError(f"{where}: give either key (with node for a params file) or "
                         "table + row + field")
    if has_key:
        key = entry["key"]
        if not isinstance(key, str) or not key:
            raise InputError(f"{where}.key: {key!r} must be a non-empty string")
        node = entry.get("node")
        if node is None:
            path: tuple[str | int, ...] = (key,)
            holder, name = document, "the top level"
        else:
            if not isinstance(node, str) or not isinstance(document, Mapping) or not isinstance(
                document.get(node), Mapping
            ) or not isinstance(document[node].get(ROS_SECTION), Mapping):
                raise InputError(f"{where}.node: {node!r} is not a node section of {file}")
            path = (node, ROS_SECTION, key)
            holder, name = document[node][ROS_SECTION], f"node {node}"
        if not isinstance(holder, Mapping) or key not in holder:
            raise InputError(f"{where}.key: {key!r} is not a key of {file} ({name})")
        return Address(file, path)
    if "node" in entry:
        raise InputError(f"{where}.node: not used with table (a table row's field)")
    table, row, field = entry.get("table"), entry.get("row"), entry.get("field")
    rows = document.get(table) if isinstance(document, Mapping) and isinstance(table, str) else None
    if not isinstance(rows, list):
        raise InputError(f"{where}.table: {table!r} is not a table (list) of {file}")
    if isinstance(row, bool) or not isinstance(row, int) or not 0 <= row < len(rows):
        raise InputError(f"{where}.row: {row!r} is not a row of {file} {table} "
                         f"(0..{len(rows) - 1})")
    if not isinstance(field, str) or not isinstance(rows[row], Mapping) or field not in rows[row]:
        raise InputError(f"{where}.field: {field!r} is not a field of {file} {table}[{row}]")
    return Address(file, (table, row, field))


def parse_parameter(
    where: str, name: str, entry: Any, bases: Mapping[str, Any]
) -> FreeParameter:
    """One entry of `parameters:` (where = 'FILE: parameters.NAME')."""
    entry = checks.entry(where, entry, PARAMETER_KEYS, "file, key/table, low, high, ...")
    enabled = entry.get("enabled", True)
    if not isinstance(enabled, bool):
        raise InputError(f"{where}.enabled: {enabled!r} must be true or false")
    if enabled:
        address = _address(where, entry, bases)
        base = get_at(bases[address.file], address.path)
    else:  # switched off: its key may not exist yet (e.g. one another change will add)
        address, base = Address(str(entry.get("file")), ()), None
    log = entry.get("log", False)
    if not isinstance(log, bool):
        raise InputError(f"{where}.log: {log!r} must be true or false")
    of = entry.get("of")
    if of is not None and (not isinstance(of, str) or of == name):
        raise InputError(f"{where}.of: {of!r} must name another parameter")
    if "choices" in entry:
        for key in ("low", "high", "log", "of", "factor", "type"):
            if key in entry:
                raise InputError(f"{where}.{key}: not used with choices")
        choices = entry["choices"]
        if isinstance(choices, list):
            choices = {str(c): c for c in choices}
        if not isinstance(choices, Mapping) or not choices:
            raise InputError(f"{where}.choices: {entry['choices']!r} must be a non-empty list "
                             "or mapping label -> value")
        labels = [str(label) for label in choices]
        if len(set(labels)) != len(labels):
            raise InputError(f"{where}.choices: labels repeat ({labels})")
        return FreeParameter(name, address, base, "choice",
                             choices={str(k): v for k, v in choices.items()}, enabled=enabled)
    if "factor" in entry:
        if of is None:
            raise InputError(f"{where}.factor: needs `of` (the parameter it multiplies)")
        for key in ("low", "high", "log", "type"):
            if key in entry:
                raise InputError(f"{where}.{key}: not used with a fixed factor")
        factor = checks.finite(where, "factor", entry["factor"])
        return FreeParameter(name, address, base, "factor", of=of, factor=factor,
                             enabled=enabled)
    for key in ("low", "high"):
        if key not in entry:
            raise InputError(f"{where}: missing key {key!r} (or give choices)")
    low = checks.finite(where, "low", entry["low"])
    high = checks.finite(where, "high", entry["high"])
    if low >= high:
        raise InputError(f"{where}: low {entry['low']!r} >= high {entry['high']!r}")
    if log and low <= 0:
        raise InputError(f"{where}.low: {entry['low']!r} must be > 0 with log: true")
    kind = entry.get("type", "float")
    if kind not in TYPES:
        raise InputError(f"{where}.type: {kind!r} must be one of {', '.join(TYPES)}")
    if kind == "int":
        if of is not None:
            raise InputError(f"{where}.type: int is not used with `of` (a factor is a float)")
        if low != int(low) or high != int(high):
            raise InputError(f"{where}: int bounds {entry['low']!r}, {entry['high']!r} must be "
                             "whole numbers")
    return FreeParameter(name, address, base, "factor" if of is not None else kind, low=low,
                         high=high, log=log, of=of, enabled=enabled)


def dependency_order(where: str, params: Sequence[FreeParameter]) -> list[FreeParameter]:
    """Enabled parameters, each after the one it is a factor of; refuses loops and bad refs."""
    by_name = {p.name: p for p in params if p.enabled}
    for p in by_name.values():
        if p.of is None:
            continue
        target = by_name.get(p.of)
        if target is None:
            raise InputError(f"{where}.{p.name}.of: {p.of!r} is not an enabled parameter")
        if target.kind == "choice":
            raise InputError(f"{where}.{p.name}.of: {p.of!r} is a choice, not a number")
    ordered: list[FreeParameter] = []
    state: dict[str, str] = {}

    def visit(p: FreeParameter) -> None:
        if state.get(p.name) == "done":
            return
        if state.get(p.name) == "visiting":
            raise InputError(f"{where}.{p.name}.of: parameters are factors of each other")
        state[p.name] = "visiting"
        if p.of is not None:
            visit(by_name[p.of])
        state[p.name] = "done"
        ordered.append(p)

    for p in by_name.values():
        visit(p)
    return ordered


def resolve(params: Sequence[FreeParameter], sampled: Mapping[str, Any]) -> dict[str, Any]:
    """The value each enabled parameter gets from the study's sampled values (dependency order)."""
    values: dict[str, Any] = {}
    for p in params:
        if p.kind == "choice":
            assert p.choices is not None
            values[p.name] = copy.deepcopy(p.choices[str(sampled[p.name])])
        elif p.kind == "factor":
            factor = p.factor if p.factor is not None else float(sampled[p.name])
            values[p.name] = rounded(factor * values[str(p.of)])
        elif p.kind == "int":
            values[p.name] = int(sampled[p.name])
        else:
            values[p.name] = rounded(float(sampled[p.name]))
    return values


def base_sample(params: Sequence[FreeParameter]) -> dict[str, Any]:
    """The sampled values that give each parameter its base file's value, where that value is
    one the search can take (in range; a choice's label; a factor of the base of `of`); the
    others are left out, to be sampled."""
    out: dict[str, Any] = {}
    bases = {p.name: p.base for p in params}
    for p in params:
        if not p.sampled:
            continue
        if p.kind == "choice":
            labels = [k for k, v in (p.choices or {}).items() if v == p.base]
            if labels:
                out[p.name] = labels[0]
            continue
        if p.kind == "factor":
            of = bases.get(str(p.of))
            if not isinstance(of, int | float) or of == 0:
                continue
            value: float = float(p.base) / float(of)
        else:
            value = float(p.base)
        if float(p.low or 0.0) <= value <= float(p.high or 0.0):
            out[p.name] = round(value) if p.kind == "int" else value
    return out


def value_range(params: Sequence[FreeParameter]) -> dict[str, tuple[Any, Any]]:
    """Smallest and largest value each numeric parameter can take (interval arithmetic)."""
    out: dict[str, tuple[Any, Any]] = {}
    for p in params:
        if p.kind == "choice":
            continue
        if p.kind == "factor":
            lo_of, hi_of = out[str(p.of)]
            factors = (p.factor, p.factor) if p.factor is not None else (p.low, p.high)
            products = [rounded(float(f) * v) for f in factors for v in (lo_of, hi_of)]
            out[p.name] = (min(products), max(products))
        elif p.kind == "int":
            out[p.name] = (int(p.low or 0), int(p.high or 0))
        else:
            out[p.name] = (float(p.low or 0.0), float(p.high or 0.0))
    return out


def documents(
    params: Sequence[FreeParameter], values: Mapping[str, Any], bases: Mapping[str, Any]
) -> dict[str, Any]:
    """The base documents of the files the parameters live in, with their values set."""
    out = {p.address.file: copy.deepcopy(bases[p.address.file]) for p in params if p.enabled}
    for p in params:
        if p.enabled and p.name in values:
            set_at(out[p.address.file], p.address.path, values[p.name])
    return out
