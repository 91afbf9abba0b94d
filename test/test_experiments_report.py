"""`idiotypic report` on synthetic results whose statistics the test computes independently.

Means/SDs come from the `statistics` module, Welch's t and df from their formulas, and the
one-tailed p-value from a numerical integral of the t density (not scipy), so the report's
numbers are checked against a second implementation.
"""

from __future__ import annotations

import json
import math
import random
import shutil
import statistics
from pathlib import Path

import numpy as np
import pytest
from results_helpers import write_results

from idiotypic_robot.cli.main import main as cli_main

PHI = 9.0


def _rates(rng: random.Random) -> dict:
    return {k: round(rng.uniform(0, 100), 3) for k in
            ("reinforcement_success", "change", "idiotypic_difference", "difference_success")}


def _write(folder: Path, protocol: str, report: list[str], runs: list[dict]) -> None:
    write_results(folder, protocol, report, [
        {"run_id": r["spec"]["run_id"], "status": r.get("status", "ok"), "spec": r["spec"],
         "result": r.get("result"), "error": r.get("error")} for r in runs], PHI)


def _spec(protocol, group, system, stage, seed, k1=0.625, b=80.0, weak=False, depends=None):
    world = "maze.yaml" if stage == "first" else "mirror.yaml"
    rid = f"{group}/{Path(world).stem}/P1/s{seed}/k1={k1:.3f}/b={b:g}"
    return {"run_id": rid, "protocol": protocol, "group": group, "label": group,
            "system": system, "world": world, "stage": stage, "paratope": "P1", "seed": seed,
            "weak": weak, "k1": k1, "b": b, "k2": 0.05, "timeout": 900.0, "phi": PHI,
            "depends_on": depends}


def _result(rng: random.Random, shift: float) -> dict:
    seqs = [{"start_period": i, "length": rng.randint(2, 9), "repeats": rng.randint(0, 4),
             "change_rate": rng.uniform(0, 100), "ended_by_difference": rng.random() < 0.5,
             "untried_success": rng.random() < 0.3} for i in range(rng.randint(0, 4))]
    return {"finished": True, "t": rng.uniform(150, 450) - shift, "stalls": rng.randint(2, 60),
            "rates": {"overall": _rates(rng), "stalls": _rates(rng)},
            "long_stall_sequences": seqs}


@pytest.fixture()
def main_results(tmp_path: Path) -> tuple[Path, list[dict]]:
    rng = random.Random(7)
    runs = []
    for system, shift in (("S1", 0.0), ("S2", 40.0), ("S3", 90.0)):
        for seed in range(10):
            first = {"spec": _spec("main", system, system, "first", seed),
                     "result": _result(rng, shift)}
            runs.append(first)
            runs.append({"spec": _spec("main", system, system, "mirror", seed,
                                       depends=first["spec"]["run_id"]),
                         "result": _result(rng, shift + 20)})
    runs.append({"spec": _spec("main", "S2", "S2", "first", 99), "status": "failed",
                 "error": "RuntimeError: synthetic", "result": None})
    _write(tmp_path / "main", "main", ["main", "summary"], runs)
    return tmp_path / "main", runs


def _S(r: dict) -> float:
    return (PHI * r["result"]["stalls"] + r["result"]["t"]) / 2


def _t_cdf(x: float, df: float) -> float:
    grid = np.linspace(-80.0, x, 400_001)
    logc = math.lgamma((df + 1) / 2) - math.lgamma(df / 2) - 0.5 * math.log(df * math.pi)
    pdf = np.exp(logc - (df + 1) / 2 * np.log1p(grid**2 / df))
    return float(np.sum((pdf[1:] + pdf[:-1]) / 2 * np.diff(grid)))


def _welch_less(a: list[float], b: list[float]) -> tuple[float, float, float]:
    va, vb = statistics.variance(a) / len(a), statistics.variance(b) / len(b)
    t = (statistics.mean(a) - statistics.mean(b)) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    return t, df, _t_cdf(t, df)


def test_main_tables_match_independent_statistics(main_results):
    folder, runs = main_results
    assert cli_main(["report", str(folder)]) == 0
    data = json.loads((folder / "report.json").read_text())
    md = (folder / "report.md").read_text()
    ok = [r for r in runs if r.get("status", "ok") == "ok"]
    for system in ("S1", "S2", "S3"):
        first = [r for r in ok if r["spec"]["system"] == system and r["spec"]["stage"] == "first"]
        scores = [_S(r) for r in first]
        row = data["table_vii"][system]
        assert row["N"] == 10
        assert row["S"]["mean"] == pytest.approx(statistics.mean(scores))
        assert row["S"]["sd"] == pytest.approx(statistics.stdev(scores))
        assert row["S"]["min"] == pytest.approx(min(scores))
        assert row["n_s"]["max"] == max(r["result"]["stalls"] for r in first)
        assert row["t"]["mean"] == pytest.approx(statistics.mean(r["result"]["t"] for r in first))
        assert row["good_pct"] == pytest.approx(100 * sum(s < 200 for s in scores) / 10)
        assert row["bad_pct"] == pytest.approx(100 * sum(s > 400 for s in scores) / 10)
        cell = f"{statistics.mean(scores):.1f} ({statistics.stdev(scores):.1f})"
        assert cell in md
        # Table IX: each pair's mean of Maze and Mirror
        by_id = {r["spec"]["run_id"]: r for r in ok}
        mirror = [r for r in ok if r["spec"]["system"] == system and r["spec"]["stage"] == "mirror"]
        combined = [(_S(r) + _S(by_id[r["spec"]["depends_on"]])) / 2 for r in mirror]
        assert data["table_ix"][system]["S"]["mean"] == pytest.approx(statistics.mean(combined))
        improved = sum(_S(r) < _S(by_id[r["spec"]["depends_on"]]) for r in mirror) * 10
        assert data["mirror_improved_pct"][system] == pytest.approx(improved)
        # rates: mean over runs
        rate = statistics.mean(r["result"]["rates"]["stalls"]["change"] for r in first)
        assert data["rates"][system]["change"]["stalls"]["mean"] == pytest.approx(rate)
        # long stall sequences pooled over runs
        seqs = [s for r in first for s in r["result"]["long_stall_sequences"]]
        ls = data["long_stalls"]["all runs"][system]
        assert ls["sequences"] == len(seqs)
        assert ls["length"]["mean"] == pytest.approx(statistics.mean(s["length"] for s in seqs))
        assert ls["ended_by_difference_pct"] == pytest.approx(
            100 * sum(s["ended_by_difference"] for s in seqs) / len(seqs))
    s1 = [_S(r) for r in ok if r["spec"]["system"] == "S1" and r["spec"]["stage"] == "first"]
    s3 = [_S(r) for r in ok if r["spec"]["system"] == "S3" and r["spec"]["stage"] == "first"]
    t, df, p = _welch_less(s3, s1)
    test = data["table_x_maze"]["S3 < S1"]["S"]
    assert test["t"] == pytest.approx(t) and test["df"] == pytest.approx(df)
    assert test["p"] == pytest.approx(p, abs=1e-6)
    expected = 0.99 if p < 0.01 else 0.95 if p < 0.05 else None
    assert test["significant"] == expected
    assert data["failed"] == [{"run_id": "S2/maze/P1/s99/k1=0.625/b=80",
                               "error": "RuntimeError: synthetic"}]
    for heading in ("Table VII", "Table VIII", "Table IX", "Table X", "Long stall"):
        assert heading in md
    assert (folder / "fig7_good_bad.png").stat().st_size > 1000


def test_sweeps_params_and_weak_tables_and_figures(main_results, tmp_path):
    main_dir, main_runs = main_results
    rng = random.Random(3)
    k1_runs, b_runs, params, weak = [], [], [], []
    for seed in range(30):
        k1_runs.append({"spec": _spec("k1-sweep", "S1", "S1", "first", seed),
                        "result": _result(rng, 0)})
    for k1 in (0.0, 0.5, 1.0):
        for seed in range(3):
            k1_runs.append({"spec": _spec("k1-sweep", "S2", "S2", "first", seed, k1=k1),
                            "result": _result(rng, 10)})
            for b in (8.0, 800.0):
                k1_runs.append({"spec": _spec("k1-sweep", "S3", "S3", "first", seed, k1, b),
                                "result": _result(rng, 20)})
    for k1 in (0.5, 0.6):
        for b in (8.0, 60.0, 100.0):
            for seed in range(3):
                b_runs.append({"spec": _spec("b-sweep", "S3", "S3", "first", seed, k1, b),
                               "result": _result(rng, 30)})
    for seed in range(5):
        params.append({"spec": _spec("params", "S3-a", "S3", "first", seed, 0.6, 60.0),
                       "result": _result(rng, 80)})
        for system in ("S1", "S3"):
            weak.append({"spec": _spec("weak", f"{system}-weak", system, "first", seed, 0.8,
                                       weak=True), "result": _result(rng, 50)})
    for name, runs, rep in (("k1", k1_runs, ["k1-sweep"]), ("b", b_runs, ["b-sweep"]),
                            ("params", params, ["params"]), ("weak", weak, ["weak"])):
        proto = {"k1": "k1-sweep", "b": "b-sweep"}.get(name, name)
        _write(tmp_path / name, proto, rep, runs)
    out = tmp_path / "all"
    args = ["report", *(str(tmp_path / n) for n in ("k1", "b", "params", "weak")), str(main_dir),
            "--out", str(out)]
    assert cli_main(args) == 0
    data = json.loads((out / "report.json").read_text())
    for fig in ("fig3_score_vs_k1.png", "fig4_difference_vs_k1.png", "fig5_score_vs_b.png",
                "fig6_score_vs_k1_stable_b.png", "fig7_good_bad.png"):
        assert (out / fig).stat().st_size > 1000, fig
    s1 = [_S(r) for r in k1_runs if r["spec"]["system"] == "S1"]
    half = 2.045229642132703 * statistics.stdev(s1) / math.sqrt(30)  # t_{0.975, 29}
    lo, hi = data["k1_sweep_s1"]["ci95"]
    assert lo == pytest.approx(statistics.mean(s1) - half)
    assert hi == pytest.approx(statistics.mean(s1) + half)
    cell = data["k1_sweep"]["S3 b=8"]["0.5"]
    pts = [r for r in k1_runs if r["spec"]["system"] == "S3" and r["spec"]["b"] == 8.0
           and r["spec"]["k1"] == 0.5]
    assert cell["S"]["mean"] == pytest.approx(statistics.mean(_S(r) for r in pts))
    stable = [r for r in b_runs if 40 <= r["spec"]["b"] <= 160 and r["spec"]["k1"] == 0.6]
    got = data["b_sweep_stable"]["S3 40<=b<=160"]["0.6"]["S"]["mean"]
    assert got == pytest.approx(statistics.mean(_S(r) for r in stable))
    assert set(data["table_xi"]) >= {"S3-a (k1 0.600, b 60)"}
    main_s1 = [_S(r) for r in main_runs if r.get("status", "ok") == "ok"
               and r["spec"]["system"] == "S1" and r["spec"]["stage"] == "first"]
    p3 = [_S(r) for r in params]
    t, _, p = _welch_less(p3, main_s1)
    res = data["table_xii"]["S3-a (k1 0.600, b 60) < S1"]["S"]
    assert res["t"] == pytest.approx(t) and res["p"] == pytest.approx(p, abs=1e-6)
    w3 = [_S(r) for r in weak if r["spec"]["system"] == "S3"]
    w1 = [_S(r) for r in weak if r["spec"]["system"] == "S1"]
    assert data["table_xiii"]["S3-weak"]["S"]["mean"] == pytest.approx(statistics.mean(w3))
    assert data["table_xiv"]["S3-weak < S1-weak"]["S"]["t"] == pytest.approx(
        _welch_less(w3, w1)[0])
    assert "S3-weak < S1 strong (main)" in data["table_xiv"]


def test_report_bad_dir_exit_2(tmp_path, capsys):
    assert cli_main(["report", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a results dir" in err[0]


def test_runs_csv_is_one_tidy_row_per_run_and_regroups_to_table_vii(main_results):
    import csv
    import re

    from idiotypic_robot.experiments.runs_table import COLUMNS

    folder, runs = main_results
    assert cli_main(["report", str(folder)]) == 0
    data = json.loads((folder / "report.json").read_text())
    with (folder / "runs.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    ok = [r for r in runs if r.get("status", "ok") == "ok"]
    assert [r["run_id"] for r in rows] == [r["spec"]["run_id"] for r in ok]
    assert list(rows[0]) == [name for name, _ in COLUMNS]
    assert all(re.fullmatch(r"[a-z][a-z0-9]*(_[a-z0-9]+)*", name) for name in rows[0])
    for system, expected in data["table_vii"].items():
        first = [r for r in rows if r["system"] == system and r["stage"] == "first"]
        assert len(first) == expected["N"]
        assert statistics.mean(float(r["score_s"]) for r in first) == \
            pytest.approx(expected["S"]["mean"])
        assert statistics.mean(float(r["time_s"]) for r in first) == \
            pytest.approx(expected["t"]["mean"])
        assert max(int(r["stalls"]) for r in first) == expected["n_s"]["max"]
        assert 100 * sum(r["good"] == "true" for r in first) / len(first) == \
            pytest.approx(expected["good_pct"])
    by_id = {r["spec"]["run_id"]: r for r in ok}
    for row in rows:
        run = by_id[row["run_id"]]
        change = run["result"]["rates"]["overall"]["change"]
        assert float(row["change_pct"]) == pytest.approx(change)
        assert row["world"] in ("maze", "mirror") and row["phi_s"] == repr(PHI)
        assert row["depends_on"] == (run["spec"]["depends_on"] or "")


def test_report_of_an_interrupted_protocol_says_what_is_not_run(tmp_path, capsys):
    """`experiment --max-runs 2` of 4 runs, then `report`: the 2 missing runs are named in
    report.md, report.json and a warning; after `--resume` the warning is gone."""
    doc = {"name": "cut", "phi": 9.0, "groups": [
        {"id": "g", "system": "S1", "world": "maze.yaml", "paratopes": ["P1", "P2"],
         "seeds": [1, 2], "timeout": 3.0}]}
    protocol = tmp_path / "cut.yaml"
    protocol.write_text(json.dumps(doc))
    out = tmp_path / "results"
    run = ["experiment", str(protocol), "--out", str(out), "--workers", "1", "--no-progress"]
    assert cli_main([*run, "--max-runs", "2"]) == 0
    capsys.readouterr()
    assert cli_main(["report", str(out)]) == 0
    err = capsys.readouterr().err
    assert "warning: 2 of the 4 planned runs are not in the results yet" in err, err
    assert "not run yet: 2 of the 4 planned" in (out / "report.md").read_text()
    data = json.loads((out / "report.json").read_text())
    assert (data["runs_planned"], data["runs_not_run"]) == (4, 2)
    assert cli_main([*run, "--resume"]) == 0
    capsys.readouterr()
    assert cli_main(["report", str(out)]) == 0
    assert "warning" not in capsys.readouterr().err
    assert json.loads((out / "report.json").read_text())["runs_not_run"] == 0


def test_report_is_the_same_whatever_order_the_runs_finished_in(main_results, tmp_path):
    """Workers finish in any order: the runs are taken in one order, so every sum is the same
    (a mean of S once printed 16.2 in one rerun of a protocol and 16.3 in another)."""
    folder, _ = main_results
    shuffled = tmp_path / "shuffled"
    shutil.copytree(folder, shuffled)
    lines = (folder / "results.jsonl").read_text().splitlines()
    random.Random(1).shuffle(lines)
    (shuffled / "results.jsonl").write_text("\n".join(lines) + "\n")
    outs = []
    for source in (folder, shuffled):
        out = tmp_path / f"report-{source.name}"
        assert cli_main(["report", str(source), "--out", str(out)]) == 0
        data = json.loads((out / "report.json").read_text())
        data.pop("sources")
        md = (out / "report.md").read_text().splitlines()
        outs.append((data, md[3:], (out / "runs.csv").read_text()))
    assert outs[0] == outs[1]
