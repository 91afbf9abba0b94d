"""Loading and validating the data the core runs on: tables, matrices and params files.

Every problem is an InputError naming the file and the row/column or key, never a traceback.
Params files (config/params/) are read by idiotypic_robot.params; `read_yaml` is its reader.
"""

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from idiotypic_robot.errors import InputError
from idiotypic_robot.params.files import read_text, read_yaml
from idiotypic_robot.paths import config_path

N_ANTIBODIES = 16
N_ANTIGENS = 8
ROW_SUM_TOLERANCE = 1e-6
MATRIX_RANGE = (0.0, 1.0)  # every paratope and idiotope entry lies in it
CSV_DECIMALS = 6  # decimals of a matrix written as CSV (`csv_values` gives what reads back)
ANTIBODY_TYPES = ("forward", "wander", "spin", "reverse", "track")
ANTIBODY_TARGETS = ("max_sector", "away_from_min", "marker")


def read_matrix(path: str | Path, *, unit_interval: bool = True) -> np.ndarray:
    """A 16 x 8 matrix from CSV (no header, `#` comment lines), values checked in [0, 1]."""
    path = Path(path)
    lines = read_text(path, what="CSV file").splitlines()
    rows: list[list[float]] = []
    for line_no, line in enumerate(lines, start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        cells = [c.strip() for c in stripped.split(",")]
        row_index = len(rows)
        if len(cells) != N_ANTIGENS:
            raise InputError(
                f"{path}: row {row_index} (line {line_no}) has {len(cells)} columns, "
                f"expected {N_ANTIGENS}"
            )
        values = []
        for col, cell in enumerate(cells):
            try:
                value = float(cell)
            except ValueError:
                raise InputError(
                    f"{path}: row {row_index} column {col}: {cell!r} is not a number"
                ) from None
            if not np.isfinite(value):
                raise InputError(f"{path}: row {row_index} column {col}: {cell!r} is not finite")
            low, high = MATRIX_RANGE
            if unit_interval and not low <= value <= high:
                raise InputError(f"{path}: row {row_index} column {col}: {value} is outside "
                                 f"[{low:g}, {high:g}]")
            values.append(value)
        rows.append(values)
    if len(rows) != N_ANTIBODIES:
        raise InputError(
            f"{path}: has {len(rows)} rows, expected {N_ANTIBODIES} (one per antibody)"
        )
    return np.array(rows, dtype=float)


def read_idiotope(path: str | Path | None = None) -> np.ndarray:
    path = Path(path) if path is not None else config_path("idiotope.csv")
    matrix = read_matrix(path)
    sums = matrix.sum(axis=1)
    for row, total in enumerate(sums):
        if abs(total - 1.0) > ROW_SUM_TOLERANCE:
            raise InputError(f"{path}: row {row} sums to {total:.6f}, expected 1 (idiotope rows)")
    return matrix


def read_paratope(path: str | Path) -> np.ndarray:
    return read_matrix(path)


def _cell(value: float) -> str:
    return f"{value:.{CSV_DECIMALS}f}"


def csv_values(matrix: np.ndarray) -> np.ndarray:
    """The matrix as `write_matrix` then `read_matrix` give it back (CSV_DECIMALS decimals)."""
    values = np.asarray(matrix, dtype=float)
    return np.array([float(_cell(v)) for v in values.ravel()]).reshape(values.shape)


def write_matrix(path: str | Path, matrix: np.ndarray, header: str = "") -> None:
    path = Path(path)
    lines = [f"# {h}" for h in header.splitlines()] if header else []
    lines += [",".join(_cell(v) for v in row) for row in np.asarray(matrix)]
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("\n".join(lines) + "\n")
    except OSError as exc:
        raise InputError(f"{path}: cannot write ({exc.strerror})") from None


def read_vector(
    path: str | Path, length: int = N_ANTIBODIES, name: str = "concentrations"
) -> np.ndarray:
    """A CSV/whitespace list of `length` non-negative numbers (`#` lines are comments)."""
    path = Path(path)
    text = read_text(path, what=f"{name} file")
    cells = [
        c
        for line in text.splitlines()
        if not line.strip().startswith("#")
        for c in line.replace(",", " ").split()
    ]
    if len(cells) != length:
        raise InputError(f"{path}: has {len(cells)} {name}, expected {length}")
    values = []
    for i, cell in enumerate(cells):
        try:
            value = float(cell)
        except ValueError:
            raise InputError(f"{path}: {name} {i}: {cell!r} is not a number") from None
        if not np.isfinite(value) or value < 0:
            raise InputError(f"{path}: {name} {i}: {cell} must be a finite number >= 0")
        values.append(value)
    return np.array(values, dtype=float)


@dataclass(frozen=True, slots=True)
class Antigen:
    id: int
    name: str
    priority: int


@dataclass(frozen=True, slots=True)
class Antibody:
    id: int
    name: str
    type: str
    speed: float  # fraction of max_speed, negative = reverse
    turn_deg: float  # heading change over one period, + = left (CCW)
    target: str | None = None


@dataclass(frozen=True, slots=True)
class AntibodyTable:
    antibodies: tuple[Antibody, ...]
    max_speed: float
    period: float
    obstacle_avoidance: tuple[int, ...]
    track_turn_deg: float

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.antibodies)


def _require(mapping: Mapping, key: str, path: Path, where: str) -> Any:
    if key not in mapping:
        raise InputError(f"{path}: {where}: missing key '{key}'")
    return mapping[key]


def _number(value: Any, path: Path, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise InputError(f"{path}: {where}: {value!r} is not a number")
    return float(value)


def _indexed_items(
    data: Mapping, key: str, count: int, path: Path
) -> list[tuple[int, Mapping, str]]:
    """The `count` mappings listed under `key`, each with `id` equal to its position."""
    items = data.get(key)
    if not isinstance(items, list) or len(items) != count:
        raise InputError(f"{path}: '{key}' must list {count} {key}")
    out = []
    for index, item in enumerate(items):
        where = f"{key}[{index}]"
        if not isinstance(item, Mapping):
            raise InputError(f"{path}: {where} must be a mapping")
        ident = _require(item, "id", path, where)
        if ident != index:
            raise InputError(f"{path}: {where}.id is {ident!r}, expected {index}")
        out.append((index, item, where))
    return out


def read_antigens(path: str | Path | None = None) -> tuple[Antigen, ...]:
    path = Path(path) if path is not None else config_path("antigens.yaml")
    data = read_yaml(path)
    if not isinstance(data, Mapping):
        raise InputError(f"{path}: expected a mapping")
    antigens = []
    for index, item, where in _indexed_items(data, "antigens", N_ANTIGENS, path):
        priority = _require(item, "priority", path, where)
        if not isinstance(priority, int) or isinstance(priority, bool) or priority < 1:
            raise InputError(f"{path}: {where}.priority: {priority!r} is not a positive integer")
        antigens.append(Antigen(index, str(_require(item, "name", path, where)), priority))
    priorities = [a.priority for a in antigens]
    if len(set(priorities)) != len(priorities):
        raise InputError(f"{path}: antigen priorities must be distinct, got {priorities}")
    return tuple(antigens)


def read_antibodies(path: str | Path | None = None) -> AntibodyTable:
    path = Path(path) if path is not None else config_path("antibodies.yaml")
    data = read_yaml(path)
    if not isinstance(data, Mapping):
        raise InputError(f"{path}: expected a mapping")
    antibodies = []
    for index, item, where in _indexed_items(data, "antibodies", N_ANTIBODIES, path):
        kind = _require(item, "type", path, where)
        if kind not in ANTIBODY_TYPES:
            raise InputError(f"{path}: {where}.type: unknown type {kind!r}")
        target = item.get("target")
        if target is not None and target not in ANTIBODY_TARGETS:
            raise InputError(f"{path}: {where}.target: unknown target {target!r}")
        antibodies.append(
            Antibody(
                id=index,
                name=str(_require(item, "name", path, where)),
                type=kind,
                speed=_number(_require(item, "speed", path, where), path, f"{where}.speed"),
                turn_deg=_number(item.get("turn_deg", 0.0), path, f"{where}.turn_deg"),
                target=target,
            )
        )
    max_speed = _number(_require(data, "max_speed", path, "top level"), path, "max_speed")
    period = _number(_require(data, "period", path, "top level"), path, "period")
    if max_speed <= 0 or period <= 0:
        raise InputError(f"{path}: max_speed and period must be > 0")
    raw_avoid = data.get("obstacle_avoidance", [])
    if not isinstance(raw_avoid, list) or not all(
            isinstance(i, int) and not isinstance(i, bool) and 0 <= i < N_ANTIBODIES
            for i in raw_avoid):
        raise InputError(f"{path}: obstacle_avoidance must be a list of antibody ids "
                         f"0-{N_ANTIBODIES - 1}, got {raw_avoid!r}")
    avoid = tuple(raw_avoid)
    track_turn = _number(data.get("track_turn_deg", 30.0), path, "track_turn_deg")
    return AntibodyTable(tuple(antibodies), max_speed, period, avoid, track_turn)
