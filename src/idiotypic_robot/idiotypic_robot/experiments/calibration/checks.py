"""The two checks every entry of a calibration file goes through (one error line each)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from idiotypic_robot.errors import InputError


def entry(where: str, value: Any, known: Iterable[str], shape: str) -> Mapping[str, Any]:
    """`value` as a mapping whose keys are all `known` (`shape` says what it should hold)."""
    if not isinstance(value, Mapping):
        raise InputError(f"{where}: {value!r} must be a mapping ({shape})")
    names = sorted(known)
    for key in value:
        if key not in names:
            raise InputError(f"{where}: unknown key {key!r} (known: {', '.join(names)})")
    return value


def finite(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"{where}.{key}: {value!r} is not a finite number")
    return float(value)
