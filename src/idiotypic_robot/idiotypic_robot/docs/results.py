"""What the committed report says, in words: the results blocks of README.md and
docs/reproducing.md, generated from docs/paper-results/report.json.

report.json is what `idiotypic report` wrote beside report.md and the figures, from the same
numbers the figures are drawn from (Fig. 3: `k1_sweep`, Fig. 5: `b_sweep`, Fig. 6:
`b_sweep_stable`). Every figure, every "lowest", "best" and "significant", and every verdict
against the paper (docs.comparison) is computed from it; only the paper's own figures are
fixed text. A new report (after a recalibration) changes the words with the numbers; a report
without one of the tables they read is an error, not an old sentence.
"""

from __future__ import annotations

import json
import re
import statistics
from collections.abc import Callable, Sequence
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.paths import share_dir

REPORT = ("docs", "paper-results", "report.json")
TABLES = ("table_vii", "table_viii", "table_x_maze", "table_x_mirror", "mirror_improved_pct",
          "long_stalls", "rates_tests", "k1_sweep", "b_sweep", "b_sweep_stable")
SYSTEMS = ("S1", "S2", "S3")
PAPER_OPTIMUM_K1 = 0.6
# The paper's figures beside ours (Whitbrook et al. 2007, section VI; SPEC section 8): fixed
# text, not computed.
PAPER = {
    "finished": "all",
    "t": "S1 277",
    "n_s": "S1 45",
    "S": "S1 342, S3 best",
    "good_bad": "27/33%, 33/7%, 53/0%",
    "S3<S1": "yes, 99%",
    "mirror": "all improve",
}


def load_report() -> dict[str, Any]:
    path = share_dir().joinpath(*REPORT)
    try:
        report = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read the report ({exc})") from None
    missing = [key for key in TABLES if key not in report]
    if missing:
        raise InputError(f"{path}: not a report of the main, k1-sweep and b-sweep protocols "
                         f"(no {', '.join(missing)})")
    return report


def num(key: str) -> float:
    """A series point's key as a number ('0.6', 'k1=0.60', '800')."""
    return float(key.rsplit("=", 1)[-1])


def k1_text(value: float) -> str:
    """A k1 as the paper writes it (0.60)."""
    return f"{value:.2f}"


def mean(point: dict[str, Any], measure: str = "S") -> float:
    return point[measure]["mean"]


def lowest(points: dict[str, dict[str, Any]], measure: str = "S") -> list[str]:
    """The keys of the points with the lowest mean (several when tied)."""
    best = min(mean(p, measure) for p in points.values())
    return sorted((k for k, p in points.items() if mean(p, measure) == best), key=num)


def level(test: dict[str, Any]) -> str:
    """'99%', '95%' or 'no' and the p value: how a one-tailed test came out."""
    lvl = test.get("significant")
    return (f"{lvl:.0%}" if lvl else "no") + f" (p = {test['p']:.2g})"


def significant(test: dict[str, Any]) -> bool:
    return bool(test.get("significant"))


def each(table: dict[str, Any], cell: Callable[[dict[str, Any]], str]) -> str:
    return " / ".join(cell(table[s]) for s in SYSTEMS)


def first(table: dict[str, Any], measure: str) -> list[str]:
    """The systems with the lowest mean `measure` (several when tied)."""
    best = min(mean(table[s], measure) for s in SYSTEMS)
    return [s for s in SYSTEMS if mean(table[s], measure) == best]


def finished(row: dict[str, Any]) -> int:
    return row["N"] - row["unfinished"]


def of_n(table: dict[str, Any]) -> str:
    sizes = {table[s]["N"] for s in SYSTEMS}
    return f" of {sizes.pop()}" if len(sizes) == 1 else ""


def words(items: Sequence[str]) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def headline_results() -> str:
    """The README's short table against the paper, from the committed report."""
    report = load_report()
    maze, mirror = report["table_vii"], report["table_viii"]
    improved = report["mirror_improved_pct"]
    rows = [
        ("Maze World, runs that reach the goal", PAPER["finished"],
         each(maze, lambda r: f"{finished(r)}") + of_n(maze)),
        ("Maze World, mean t (s)", PAPER["t"], each(maze, lambda r: f"{mean(r, 't'):.1f}")),
        ("Maze World, mean n_s (stall selections)", PAPER["n_s"],
         each(maze, lambda r: f"{mean(r, 'n_s'):.1f}")),
        ("Maze World, mean S", PAPER["S"], each(maze, lambda r: f"{mean(r):.1f}")),
        ("Maze World, good / bad runs", PAPER["good_bad"],
         ", ".join(f"{maze[s]['good_pct']:.0f}/{maze[s]['bad_pct']:.0f}%" for s in SYSTEMS)),
        ("S3 better than S1 on S (one-tailed)", PAPER["S3<S1"],
         _yes_level(report["table_x_maze"]["S3 < S1"]["S"])),
        ("Mirror World (trained), mean S", PAPER["mirror"],
         each(mirror, lambda r: f"{mean(r):.1f}")
         + " (better than its Maze run: " + ", ".join(f"{improved[s]:.0f}%" for s in SYSTEMS)
         + ")"),
    ]
    lines = ["| measure | paper | ours: S1 / S2 / S3 |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(lines)

def _yes_level(test: dict[str, Any]) -> str:
    lvl = test.get("significant")
    return (f"yes, {lvl:.0%}" if lvl else "no") + f" (p = {test['p']:.2g})"


def pearson(xs: Sequence[float], ys: Sequence[float]) -> float:
    return statistics.correlation(xs, ys)


def span(values: Sequence[float], digits: int = 0) -> str:
    lo, hi = f"{min(values):.{digits}f}", f"{max(values):.{digits}f}"
    return lo if lo == hi else f"{lo} to {hi}" if min(values) < 0 else f"{lo}-{hi}"


def band_range(label: str) -> str:
    """'40 <= b <= 160' of a b_sweep_stable label ('S3 40<=b<=160')."""
    found = re.search(r"(\S+)<=b<=(\S+)", label)
    return f"{found[1]} <= b <= {found[2]}" if found else label


def _at(points: dict[str, dict[str, Any]], keys: Sequence[str], name: str = "k1") -> str:
    show = k1_text if name == "k1" else (lambda v: f"{v:g}")
    return words([f"{name} = {show(num(k))}" for k in keys]) + " (" + words(
        [f"{mean(points[k]):.1f}" for k in keys]) + ")"


def k1_sweep_lowest(report: dict[str, Any]) -> str:
    """Where each k1-sweep series (Fig. 3) has its lowest mean S, series with the same k1
    together."""
    groups: dict[tuple[str, ...], list[str]] = {}
    for name, points in report["k1_sweep"].items():
        groups.setdefault(tuple(lowest(points)), []).append(name)
    parts = []
    for keys, names in groups.items():
        where = words([f"k1 = {k1_text(num(k))}" for k in keys])
        scores = ", ".join(f"{mean(report['k1_sweep'][n][k]):.1f}" for n in names for k in keys)
        parts.append(f"at {where} for {words(names)} (mean S {scores})")
    return "; ".join(parts)


def stable_band_lowest(report: dict[str, Any]) -> str:
    """The lowest mean S over k1 in the b sweep's stable band (Fig. 6), and its tests."""
    band = next(iter(report["b_sweep_stable"].values()))
    best = lowest(band)
    tried = sorted(band, key=num)
    tests = report.get("b_sweep_best_k1", {})
    beats = [f"{k1_text(num(h))} ({t['S']['significant']:.0%})" for h, t in tests.items()
             if significant(t["S"])]
    not_beats = [k1_text(num(h)) for h, t in tests.items() if not significant(t["S"])]
    text = (f"at {_at(band, best)} of the k1 it tried ({k1_text(num(tried[0]))}-"
            f"{k1_text(num(tried[-1]))})")
    if beats:
        text += "; better (one-tailed) than " + words(beats)
    if not_beats:
        text += ("; " if not beats else ", ") + "not significantly better than " + words(not_beats)
    return text


def b_sweep_lowest(report: dict[str, Any]) -> str:
    """Where each b-sweep series (Fig. 5) has its lowest mean S."""
    return "; ".join(f"at {_at(points, lowest(points), 'b')} for {name.replace('=', ' = ')}"
                     for name, points in report["b_sweep"].items())


def sweeps() -> str:
    """What Figs. 3, 5 and 6 show: where mean S is lowest, and whether the k1 sweep and the b
    sweep's stable band agree on the best k1."""
    report = load_report()
    label, band = next(iter(report["b_sweep_stable"].items()))
    band_best = {num(k) for k in lowest(band)}
    sweep_best = {num(k) for p in report["k1_sweep"].values() for k in lowest(p)}
    k = words([k1_text(v) for v in sorted(band_best)])
    if sweep_best == band_best:
        verdict_k1 = f"Both give k1 = {k} the lowest mean S"
    else:
        verdict_k1 = (f"So k1 = {k} is the best of the k1 the b sweep tried, not of the whole k1 "
                      f"range: the k1 sweep's lowest mean S is at k1 = "
                      f"{words([k1_text(v) for v in sorted(sweep_best)])}")
    paper = ("the paper's optimum" if band_best == sweep_best == {PAPER_OPTIMUM_K1}
             else f"the paper's optimum is {k1_text(PAPER_OPTIMUM_K1)}")
    return (f"Fig. 3 (the k1 sweep): lowest mean S {k1_sweep_lowest(report)}. Fig. 6 "
            f"({band_range(label)}, pooled over b): lowest {stable_band_lowest(report)}. Fig. 5 "
            f"(the b sweep): lowest {b_sweep_lowest(report)}. {verdict_k1} ({paper}).")
