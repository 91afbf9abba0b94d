"""docs/reproducing.md's comparison with the paper: each measure, the paper's figure, ours
from the committed report (docs.results.load_report) and a verdict, and the verdicts gathered.

A verdict ("agrees") is a rule on the numbers, written beside each row: a figure agrees with
the paper's when it is within CLOSE of it (the calibration's acceptance bands: 208-346 s around
277 s), an ordering when the same system comes first, a "better" when its one-tailed test is
significant; rows the paper gives no figure for have no verdict. The paper's figures are fixed
text.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from idiotypic_robot.docs.results import (
    PAPER_OPTIMUM_K1,
    SYSTEMS,
    b_sweep_lowest,
    band_range,
    each,
    finished,
    first,
    k1_sweep_lowest,
    k1_text,
    level,
    load_report,
    lowest,
    mean,
    num,
    of_n,
    pearson,
    significant,
    span,
    stable_band_lowest,
    words,
)

CLOSE = 0.25  # a figure within 25% of the paper's agrees with it
LINEAR = 0.9  # "falls almost linearly": Pearson r of rate and k1 at most -LINEAR in every series
NEARLY_ALL = 0.9  # "nearly always": at least this share
PAPER_S1 = {"t": 277.0, "n_s": 45.0, "S": 342.0}
PAPER_DIFFERENCE_AT_OPTIMUM = 20.0  # % near k1 = 0.60
PAPER_MIRROR_GOOD_S3 = 80.0


def close(ours: float, paper: float) -> bool:
    return abs(ours - paper) <= CLOSE * abs(paper)


@dataclass
class Row:
    measure: str
    paper: str
    ours: str
    agrees: bool | None  # None: the paper gives nothing to compare with


def _times(ours: float, paper: float) -> str:
    return f"{ours / paper:.2f} times the paper's"


def _maze_rows(report: dict[str, Any]) -> list[Row]:
    maze = report["table_vii"]
    rows = [Row("Maze World, runs that reach the goal: S1 / S2 / S3", "all",
                each(maze, lambda r: f"{finished(r)}") + of_n(maze),
                all(maze[s]["unfinished"] == 0 for s in SYSTEMS))]
    best_s = first(maze, "S")
    rows.append(Row("Maze World, mean S: S1 / S2 / S3", "S3 best",
                    each(maze, lambda r: f"{mean(r):.1f}") + f"; lowest {words(best_s)}",
                    best_s == ["S3"]))
    for measure, name in (("t", "mean t (s)"), ("n_s", "mean n_s")):
        best = first(maze, measure)
        s1 = mean(maze["S1"], measure)
        paper = PAPER_S1[measure]
        rows.append(Row(f"Maze World, {name}: S1 / S2 / S3", f"{paper:g} / - / - (S3 best)",
                        each(maze, lambda r, m=measure: f"{mean(r, m):.1f}")
                        + f"; S1 {_times(s1, paper)}; lowest {words(best)}",
                        close(s1, paper) and best == ["S3"]))
    good = {s: maze[s]["good_pct"] for s in SYSTEMS}
    bad = {s: maze[s]["bad_pct"] for s in SYSTEMS}
    rows.append(Row("good / bad runs: S1, S2, S3", "27/33%, 33/7%, 53/0% (S3 most good, "
                    "fewest bad)", ", ".join(f"{good[s]:.0f}/{bad[s]:.0f}%" for s in SYSTEMS),
                    good["S3"] > max(good["S1"], good["S2"])
                    and bad["S3"] < min(bad["S1"], bad["S2"])))
    s3_s1 = report["table_x_maze"]["S3 < S1"]
    rows.append(Row("S3 better than S1, one-tailed", "99% for S and n_s",
                    ", ".join(f"{m}: {level(s3_s1[m])}" for m in ("S", "n_s", "t")),
                    significant(s3_s1["S"]) and significant(s3_s1["n_s"])))
    seqs, tests = report["long_stalls"]["all runs"], report["long_stalls"]["all runs tests"]
    for key, name, paper, unit in (("length", "length", "4.78 vs 8.53", ""),
                                   ("repeats", "repeated behaviours in them", "1.54 vs 3.42", ""),
                                   ("change_rate", "change rate in them", "68% vs 19%", "%")):
        a, b = seqs["S3"][key]["mean"], seqs["S1"][key]["mean"]
        test = tests["S3 vs S1"][key]
        better = "higher" if test["alternative"] == "greater" else "lower"
        digits = 1 if unit else 2
        rows.append(Row(f"long stall sequences, {name}: S3 vs S1", paper,
                        f"{a:.{digits}f}{unit} vs {b:.{digits}f}{unit}; S3 {better}: "
                        f"{level(test)}", significant(test)))
    return rows


def _network_rows(report: dict[str, Any]) -> list[Row]:
    rates = report["rates_tests"]
    rows = []
    for key, name in (("idiotypic_difference", "idiotypic difference rate"),
                      ("difference_success", "success rate when different")):
        tests = {s: rates[f"{s} stalls > {s} overall"][key] for s in ("S2", "S3")}
        rows.append(Row(f"{name}, during stalls > overall: S2, S3", "rises during stalls",
                        ", ".join(f"{s} {level(t)}" for s, t in tests.items()),
                        all(significant(t) for t in tests.values())))
    seqs = report["long_stalls"]["all runs"]
    ended = {s: seqs[s]["ended_by_difference_pct"] for s in ("S2", "S3")}
    untried = {s: seqs[s]["untried_success_pct"] for s in ("S2", "S3")}
    rows.append(Row("long stall sequences ended by an idiotypic difference (of them, with an "
                    "untried antibody that succeeds): S2, S3",
                    "S3 ends them so, with an untried antibody",
                    ", ".join(f"{s} {ended[s]:.0f}% ({untried[s]:.0f}%)" for s in ended),
                    ended["S3"] > 0 and untried["S3"] >= NEARLY_ALL * ended["S3"]))
    return rows


def _mirror_rows(report: dict[str, Any]) -> list[Row]:
    maze, mirror = report["table_vii"], report["table_viii"]
    lower = [s for s in SYSTEMS if mean(mirror[s]) < mean(maze[s])]
    improved = report["mirror_improved_pct"]
    tests = report["table_x_mirror"]
    sig = [h for h, t in tests.items() if significant(t["S"])]
    good = mirror["S3"]["good_pct"]
    return [
        Row("Mirror World (trained), mean S: S1 / S2 / S3", "all improve",
            each(mirror, lambda r: f"{mean(r):.1f}") + " (below its Maze mean: "
            + (words(lower) if lower else "none") + "; runs better than their Maze run "
            + ", ".join(f"{improved[s]:.0f}%" for s in SYSTEMS) + "; between systems "
            + (words(f"{h} at {tests[h]['S']['significant']:.0%}" for h in sig) if sig
               else "no difference significant") + ")",
            lower == list(SYSTEMS)),
        Row("Mirror World, good runs S3", f"{PAPER_MIRROR_GOOD_S3:g}%", f"{good:.0f}%",
            close(good, PAPER_MIRROR_GOOD_S3)),
    ]


def _k1_rows(report: dict[str, Any]) -> list[Row]:
    sweep = report["k1_sweep"]
    at = {}
    for name, points in sweep.items():
        near = min(points, key=lambda k: abs(num(k) - PAPER_OPTIMUM_K1))
        at[name] = (num(near), mean(points[near], "difference"))
    start = [mean(p[min(p, key=num)], "difference") for p in sweep.values()]
    end = [mean(p[max(p, key=num)], "difference") for p in sweep.values()]
    r = [pearson([num(k) for k in p], [mean(v, "difference") for v in p.values()])
         for p in sweep.values()]
    k_lo = {num(min(p, key=num)) for p in sweep.values()}
    k_hi = {num(max(p, key=num)) for p in sweep.values()}
    rows = [
        Row("idiotypic difference rate vs k1 (Fig. 4)", "falls almost linearly",
            f"from {span(start)}% at k1 = {words([k1_text(k) for k in sorted(k_lo)])} to "
            f"{span(end)}% at k1 = {words([k1_text(k) for k in sorted(k_hi)])}; Pearson r with "
            f"k1 {span(r, 2)} over the {len(sweep)} series",
            all(x <= -LINEAR for x in r)),
        Row("idiotypic difference rate near k1 = 0.60", f"about {PAPER_DIFFERENCE_AT_OPTIMUM:g}%",
            f"{span([d for _, d in at.values()])}% at k1 = "
            f"{words(sorted({k1_text(k) for k, _ in at.values()}))}",
            all(close(d, PAPER_DIFFERENCE_AT_OPTIMUM) for _, d in at.values())),
        Row("lowest mean S over the k1 sweep (Fig. 3)", "-", k1_sweep_lowest(report), None),
    ]
    label, band = next(iter(report["b_sweep_stable"].items()))
    best = [num(k) for k in lowest(band)]
    rows.append(Row(f"lowest mean S over k1 for {band_range(label)} (Fig. 6)",
                    "k1 = 0.60, mean S 173", stable_band_lowest(report),
                    best == [PAPER_OPTIMUM_K1]))
    rows.append(Row("lowest mean S over b (Fig. 5)", "-", b_sweep_lowest(report), None))
    return rows


def _triple(row: dict[str, Any]) -> str:
    return "(" + ", ".join(f"{mean(row, m):.1f}" for m in ("n_s", "t", "S")) + ")"


def _params_weak_rows(report: dict[str, Any]) -> list[Row]:
    rows = []
    others = [(label.removesuffix(" < S1"), tests) for label, tests
              in report.get("table_xii", {}).items() if label.startswith("S3-")]
    if others:
        found = [re.search(r"\(k1 ([\d.]+), b ([\d.]+)\)", label) for label, _ in others]
        names = [f"({m[1]}, {m[2]})" if m else label for m, (label, _) in zip(found, others,
                                                                              strict=True)]
        rows.append(Row(f"S3 with (k1, b) = {words(names)}", "further good results",
                        "mean S " + words([f"{mean(report['table_xi'][label]):.1f}"
                                           for label, _ in others])
                        + f" (S1 {mean(report['table_vii']['S1']):.1f}); better than S1: "
                        + ", ".join(level(tests["S"]) for _, tests in others),
                        all(significant(tests["S"]) for _, tests in others)))
    weak = report.get("table_xiii", {})
    s3, s1 = weak.get("S3-weak"), weak.get("S1 strong (main)")
    if s3 and s1:
        same = "S1-weak" in weak and all(weak["S1-weak"][m] == s3[m] for m in ("S", "t", "n_s"))
        rows.append(Row("weak learning S3 (n_s, t, S) vs strong S1",
                        "(27, 273, 257) vs (45, 277, 342)",
                        f"{_triple(s3)} vs {_triple(s1)}; S3-weak finished {finished(s3)} of "
                        f"{s3['N']}" + ("; S1-weak: the same n_s, t and S" if same else ""),
                        mean(s3) < mean(s1)))
    return rows


def comparison(report: dict[str, Any]) -> list[Row]:
    return (_maze_rows(report) + _network_rows(report) + _mirror_rows(report)
            + _k1_rows(report) + _params_weak_rows(report))


def verdict(agrees: bool | None) -> str:
    return "-" if agrees is None else "yes" if agrees else "no"


def paper_comparison() -> str:
    """docs/reproducing.md's table: each measure, the paper's figure, ours, and the verdict."""
    lines = ["| measure | paper | ours | agrees |", "|---|---|---|---|"]
    lines += [f"| {r.measure} | {r.paper} | {r.ours} | {verdict(r.agrees)} |"
              for r in comparison(load_report())]
    return "\n".join(lines)


def agreement() -> str:
    """The table's verdicts gathered: which measures agree with the paper and which not."""
    rows = [r for r in comparison(load_report()) if r.agrees is not None]
    lines = []
    for agrees, name in ((True, "Agree"), (False, "Do not agree")):
        these = [r.measure for r in rows if r.agrees is agrees]
        lines.append(f"- **{name}** ({len(these)} of the {len(rows)} measures with a verdict): "
                     + ("; ".join(these) if these else "none") + ".")
    return "\n".join(lines)
