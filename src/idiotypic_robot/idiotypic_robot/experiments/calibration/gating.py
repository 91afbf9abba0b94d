"""The calibration file's finishing gate (`objective.finish_gate`, `gate_offset`) and its
pruning rungs (`search.prune`), read and checked (one InputError naming the field)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration import checks
from idiotypic_robot.experiments.protocol import _number

PRUNE_KEYS = {"pruner", "after_runs", "startup_trials"}
PRUNERS = ("median", "none")  # Optuna's MedianPruner, or no pruning


@dataclass(frozen=True)
class Gate:
    """Finishing as a gate: a trial whose finished fraction is below `finished` scores
    offset + (1 - mean progress) instead of its distance D (progress: 1 for a finished run,
    else the fraction of the route it covered), so every trial through the gate ranks above
    every trial that is not, and among those the one that got further ranks higher."""

    finished: float  # fraction of runs that must finish (0: no gate)
    offset: float


def parse_prune(where: str, doc: Any, runs: int) -> dict[str, Any]:
    doc = checks.entry(where, doc, PRUNE_KEYS, ", ".join(sorted(PRUNE_KEYS)))
    for key in PRUNE_KEYS:
        if key not in doc:
            raise InputError(f"{where}: missing key {key!r}")
    if doc["pruner"] not in PRUNERS:
        raise InputError(f"{where}.pruner: {doc['pruner']!r} must be one of {', '.join(PRUNERS)}")
    rungs = doc["after_runs"]
    if (not isinstance(rungs, list) or not all(isinstance(r, int) and not isinstance(r, bool)
                                                for r in rungs)
            or rungs != sorted(set(rungs)) or (rungs and not 0 < rungs[0] <= rungs[-1] < runs)):
        raise InputError(f"{where}.after_runs: {rungs!r} must be increasing run counts "
                         f"between 1 and runs_per_trial - 1 ({runs - 1})")
    start = doc["startup_trials"]
    if isinstance(start, bool) or not isinstance(start, int) or start < 0:
        raise InputError(f"{where}.startup_trials: {start!r} must be an integer >= 0")
    return {"pruner": doc["pruner"], "after_runs": tuple(rungs), "prune_startup_trials": start}


def parse_gate(where: str, doc: Mapping[str, Any]) -> Gate:
    finished = _number(where, "finish_gate", doc.get("finish_gate", 0.0))
    if not 0.0 <= finished <= 1.0:
        raise InputError(f"{where}.finish_gate: {finished!r} must be a fraction in [0, 1]")
    offset = _number(where, "gate_offset", doc.get("gate_offset", 10.0))
    if offset <= 0:
        raise InputError(f"{where}.gate_offset: {offset!r} must be > 0")
    return Gate(finished, offset)
