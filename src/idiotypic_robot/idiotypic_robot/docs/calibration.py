"""docs/calibration.md's results, generated from the committed study and reports.

- `study`: what the adopted study holds (docs/calibration/s1/study.db, read-only: its trials by
  state and when they ran) and its best trial (best/trial.json as adopted: trial.json);
- `acceptance`: the adopted S1 against the paper's S1 figures (the calibration's targets,
  targets.json), on the calibration seeds (what the best trial reached) and on the evaluation
  seeds (the `main` protocol's S1 in Maze World: docs/paper-results/report.json), beside the
  issue's acceptance bands (ACCEPTANCE, fixed), each met or not by the numbers.

A new study copied into docs/calibration/s1/, or a new report, changes the words with the
numbers.
"""

from __future__ import annotations

import json
import sqlite3
from collections import Counter
from collections.abc import Callable
from datetime import datetime
from typing import Any

from idiotypic_robot.docs.results import finished, load_report, words
from idiotypic_robot.errors import InputError
from idiotypic_robot.paths import share_dir

STUDY = ("docs", "calibration", "s1")
PAPER_RUNS = 30  # the paper's S1 runs (all finished)
STATES = {"COMPLETE": "complete", "PRUNED": "pruned", "FAIL": "failed", "RUNNING": "running",
          "WAITING": "waiting"}
Band = Callable[[float], bool]
# The acceptance of the adopted S1 on the evaluation seeds: (text, rule).
ACCEPTANCE: dict[str, tuple[str, Band]] = {
    "finished": ("at least 28 of 30", lambda share: share >= 28 / 30),
    "t_mean": ("208-346", lambda v: 208 <= v <= 346),
    "t_max": ("max at most 800", lambda v: v <= 800),
    "stalls_mean": ("34-56", lambda v: 34 <= v <= 56),
    "long_stall_length": ("at least 7", lambda v: v >= 7),
    "long_stall_change": ("at most 30%", lambda v: v <= 30),
}


def _read(name: str) -> dict[str, Any]:
    path = share_dir().joinpath(*STUDY, name)
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None


def _targets() -> dict[str, dict[str, Any]]:
    return {t["name"]: t for t in _read("targets.json")["targets"]}


def _when(stamp: str) -> datetime:
    return datetime.fromisoformat(stamp)


def study() -> str:
    """The study's trials by state and their span, and the adopted trial."""
    path = share_dir().joinpath(*STUDY, "study.db")
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
            rows = db.execute("SELECT state, datetime_start, datetime_complete FROM trials")
            trials = list(rows)
    except sqlite3.Error as exc:
        raise InputError(f"{path}: not an Optuna study ({exc})") from None
    if not trials:
        raise InputError(f"{path}: the study holds no trial")
    states = Counter(STATES.get(state, state.lower()) for state, _, _ in trials)
    start = min(_when(s) for _, s, _ in trials if s)
    end = max(_when(e) for _, _, e in trials if e)
    minutes = (end - start).total_seconds() / 60
    trial = _read("trial.json")
    return (f"The study ([calibration/s1/study.db](calibration/s1/study.db)) holds "
            f"{len(trials)} trials ({words([f'{n} {s}' for s, n in sorted(states.items())])}), "
            f"the first started {start:%Y-%m-%d %H:%M}, the last ended {end:%H:%M} "
            f"({minutes:.0f} min). The best, trial {trial['trial']} (D = "
            f"{trial['distance']:.3f}, {trial['finished_runs']} of {trial['runs_per_trial']} "
            f"calibration runs finished), was adopted.")


def _pair(a: float, b: float, unit: str = "", digits: int = 1) -> str:
    return f"{a:.{digits}f}{unit} / {b:.{digits}f}{unit}"


def _met(key: str, value: float) -> str:
    text, rule = ACCEPTANCE[key]
    return f"{text}: {'met' if rule(value) else 'not met'}"


def acceptance() -> str:
    """The adopted S1 beside the paper's S1 and the acceptance bands."""
    targets, trial = _targets(), _read("trial.json")
    report = load_report()
    s1 = report["table_vii"]["S1"]
    seqs = report["long_stalls"]["all runs"]["S1"]
    rates = report["rates"]["S1"]

    def paper(name: str) -> float:
        return targets[name]["value"]

    def reached(name: str) -> float:
        return targets[name]["reached"]

    done = finished(s1)
    rows = [
        ("runs finished", f"{PAPER_RUNS * paper('finished'):.0f} of {PAPER_RUNS}",
         f"{trial['finished_runs']} of {trial['runs_per_trial']}", f"**{done} of {s1['N']}**",
         _met("finished", done / s1["N"])),
        ("mean t (s)", f"{paper('t_mean'):g}", f"{reached('t_mean'):.1f}",
         f"**{s1['t']['mean']:.1f}**", _met("t_mean", s1["t"]["mean"])),
        ("min / max t (s)", f"{paper('t_min'):g} / {paper('t_max'):g}",
         _pair(reached("t_min"), reached("t_max")), _pair(s1["t"]["min"], s1["t"]["max"]),
         _met("t_max", s1["t"]["max"])),
        ("mean n_s", f"{paper('stalls_mean'):g}", f"{reached('stalls_mean'):.1f}",
         f"**{s1['n_s']['mean']:.1f}**", _met("stalls_mean", s1["n_s"]["mean"])),
        ("long stall sequences: length (periods)", f"{paper('long_stall_length'):g}",
         f"{reached('long_stall_length'):.2f}", f"**{seqs['length']['mean']:.2f}**",
         _met("long_stall_length", seqs["length"]["mean"])),
        ("long stall sequences: change rate", f"{paper('long_stall_change'):g}%",
         f"{reached('long_stall_change'):.1f}%", f"**{seqs['change_rate']['mean']:.1f}%**",
         _met("long_stall_change", seqs["change_rate"]["mean"])),
    ]
    for label, key, over, stall in (
            ("reinforcement success, overall / in stalls", "reinforcement_success",
             "success_overall", "success_stalls"),
            ("antibody change, overall / in stalls", "change", "change_overall", "change_stalls")):
        rows.append((label, _pair(paper(over), paper(stall), "%", 0),
                     _pair(reached(over), reached(stall), "%"),
                     _pair(rates[key]["overall"]["mean"], rates[key]["stalls"]["mean"], "%"),
                     "-"))
    met = sum(cells[4].endswith(": met") for cells in rows)
    lines = [f"| | paper S1 | trial {trial['trial']} (calibration seeds) | S1, evaluation seeds "
             "| acceptance |", "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(cells) + " |" for cells in rows]
    t_times = s1["t"]["mean"] / paper("t_mean")
    n_times = s1["n_s"]["mean"] / paper("stalls_mean")
    change = seqs["change_rate"]["mean"] - paper("long_stall_change")
    lines += ["", f"On the evaluation seeds S1 finished {done} of {s1['N']} runs, in "
              f"{t_times:.2f} times the paper's mean time and with {n_times:.2f} times its mean "
              f"stalls; its long stall sequences change antibody "
              f"{abs(change):.1f} points {'more' if change > 0 else 'less'} often than the "
              f"paper's S1's. Acceptance lines met: {met} of {len(ACCEPTANCE)}."]
    return "\n".join(lines)
