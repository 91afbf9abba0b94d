"""docs/beyond.md's results, generated from the committed runs of its three protocols.

Each protocol's runs are in docs/beyond/NAME/runs.csv (what `idiotypic report` wrote beside
its report.md); the tables and the sentences under them are computed from those rows with the
report's own tests (experiments.stats): `generalisation` (S1, S2, S3 over generated worlds,
paired by world, paratope and seed, one-tailed paired t and Wilcoxon), `idiotope` (S3 fixed vs
variable, paired by paratope and seed, two-tailed) and `evolved` (the evolved paratope vs
P1-P5 in each world, one-tailed Welch). A rerun of a protocol changes the words with the rows.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from collections.abc import Callable, Sequence
from typing import Any

from idiotypic_robot.docs.results import words
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments import stats
from idiotypic_robot.paths import share_dir

LEVELS = (0.95, 0.99)
Row = dict[str, str]


def runs(name: str) -> list[Row]:
    """The Maze/first-stage rows of docs/beyond/NAME/runs.csv."""
    path = share_dir() / "docs" / "beyond" / name / "runs.csv"
    try:
        with open(path, newline="") as f:
            rows = [r for r in csv.DictReader(f) if r["stage"] == "first"]
    except (OSError, KeyError, csv.Error) as exc:
        raise InputError(f"{path}: not a runs.csv of `idiotypic report` ({exc})") from None
    if not rows:
        raise InputError(f"{path}: no runs")
    return rows


def value(row: Row, measure: str) -> float:
    return float(row[{"S": "score_s", "t": "time_s", "n_s": "stalls"}[measure]])


def mean(rows: Sequence[Row], measure: str) -> float:
    return stats.describe([value(r, measure) for r in rows])["mean"]


def mean_sd(rows: Sequence[Row], measure: str = "S") -> str:
    d = stats.describe([value(r, measure) for r in rows])
    return f"{d['mean']:.1f} ({d['sd']:.1f})"


def count(rows: Sequence[Row], column: str) -> int:
    return sum(r[column] == "true" for r in rows)


def p_cell(p: float | None, level: float | None) -> str:
    if p is None:
        return "n/a"
    return f"p = {p:.2g}" + (f" ({level:.0%})" if level else "")


def pairs(a: Sequence[Row], b: Sequence[Row], key: Callable[[Row], tuple]) -> list[tuple[Row, Row]]:
    by_key = {key(r): r for r in b}
    return [(r, by_key[key(r)]) for r in a if key(r) in by_key]


def paired(matched: Sequence[tuple[Row, Row]], measure: str, alternative: str) -> dict[str, Any]:
    return stats.paired([value(x, measure) for x, _ in matched],
                        [value(y, measure) for _, y in matched], alternative, LEVELS)


def generalisation() -> str:
    rows = runs("generalisation")
    systems = sorted({r["system"] for r in rows})
    by = {s: [r for r in rows if r["system"] == s] for s in systems}
    worlds: dict[str, dict[str, list[Row]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        worlds[r["world"]][r["system"]].append(r)
    lowest = dict.fromkeys(systems, 0)
    for per in worlds.values():
        means = {s: mean(per[s], "S") for s in systems if per[s]}
        for s, m in means.items():
            lowest[s] += all(m < o for t, o in means.items() if t != s)
    sizes = {len(by[s]) for s in systems}
    head = f"pooled over {len(worlds)} worlds ({sizes.pop()} runs each)" if len(sizes) == 1 \
        else f"pooled over {len(worlds)} worlds"
    lines = [f"| {head} | " + " | ".join(systems) + " |", "|---" * (len(systems) + 1) + "|",
             "| mean S (SD) | " + " | ".join(mean_sd(by[s]) for s in systems) + " |",
             "| mean t, s / mean n_s | " + " | ".join(
                 f"{mean(by[s], 't'):.1f} / {mean(by[s], 'n_s'):.1f}" for s in systems) + " |",
             "| worlds where it has the lowest mean S | "
             + " | ".join(str(lowest[s]) for s in systems) + " |",
             "| runs that reached the goal | " + " | ".join(
                 f"{count(by[s], 'finished')} of {len(by[s])}" for s in systems) + " |", ""]
    lines += ["| H1 (paired by world, paratope and seed) | S: paired t | S: Wilcoxon | "
              "n_s: paired t | n_s: Wilcoxon | t: paired t |", "|---|---|---|---|---|---|"]
    held, t_held = [], []
    tests = (("the paired t-test", "significant"), ("the rank test", "significant_wilcoxon"))
    for a, b in (("S3", "S1"), ("S3", "S2"), ("S2", "S1")):
        if a not in by or b not in by:
            continue
        matched = pairs(by[a], by[b], lambda r: (r["world"], r["paratope"], r["seed"]))
        res = {m: paired(matched, m, "less") for m in ("S", "n_s", "t")}
        cells, parts = [], []
        for m in ("S", "n_s"):
            cells += [p_cell(res[m]["p"], res[m]["significant"]),
                      p_cell(res[m]["p_wilcoxon"], res[m]["significant_wilcoxon"])]
            by_test = [name for name, key in tests if res[m][key]]
            if by_test:
                parts.append(f"for {m} by " + ("both tests" if len(by_test) == 2
                                               else by_test[0]))
        held.append(f"{a} < {b} " + (words(parts) if parts else "for neither"))
        cells.append(p_cell(res["t"]["p"], res["t"]["significant"]))
        t_held += [f"{a} < {b}"] if res["t"]["significant"] else []
        lines.append(f"| {a} < {b} | " + " | ".join(cells) + " |")
    best = min(systems, key=lambda s: mean(by[s], "S"))
    lines += ["", f"{sum(count(by[s], 'finished') for s in systems)} of {len(rows)} runs reach "
              f"the goal; the lowest mean S is {best}'s. At 95% or more, "
              + "; ".join(held) + "; in t, "
              + (words(t_held) if t_held else "no difference is significant") + "."]
    return "\n".join(lines)


def idiotope() -> str:
    rows = runs("idiotope")
    fixed = [r for r in rows if r["idiotope"] == "fixed"]
    variable = [r for r in rows if r["idiotope"] == "variable"]
    if not fixed or not variable:
        raise InputError("docs/beyond/idiotope/runs.csv: needs fixed and variable runs")
    lines = ["| | S mean (SD) | t mean, s | n_s mean | bad runs | finished |",
             "|---|---|---|---|---|---|"]
    for group in (fixed, variable):
        lines.append(f"| {group[0]['label']} | {mean_sd(group)} | {mean(group, 't'):.1f} | "
                     f"{mean(group, 'n_s'):.1f} | {100 * count(group, 'bad') / len(group):.0f}% | "
                     f"{count(group, 'finished')} of {len(group)} |")
    matched = pairs(variable, fixed, lambda r: (r["world"], r["paratope"], r["seed"]))
    res = {m: paired(matched, m, "two-sided") for m in ("S", "t", "n_s")}
    lines.append("| variable - fixed, paired (two-tailed t) | " + " | ".join(
        f"{res[m]['mean_diff']:.1f}, {p_cell(res[m]['p'], res[m]['significant'])}"
        for m in ("S", "t", "n_s")) + " | | |")
    lower = sum(value(v, "S") < value(f, "S") for v, f in matched)
    sig = [m for m in ("S", "t", "n_s") if res[m]["significant"]]
    rises = []
    for group in (fixed, variable):
        test = stats.one_tailed([float(r["stall_idiotypic_difference_pct"]) for r in group],
                                [float(r["idiotypic_difference_pct"]) for r in group],
                                "greater", levels=LEVELS)
        if test["significant"]:
            rises.append(f"{group[0]['label']} ({test['significant']:.0%})")
    lines += ["", f"The variable idiotope has the lower S in {lower} of {len(matched)} pairs; "
              "significant at 95% or more: " + (words(sig) if sig else "no difference")
              + ". The idiotypic difference rate is higher during stalls than overall "
              "(one-tailed Welch) for " + (words(rises) if rises else "neither group") + "."]
    return "\n".join(lines)


def evolved() -> str:
    rows = runs("evolved")
    lines = ["| world | paratope | N | S mean (SD) | t mean, s | n_s mean | finished | "
             "evolved < P1-P5 (Welch, one-tailed) |", "|---|---|---|---|---|---|---|---|"]
    said = []
    for world in sorted({r["world"] for r in rows}, key=lambda w: w != "maze"):
        here = [r for r in rows if r["world"] == world]
        mine = [r for r in here if r["paratope"] == "evolved"]
        paper = [r for r in here if r["paratope"] != "evolved"]
        if not mine or not paper:
            continue
        test = stats.one_tailed([value(r, "S") for r in mine], [value(r, "S") for r in paper],
                                "less", levels=LEVELS)
        for name, group, cell in (("evolved", mine, f"S {p_cell(test['p'], test['significant'])}"),
                                  ("P1-P5", paper, "")):
            lines.append(f"| {world.capitalize()} | {name} | {len(group)} | {mean_sd(group)} | "
                         f"{mean(group, 't'):.1f} | {mean(group, 'n_s'):.1f} | "
                         f"{count(group, 'finished')} of {len(group)} | {cell} |")
        if mean(mine, "S") >= mean(paper, "S"):
            how = "higher than P1-P5's"
        else:
            how = "lower than P1-P5's, " + (f"significantly at {test['significant']:.0%}"
                                            if test["significant"] else "not significantly")
        said.append(f"in {world.capitalize()} World its mean S is {how} "
                    f"({p_cell(test['p'], test['significant'])} for lower)")
    lines += ["", "The evolved paratope against P1-P5: " + "; ".join(said) + "."]
    return "\n".join(lines)
