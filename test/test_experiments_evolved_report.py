"""The `evolved` report: an evolved paratope's runs against P1-P5 pooled, per world."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from results_helpers import write_results
from scipy import stats as sps

from idiotypic_robot.cli.main import main as cli_main

PHI = 9.67


def _run(world: str, paratope: str, seed: int, t: float, stalls: int) -> dict:
    rid = f"{world}/{paratope}/s{seed}"
    spec = {"run_id": rid, "protocol": "evolved", "group": f"{world}-{paratope}",
            "label": f"{paratope} {world}", "system": "S3", "world": f"{world}.yaml",
            "stage": "first", "paratope": paratope, "seed": seed, "weak": False, "k1": 0.625,
            "b": 80.0, "k2": 0.05, "timeout": None, "phi": PHI, "depends_on": None}
    return {"run_id": rid, "status": "ok", "spec": spec,
            "result": {"finished": t < 1200, "t": t, "stalls": stalls, "rates": {}}}


def _report(tmp_path: Path, lines: list[dict]) -> dict:
    folder = write_results(tmp_path / "evolved", "evolved", ["summary", "evolved"], lines, PHI)
    assert cli_main(["report", str(folder)]) == 0
    assert "Evolved starting paratope vs P1-P5" in (folder / "report.md").read_text()
    return json.loads((folder / "report.json").read_text())["evolved_evolved_tests"]


def test_a_clearly_better_paratope_is_significant_and_the_p_is_welchs(tmp_path: Path) -> None:
    lines, paper = [], []
    for seed in range(6):
        lines.append(_run("maze", "evolved", seed, 300.0 + 10 * seed, 10 + seed))
        for k in range(1, 6):
            run = _run("maze", f"P{k}", seed, 1100.0 + 7 * k + seed, 90 + 3 * k - seed)
            lines.append(run)
            paper.append(run)
    res = _report(tmp_path, lines)["evolved (maze) < P1-P5 (maze)"]["S"]

    def score(r: dict) -> float:
        return (PHI * r["result"]["stalls"] + r["result"]["t"]) / 2

    mine = [score(r) for r in lines if r["spec"]["paratope"] == "evolved"]
    expected = sps.ttest_ind(mine, [score(r) for r in paper], equal_var=False,
                             alternative="less")
    assert res["p"] == pytest.approx(float(expected.pvalue)) and res["significant"] == 0.99


def test_the_same_runs_under_another_name_are_not_better(tmp_path: Path) -> None:
    lines = []
    for seed in range(6):
        for k in range(1, 6):
            t, stalls = 900.0 + 13 * ((seed * 5 + k) % 7), 40 + (seed * 3 + k) % 11
            lines.append(_run("mirror", f"P{k}", seed, t, stalls))
            if k == 3:  # the "evolved" paratope is P3 again
                lines.append(_run("mirror", "evolved", seed, t, stalls))
    res = _report(tmp_path, lines)["evolved (mirror) < P1-P5 (mirror)"]["S"]
    assert res["significant"] is None
