"""runs.csv: one row per finished run of a report, for pandas, R or a spreadsheet.

The spec columns (what was run) come first, then the summary measures (what happened), each
in one unit named by its suffix: `_s` simulated seconds, `_pct` percent (0-100), `_periods`
arbitration periods; a column without a suffix is a count, a flag (true/false) or a name.
An empty cell is a value the run does not have (no Mirror parent, no long stall sequence, a
rate with nothing to count). `score_s`, `good` and `bad` are the report's (S = (phi n_s + t)
/ 2 with the run's phi; good S < good_score, bad S > bad_score of config/score.yaml), so a
table of report.md is a group-by of this file.
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from idiotypic_robot.experiments.report_runs import RATE_KEYS, Run

RUNS_CSV = "runs.csv"


def _spec(key: str) -> Callable[[Run, dict], Any]:
    return lambda run, _settings: run.spec.get(key)


def _result(key: str) -> Callable[[Run, dict], Any]:
    return lambda run, _settings: run.result.get(key)


def _rate(scope: str, key: str) -> Callable[[Run, dict], Any]:
    return lambda run, _settings: run.rate(scope, key)


def _long(key: str) -> Callable[[Run, dict], Any]:
    return lambda run, _settings: (run.result.get("long_stall_summary") or {}).get(key)


def _world_seed(run: Run, _settings: dict) -> Any:
    return (run.spec.get("world_generator") or {}).get("seed")


def _timeout(run: Run, _settings: dict) -> Any:
    """The run's time limit; a protocol without one ran with config/params/control.yaml's."""
    from idiotypic_robot.params import table

    timeout = run.spec.get("timeout")
    return table.default("timeout") if timeout is None else timeout


# (column, value of a run); the order is the file's.
COLUMNS: tuple[tuple[str, Callable[[Run, dict], Any]], ...] = (
    ("run_id", lambda run, _s: run.run_id),
    ("protocol", _spec("protocol")),
    ("group", _spec("group")),
    ("label", _spec("label")),
    ("stage", _spec("stage")),  # first (fresh paratope) or mirror (the Maze run's final one)
    ("world", lambda run, _s: Path(run.spec["world"]).stem),
    ("world_seed", _world_seed),  # generated worlds only
    ("system", _spec("system")),
    ("paratope", _spec("paratope")),
    ("seed", _spec("seed")),
    ("weak", _spec("weak")),
    ("idiotope", lambda run, _s: run.spec.get("idiotope") or "fixed"),
    ("k1", _spec("k1")),
    ("b", _spec("b")),
    ("k2", _spec("k2")),
    ("phi_s", _spec("phi")),  # simulated s one stall counts in S (eq. 17)
    ("timeout_s", _timeout),
    ("depends_on", _spec("depends_on")),  # a Mirror run's Maze run
    ("finished", _result("finished")),
    ("time_s", lambda run, _s: run.t),
    ("stalls", lambda run, _s: int(run.n_s)),
    ("score_s", lambda run, _s: run.score),
    ("good", lambda run, s: run.score < s["good_score"]),
    ("bad", lambda run, s: run.score > s["bad_score"]),
    ("doorways_passed", _result("doorways_passed")),
    ("periods", _result("periods")),
    *((f"{key}_pct", _rate("overall", key)) for key, _ in RATE_KEYS),
    *((f"stall_{key}_pct", _rate("stalls", key)) for key, _ in RATE_KEYS),
    ("long_stall_sequences", _long("count")),
    ("long_stall_mean_length_periods", _long("mean_length")),
    ("long_stall_mean_repeats", _long("mean_repeats")),
    ("long_stall_mean_change_rate_pct", _long("mean_change_rate")),
    ("long_stall_ended_by_difference_pct", _long("ended_by_difference")),
    ("long_stall_untried_success_pct", _long("untried_success")),
)


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_runs_csv(path: Path, runs: Sequence[Run], settings: dict[str, Any]) -> Path:
    """One row per run, in the report's order of runs (a checked write: outputs.py)."""
    from idiotypic_robot.outputs import checked_output

    with checked_output(path, "run table") as tmp, tmp.open("w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow([name for name, _ in COLUMNS])
        for run in runs:
            writer.writerow([_cell(value(run, settings)) for _, value in COLUMNS])
        f.flush()
    return path
