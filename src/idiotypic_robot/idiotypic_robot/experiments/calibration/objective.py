"""The calibration objective: a normalised distance between a trial's runs and a target table.

A target reads one field of the run summary (`idiotypic run --json`) and aggregates it over the
trial's runs: `mean`, `min` or `max` of a per-run field (`t`, `stalls`, `finished`,
`rates.stalls.change`, ...; true/false count as 1/0, a missing value (null) is skipped), or
`pooled_mean` of a field of every long stall sequence of every run
(`long_stall_sequences.length`), as `idiotypic report` pools them, or `pooled_mean_busy`: the
same over the runs whose `stalls` exceed the trial's mean (the paper took its long stall
sequences from such runs). The distance is

    D = sum_k w_k e_k / sum_k w_k,   e_k = |m_k - v_k| / s_k

with m_k the trial's measure, v_k the target value, w_k its weight and s_k its scale (default
|v_k|: a relative error). A measure with no value at all (no long stall sequence in any run)
gets e_k = `missing_error`. D = 0 is the table exactly; D = 0.1 is 10% off on (weighted) average.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration import checks

TARGET_KEYS = {"field", "stat", "value", "weight", "scale", "note"}
RUN_STATS = ("mean", "min", "max")  # over the runs of a trial
# over the long stall sequences of all runs of a trial, or of its runs with above-mean stalls
SEQUENCE_STATS = ("pooled_mean", "pooled_mean_busy")


@dataclass(frozen=True)
class Target:
    name: str
    field: str
    stat: str
    value: float
    weight: float
    scale: float

    def error(self, measure: float | None, missing_error: float) -> float:
        if measure is None:
            return missing_error
        return abs(measure - self.value) / self.scale


def _flatten(prefix: str, value: Any, scalars: set[str], lists: dict[str, Any]) -> None:
    if isinstance(value, Mapping):
        for key, item in value.items():
            _flatten(f"{prefix}{key}.", item, scalars, lists)
    elif isinstance(value, list):
        lists[prefix[:-1]] = value
    elif value is None or isinstance(value, bool | int | float):
        scalars.add(prefix[:-1])


@cache
def summary_fields() -> tuple[frozenset[str], frozenset[str]]:
    """(per-run numeric fields, long-stall-sequence fields) the run summary holds.

    Read off the summary the metrics code builds for a short example run, so this list can
    never disagree with what `idiotypic run --json` prints.
    """
    from idiotypic_robot.core.antigens import STALLED
    from idiotypic_robot.headless.metrics import ScoreParams, long_sequence, summarise_selections

    stall = {"period": 0, "dominant": STALLED, "stage1_winner": 0, "winner": 0, "reward": 0.0}
    example = summarise_selections([stall, {**stall, "period": 1}], t=1.0, finished=True,
                                   params=ScoreParams(phi=1.0, good_score=1.0, bad_score=2.0))
    example["doorways_passed"] = 0  # added by run_summary, outside the measures of selections
    scalars: set[str] = set()
    lists: dict[str, Any] = {}
    _flatten("", example, scalars, lists)
    sequence: set[str] = set()
    _flatten("long_stall_sequences.", long_sequence([stall, {**stall, "period": 1}]), sequence,
             {})
    return frozenset(scalars), frozenset(sequence)


def parse_target(where: str, name: str, entry: Any) -> Target:
    """One entry of `targets:` (where = 'FILE: targets.NAME')."""
    entry = checks.entry(where, entry, TARGET_KEYS, "field, stat, value, weight")
    for key in ("field", "stat", "value", "weight"):
        if key not in entry:
            raise InputError(f"{where}: missing key {key!r}")
    field, stat = entry["field"], entry["stat"]
    scalars, sequence = summary_fields()
    if stat in RUN_STATS:
        if field not in scalars:
            raise InputError(f"{where}.field: {field!r} is not a numeric field of the run summary "
                             f"(e.g. {', '.join(sorted(scalars)[:6])}, ...)")
    elif stat in SEQUENCE_STATS:
        if field not in sequence:
            raise InputError(f"{where}.field: {field!r} is not a field of a long stall sequence "
                             f"({', '.join(sorted(sequence))})")
    else:
        raise InputError(f"{where}.stat: {stat!r} must be one of "
                         f"{', '.join(RUN_STATS + SEQUENCE_STATS)}")
    value = checks.finite(where, "value", entry["value"])
    weight = checks.finite(where, "weight", entry["weight"])
    if weight < 0:
        raise InputError(f"{where}.weight: {entry['weight']!r} must be >= 0")
    if "scale" in entry:
        scale = checks.finite(where, "scale", entry["scale"])
        if scale <= 0:
            raise InputError(f"{where}.scale: {entry['scale']!r} must be > 0")
    elif value == 0:
        raise InputError(f"{where}.scale: needed when value is 0 (no relative error of 0)")
    else:
        scale = abs(value)
    return Target(name, str(field), str(stat), value, weight, scale)


def _field(result: Mapping[str, Any], dotted: str) -> Any:
    node: Any = result
    for part in dotted.split("."):
        if not isinstance(node, Mapping):
            return None
        node = node.get(part)
    return node


def _as_number(value: Any) -> float | None:
    if value is None:
        return None
    return float(value)


def busy_runs(results: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The runs whose stall count is above the mean stall count of `results`."""
    counts = [float(r.get("stalls") or 0) for r in results]
    if not counts:
        return []
    mean = float(np.mean(counts))
    return [r for r, n in zip(results, counts, strict=True) if n > mean]


def measure(target: Target, results: Sequence[Mapping[str, Any]]) -> float | None:
    """The target's measure over a trial's run summaries (None: no value to aggregate)."""
    if target.stat in SEQUENCE_STATS:
        head, _, key = target.field.partition(".")
        if target.stat == "pooled_mean_busy":
            results = busy_runs(results)
        values = [_as_number(seq.get(key)) for r in results for seq in (r.get(head) or [])]
    else:
        values = [_as_number(_field(r, target.field)) for r in results]
    present = [v for v in values if v is not None]
    if not present:
        return None
    if target.stat == "min":
        return float(np.min(present))
    if target.stat == "max":
        return float(np.max(present))
    return float(np.mean(present))


def distance(
    targets: Sequence[Target], results: Sequence[Mapping[str, Any]], missing_error: float
) -> tuple[float, dict[str, dict[str, Any]]]:
    """D and, per target, its value, the measure reached, the error and the weight."""
    rows: dict[str, dict[str, Any]] = {}
    total = sum(t.weight for t in targets)
    weighted = 0.0
    for t in targets:
        m = measure(t, results)
        e = t.error(m, missing_error)
        weighted += t.weight * e
        rows[t.name] = {"field": t.field, "stat": t.stat, "value": t.value, "reached": m,
                        "error": e, "weight": t.weight}
    return weighted / total, rows


def run_progress(result: Mapping[str, Any], world: Any) -> float:
    """How far a run got, 0 (at the start) to 1 (finished): the fraction of the world's route
    (sim.world.model.route_length: doorway centres in order, then the goal line) it no longer has
    ahead of it. A run that did not finish is credited at most its doorways' share."""
    from idiotypic_robot.sim.world.model import route_left, route_length

    if result.get("finished"):
        return 1.0
    pose = result.get("final_pose")
    if not pose:
        return 0.0
    total = route_length(world)
    left = route_left(world, float(pose[0]), float(pose[1]), int(result["doorways_passed"]))
    return float(min(1.0, max(0.0, 1.0 - left / total))) if total > 0 else 0.0


def trial_value(
    targets: Sequence[Target], results: Sequence[Mapping[str, Any]], missing_error: float,
    gate: Any, world: Any,
) -> tuple[float, dict[str, dict[str, Any]], dict[str, float]]:
    """The value the study minimises, the target rows, and the trial's finished fraction and
    mean progress. Through the gate (finished fraction >= gate.finished) the value is D; short
    of it, gate.offset + (1 - mean progress), worse than any D under the offset."""
    value, rows = distance(targets, results, missing_error)
    finished = float(np.mean([bool(r.get("finished")) for r in results])) if results else 0.0
    progress = float(np.mean([run_progress(r, world) for r in results])) if results else 0.0
    info = {"finished_fraction": finished, "progress": progress, "distance": value}
    if finished < gate.finished:
        value = gate.offset + (1.0 - progress)
    return value, rows, info
