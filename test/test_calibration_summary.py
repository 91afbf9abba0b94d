"""The calibrate summary names the best trial and says what its value is: the distance D, or
the finishing gate's score (gate_offset + 1 - progress) with D beside it (issue 27 friction 7:
`Distance D = 10.6388` was printed above a table whose errors average about 0.94)."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
import yaml

from idiotypic_robot.cli.main import main as cli_main
from idiotypic_robot.experiments.calibration.output import targets_markdown, write_best
from idiotypic_robot.experiments.calibration.plan import CalibrationPlan, load_plan
from idiotypic_robot.paths import config_path

PAPER = config_path("calibration", "paper-s1.yaml")


@pytest.fixture(scope="module")
def plan() -> CalibrationPlan:
    return load_plan(str(PAPER))  # finish_gate 0.9, gate_offset 10


def rows(plan: CalibrationPlan, error: float) -> dict[str, dict[str, Any]]:
    return {t.name: {"field": t.field, "stat": t.stat, "value": t.value, "reached": t.value,
                     "error": error, "weight": t.weight} for t in plan.targets}


def midpoints(plan: CalibrationPlan) -> dict[str, Any]:
    """A value for every sampled parameter (the first choice, else its range's middle)."""
    out: dict[str, Any] = {}
    for p in plan.parameters:
        if not p.sampled:
            continue
        if p.kind == "choice":
            out[p.name] = next(iter(p.choices or {}))
        else:
            mid = (float(p.low or 0.0) + float(p.high or 0.0)) / 2
            out[p.name] = round(mid) if p.kind == "int" else mid
    return out


def value_summary(plan: CalibrationPlan, best: Any) -> str:
    """The summary's line about the best trial's value (the third of targets.md)."""
    return targets_markdown(plan, best).splitlines()[2]


def trial(plan: CalibrationPlan, number: int, value: float, finished: int, runs: int = 20,
          progress: float | None = None, distance: float | None = None) -> SimpleNamespace:
    attrs: dict[str, Any] = {"targets": rows(plan, 0.9412), "finished_runs": finished,
                             "runs": runs}
    if distance is not None:  # a study of today; older ones lack these three
        attrs.update(distance=distance, finished_fraction=finished / runs,
                     progress=progress)
    return SimpleNamespace(number=number, value=value, user_attrs=attrs,
                           params=midpoints(plan))


def test_a_gated_best_trial_says_its_value_is_the_gates_score(plan):
    best = trial(plan, 7, 10.6388, finished=3, progress=0.3612, distance=0.9412)
    text = value_summary(plan, best)
    assert text.startswith("Best trial 7: value 10.6388 is the finishing gate's score, not a "
                           "distance: only 3 of its 20 runs finished, fewer than the 18 "
                           "finish_gate 0.9 asks, so it scores gate_offset 10 + 1 - mean "
                           "progress 0.3612. Its distance D = 0.9412 (weighted mean of "
                           "|reached - target| / scale over the table below"), text
    assert "\n" not in text
    table = targets_markdown(plan, best)
    assert table.splitlines()[0] == "# Calibration paper-s1: best trial 7"
    assert "Distance D = 10.6388" not in table and "D = 10.6388" not in table
    # the table's errors average to the D the line prints
    lines = [line for line in table.splitlines() if line.startswith("| t_mean")]
    assert lines and "| 0.941 |" in lines[0]


def test_a_best_trial_through_the_gate_says_its_value_is_d(plan):
    best = trial(plan, 366, 0.5372, finished=20, progress=1.0, distance=0.5372)
    text = value_summary(plan, best)
    assert text.startswith("Best trial 366: value 0.5372 = its distance D (weighted mean"), text
    assert text.endswith("; 20 of its 20 runs finished (finish_gate 0.9 passed)."), text
    assert "gate's score" not in text


def test_a_trial_of_an_older_study_gets_d_from_its_rows(plan):
    """Before the gate a trial had no distance/finished_fraction attrs: D from its target
    rows (their weighted mean error), the gate from finished_runs / runs."""
    best = trial(plan, 3, 10.5, finished=0)
    text = value_summary(plan, best)
    assert "is the finishing gate's score" in text and "gate_offset 10 + 1 - mean progress." in text
    assert "Its distance D = 0.9412" in text
    refused = SimpleNamespace(number=4, value=11.0, user_attrs={"error": "world refused: x"})
    assert value_summary(plan, refused) == ("Best trial 4: value 11.0000, no distance D "
                                            "(world refused: x).")


def test_best_files_say_value_and_distance_apart(plan, tmp_path: Path):
    best = trial(plan, 7, 10.6388, finished=3, progress=0.3612, distance=0.9412)
    table = write_best(plan, SimpleNamespace(best_trial=best), tmp_path, "idiotypic calibrate x")
    assert table is not None and "Best trial 7" in table
    folder = tmp_path / "best"
    for name in ("targets.json", "trial.json"):
        data = json.loads((folder / name).read_text())
        assert (data["trial"], data["value"], data["value_is"], data["distance"]) == \
            (7, 10.6388, "finish_gate", 0.9412), name
    header = (folder / "config" / "params" / "learning.yaml").read_text().splitlines()[0]
    assert "value 10.6388 (the finishing gate's score), distance D 0.9412" in header, header


def test_cli_prints_the_best_trial_and_what_its_value_is(tmp_path: Path, capsys):
    """Twenty 1 s runs: none finishes, so the one trial is short of the gate."""
    doc = yaml.safe_load(PAPER.read_text())
    doc.update(name="tiny", paratopes=["P1", "P2", "P3", "P4", "P5"],
               seeds=[100, 101, 102, 103], runs_per_trial=20, timeout=1.0)
    doc["search"]["prune"] = {"pruner": "none", "after_runs": [1], "startup_trials": 0}
    path = tmp_path / "cal.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    code = cli_main(["calibrate", str(path), "--out", str(tmp_path / "o"), "--trials", "1",
                     "--workers", "1", "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0
    line = out.splitlines()[2]
    assert line.startswith("Best trial 0: value 1") and "is the finishing gate's score" in line
    assert "only 0 of its 20 runs finished" in line and "Its distance D = " in line, line
    d = float(line.split("Its distance D = ")[1].split()[0])
    data = json.loads((tmp_path / "o" / "best" / "targets.json").read_text())
    assert d == pytest.approx(data["distance"], abs=5e-5) and d < data["value"] - 9
