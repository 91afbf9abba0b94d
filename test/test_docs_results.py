"""The result claims of the docs say what the committed data says: docs/reproducing.md's table,
sweeps and verdicts, docs/calibration.md's study and acceptance table and docs/beyond.md's
tables are generated from docs/paper-results/report.json, docs/calibration/s1/ and
docs/beyond/*/runs.csv, and this test computes the same facts again from the runs (runs.csv:
the lowest mean S of Figs. 3, 5 and 6, the best system, finished counts, S3 vs S1, S1's
acceptance, the beyond protocols' tests with scipy) and from the study, not through the
generator; a changed report changes the words; no hand-written result claim is left outside
the generated blocks of README.md, docs/reproducing.md and docs/beyond.md."""

from __future__ import annotations

import csv
import json
import re
import sqlite3
import statistics
from collections import defaultdict
from pathlib import Path

import pytest
from scipy import stats

from idiotypic_robot.docs import BLOCKS, regenerate, results
from idiotypic_robot.experiments.protocol import load_settings
from idiotypic_robot.paths import share_dir

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "reproducing.md"


def _runs() -> list[dict[str, str]]:
    with open(ROOT / "docs" / "paper-results" / "runs.csv", newline="") as f:
        return [r for r in csv.DictReader(f) if r["stage"] == "first"]


def _block(name: str, text: str | None = None) -> str:
    text = PAGE.read_text() if text is None else text
    found = re.search(rf"<!-- BEGIN GENERATED {name}\b[^>]*-->\n(.*?)<!-- END GENERATED {name} -->",
                      text, re.S)
    assert found, name
    return found[1]


def _lowest(groups: dict) -> dict:
    """series -> the x (k1 or b) of its lowest mean score, from run rows."""
    out = {}
    for series, points in groups.items():
        means = {x: statistics.mean(scores) for x, scores in points.items()}
        out[series] = min(means, key=means.get)
    return out


def _names(text: str) -> list[str]:
    return re.split(r", | and ", text)


def test_fig3_lowest_k1_is_what_the_runs_give() -> None:
    """Fig. 3: each k1-sweep series' lowest mean S, from runs.csv, is the one the page names."""
    groups: dict = defaultdict(lambda: defaultdict(list))
    for r in _runs():
        if r["protocol"] == "k1-sweep" and r["system"] != "S1":
            series = r["system"] + (f" b={float(r['b']):g}" if r["system"] == "S3" else "")
            groups[series][float(r["k1"])].append(float(r["score_s"]))
    want = _lowest(groups)
    sweeps = _block("sweeps")
    said = re.search(r"Fig\. 3 \(the k1 sweep\): lowest mean S (.*?)\. Fig\. 6", sweeps)[1]
    got = {}
    for k1, names in re.findall(r"at k1 = ([\d.]+) for (.*?) \(mean S", said):
        got.update((name, float(k1)) for name in _names(names))
    assert got == want and len(want) == 4
    assert f"| lowest mean S over the k1 sweep (Fig. 3) | - | {said} | - |" in \
        _block("paper-comparison")


def test_fig6_and_fig5_lowest_are_what_the_runs_give() -> None:
    lo, hi = load_settings()["stable_b_range"]
    band: dict = defaultdict(list)
    by_k1: dict = defaultdict(lambda: defaultdict(list))
    for r in _runs():
        if r["protocol"] == "b-sweep":
            k1, b, score = float(r["k1"]), float(r["b"]), float(r["score_s"])
            by_k1[f"{k1:.2f}"][b].append(score)
            if lo <= b <= hi:
                band[k1].append(score)
    best = _lowest({"band": band})["band"]
    sweeps = _block("sweeps")
    assert f"Fig. 6 ({lo:g} <= b <= {hi:g}, pooled over b): lowest at k1 = {best:.2f} (" in sweeps
    fig5 = re.search(r"Fig\. 5 \(the b sweep\): lowest (.*?)\. (?:So|Both)", sweeps)[1]
    said = {k1: float(b) for b, k1 in re.findall(r"at b = ([\d.]+) \([\d.]+\) for k1 = ([\d.]+)",
                                                  fig5)}
    assert said == _lowest(by_k1) and len(said) == 5
    agrees = "yes" if round(best, 2) == results.PAPER_OPTIMUM_K1 else "no"
    row = next(ln for ln in _block("paper-comparison").splitlines() if "(Fig. 6)" in ln)
    assert row.endswith(f"| {agrees} |")
    # the conclusion follows: the k1 sweep's best and the band's best are compared
    if f"k1 = {best:.2f} for" not in sweeps:
        assert f"k1 = {best:.2f} is the best of the k1 the b sweep tried, not of" in sweeps


def test_maze_systems_finished_best_and_s3_vs_s1_are_what_the_runs_give() -> None:
    main = [r for r in _runs() if r["protocol"] == "main" and r["world"] == "maze"]
    by = {s: [r for r in main if r["system"] == s] for s in ("S1", "S2", "S3")}
    table = _block("paper-comparison")
    done = " / ".join(str(sum(r["finished"] == "true" for r in by[s])) for s in by)
    assert f"| {done} of 30 |" in table
    means = {s: statistics.mean(float(r["score_s"]) for r in rs) for s, rs in by.items()}
    best = min(means, key=means.get)
    row = next(ln for ln in table.splitlines() if ln.startswith("| Maze World, mean S:"))
    assert f"; lowest {best} |" in row and row.endswith("| yes |" if best == "S3" else "| no |")
    test = stats.ttest_ind([float(r["score_s"]) for r in by["S3"]],
                           [float(r["score_s"]) for r in by["S1"]], equal_var=False,
                           alternative="less")
    level = "99%" if test.pvalue < 0.01 else "95%" if test.pvalue < 0.05 else "no"
    assert f"| S3 better than S1, one-tailed | 99% for S and n_s | S: {level} (p = " \
        f"{test.pvalue:.2g})" in table
    agreement = _block("agreement")
    listed = "**Agree**" if best == "S3" else "**Do not agree**"
    line = next(ln for ln in agreement.splitlines() if ln.startswith(f"- {listed}"))
    assert "Maze World, mean S: S1 / S2 / S3" in line


def test_the_readme_headline_is_the_same_report() -> None:
    report = json.loads(share_dir().joinpath(*results.REPORT).read_text())
    table = results.headline_results()
    maze = report["table_vii"]
    assert " / ".join(f"{maze[s]['S']['mean']:.1f}" for s in results.SYSTEMS) in table
    assert " / ".join(f"{maze[s]['t']['mean']:.1f}" for s in results.SYSTEMS) in table


def _changed_report(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A share folder whose report has its lowest k1-sweep S at 0.60 and S3 best in Maze."""
    report = json.loads(share_dir().joinpath(*results.REPORT).read_text())
    for points in report["k1_sweep"].values():
        points["0.6"]["S"]["mean"] = 1.0
    report["table_vii"]["S3"]["S"]["mean"] = 2.0
    path = tmp_path.joinpath(*results.REPORT)
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(report))
    monkeypatch.setattr(results, "share_dir", lambda: tmp_path)


def test_a_changed_report_changes_the_words(tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    """The mechanism, not today's numbers: a report whose k1 sweep is lowest at 0.60 makes the
    page say so, and agree with the stable band; S3 lowest in Maze World turns its verdict."""
    text = PAGE.read_text()
    _changed_report(tmp_path, monkeypatch)
    fresh = regenerate(text, {name: make for name, make in BLOCKS["docs/reproducing.md"].items()
                              if name != "experiment-speed"}, str(PAGE))
    assert fresh != text
    sweeps = _block("sweeps", fresh)
    assert "Fig. 3 (the k1 sweep): lowest mean S at k1 = 0.60 for S2, S3 b=8, S3 b=80 and " \
        "S3 b=800 (mean S 1.0, 1.0, 1.0, 1.0)" in sweeps
    assert "Both give k1 = 0.60 the lowest mean S (the paper's optimum)." in sweeps
    row = next(ln for ln in _block("paper-comparison", fresh).splitlines()
               if ln.startswith("| Maze World, mean S:"))
    assert "/ 2.0; lowest S3 | yes |" in row


def test_no_result_claim_is_written_by_hand() -> None:
    """README.md, docs/reproducing.md and docs/beyond.md: outside the generated blocks and code,
    no p value, no mean S, no 'best'/'lowest'/'optimum' with a k1, no 'N of 30', no system
    called the best."""
    claims = re.compile(r"p = 0\.\d|mean [St] (?:of )?\d|\bbest k1\b"
                        r"|(?:best|lowest|optimum)[^.]{0,30}k1 ="
                        r"|k1 = 0\.\d+[^.]{0,30}(?:best|lowest|optimum)|\b\d+ of 30\b"
                        r"|\bS[123] (?:is|was) (?:the )?best|better than S[123] (?:on|at)")
    for page in (ROOT / "README.md", PAGE, ROOT / "docs" / "beyond.md"):
        text = re.sub(r"<!-- BEGIN GENERATED ([\w-]+).*?<!-- END GENERATED \1 -->", "",
                      page.read_text(), flags=re.S)
        text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)
        text = re.sub(r"^    .*$", "", text, flags=re.M)
        assert not claims.findall(" ".join(text.split())), page.name


def test_the_pages_hold_the_results_blocks() -> None:
    assert set(BLOCKS["docs/reproducing.md"]) >= {"paper-comparison", "sweeps", "agreement"}
    assert BLOCKS["README.md"]["headline-results"] is results.headline_results


def test_calibration_acceptance_is_what_the_runs_and_the_study_give() -> None:
    """docs/calibration.md: the evaluation-seed column from runs.csv (main S1 in Maze World),
    the trial column from the adopted targets.json, the study's trial count from study.db."""
    page = ROOT / "docs" / "calibration.md"
    table = _block("acceptance", page.read_text())
    s1 = [r for r in _runs() if r["protocol"] == "main" and r["world"] == "maze"
          and r["system"] == "S1"]
    done = sum(r["finished"] == "true" for r in s1)
    t = [float(r["time_s"]) for r in s1]
    n_s = [float(r["stalls"]) for r in s1]
    verdict = "met" if done >= 28 else "not met"
    assert "| runs finished | 30 of 30 |" in table
    assert f"| **{done} of {len(s1)}** | at least 28 of 30: {verdict} |" in table
    mean_t = statistics.mean(t)
    assert f"| **{mean_t:.1f}** | 208-346: {'met' if 208 <= mean_t <= 346 else 'not met'} |" \
        in table
    assert f"| {min(t):.1f} / {max(t):.1f} | max at most 800: " \
        f"{'met' if max(t) <= 800 else 'not met'} |" in table
    assert f"| **{statistics.mean(n_s):.1f}** |" in table
    calib = ROOT / "docs" / "calibration" / "s1"
    targets = {x["name"]: x for x in json.loads((calib / "targets.json").read_text())["targets"]}
    assert f"| mean t (s) | {targets['t_mean']['value']:g} | " \
        f"{targets['t_mean']['reached']:.1f} |" in table
    with sqlite3.connect(f"file:{calib / 'study.db'}?mode=ro", uri=True) as db:
        (count,) = db.execute("SELECT count(*) FROM trials").fetchone()
    trial = json.loads((calib / "trial.json").read_text())
    study = _block("study", page.read_text())
    assert f"holds {count} trials (" in study and f"trial {trial['trial']} (D = " in study


def _beyond(name: str) -> list[dict[str, str]]:
    with open(ROOT / "docs" / "beyond" / name / "runs.csv", newline="") as f:
        return [r for r in csv.DictReader(f) if r["stage"] == "first"]


def _p(p: float) -> str:
    return f"p = {p:.2g}" + (" (99%)" if p < 0.01 else " (95%)" if p < 0.05 else "")


def test_beyond_tables_are_what_their_runs_give() -> None:
    """docs/beyond.md: each protocol's block recomputed from its runs.csv with scipy."""
    text = (ROOT / "docs" / "beyond.md").read_text()
    rows = _beyond("generalisation")
    key = {s: {(r["world"], r["paratope"], r["seed"]): r for r in rows if r["system"] == s}
           for s in ("S1", "S2", "S3")}
    pairs = sorted(key["S3"].keys() & key["S1"].keys())
    s3, s1 = ([float(key[s][k]["score_s"]) for k in pairs] for s in ("S3", "S1"))
    paired_t = stats.ttest_rel(s3, s1, alternative="less").pvalue
    rank = stats.wilcoxon(s3, s1, alternative="less").pvalue
    block = _block("generalisation", text)
    assert f"| S3 < S1 | {_p(paired_t)} | {_p(rank)} |" in block
    done = sum(r["finished"] == "true" for r in rows)
    assert f"{done} of {len(rows)} runs reach the goal" in block
    rows = _beyond("idiotope")
    fixed = {(r["paratope"], r["seed"]): float(r["score_s"]) for r in rows
             if r["idiotope"] == "fixed"}
    variable = {(r["paratope"], r["seed"]): float(r["score_s"]) for r in rows
                if r["idiotope"] == "variable"}
    both = sorted(fixed.keys() & variable.keys())
    lower = sum(variable[k] < fixed[k] for k in both)
    two = stats.ttest_rel([variable[k] for k in both], [fixed[k] for k in both]).pvalue
    block = _block("idiotope", text)
    assert f"lower S in {lower} of {len(both)} pairs" in block and f", {_p(two)} |" in block
    rows = _beyond("evolved")
    block = _block("evolved", text)
    for world in ("maze", "mirror"):
        mine = [float(r["score_s"]) for r in rows if r["world"] == world
                and r["paratope"] == "evolved"]
        paper = [float(r["score_s"]) for r in rows if r["world"] == world
                 and r["paratope"] != "evolved"]
        welch = stats.ttest_ind(mine, paper, equal_var=False, alternative="less").pvalue
        assert f"| {world.capitalize()} | evolved | {len(mine)} |" in block
        assert f"| S {_p(welch)} |" in block
