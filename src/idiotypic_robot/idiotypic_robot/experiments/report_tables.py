"""The report's tables: Tables VII-XIV, the rates and long-stall tables and the sweep tables.

`ReportTables` holds the table builders (metric rows, one-tailed t-test rows, series cells) and
the analyses that only write tables (summary, main, params, weak); `report.Report` mixes it in.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from idiotypic_robot.experiments import stats
from idiotypic_robot.experiments.report_runs import (
    MEASURES,
    RATE_KEYS,
    ReportState,
    Run,
    fmt,
    md_row,
    ordered_pairs,
    sig,
    sig_note,
    system_comparisons,
)


class ReportTables(ReportState):
    """A part of report.Report (see ReportState)."""





    # ---- table builders ---------------------------------------------------------------
    def metric_rows(self, key: str, rows: Sequence[tuple[str, Sequence[Any]]]) -> None:
        """Mean (SD), min-max of S, t, n_s and good/bad % per row (Tables VII-IX, XI, XIII)."""
        good, bad = self.settings["good_score"], self.settings["bad_score"]
        head = ["system", "N"]
        for _, name in MEASURES:
            head += [f"{name} mean (SD)", f"{name} min-max"]
        head += [f"good % (S<{good:g})", f"bad % (S>{bad:g})"]
        lines = [md_row(head), md_row(["---"] * len(head))]
        out: dict[str, Any] = {}
        for label, items in rows:
            entry: dict[str, Any] = {"N": len(items)}
            cells = [label, str(len(items))]
            for m, _ in MEASURES:
                d = stats.describe([it.value(m) for it in items])
                entry[m] = d
                cells += [f"{fmt(d['mean'])} ({fmt(d['sd'])})", f"{fmt(d['min'])}-{fmt(d['max'])}"]
            entry["good_pct"] = stats.percent([it.score < good for it in items])
            entry["bad_pct"] = stats.percent([it.score > bad for it in items])
            if items and isinstance(items[0], Run):
                entry["unfinished"] = sum(not it.result.get("finished", True) for it in items)
            cells += [fmt(entry["good_pct"], 0), fmt(entry["bad_pct"], 0)]
            lines.append(md_row(cells))
            out[label] = entry
        self.md += [*lines, ""]
        self.data[key] = out

    def ttest_rows(
        self,
        key: str,
        comparisons: Sequence[tuple[str, Sequence[Any], str, Sequence[Any], str]],
        measures: Sequence[tuple[str, str]] = MEASURES,
        value: Callable[[Any, str], float | None] | None = None,
    ) -> None:
        """One-tailed t-tests: each comparison (label_a, a, label_b, b, 'less'|'greater')."""
        value = value or (lambda item, m: item.value(m))
        sign = {"less": "<", "greater": ">"}
        head = ["H1", *[name for _, name in measures]]
        lines = [md_row(head), md_row(["---"] * len(head))]
        out: dict[str, Any] = {}
        for la, a, lb, b, alt in comparisons:
            h1 = f"{la} {sign[alt]} {lb}"
            cells, entry = [h1], {}
            for m, _ in measures:
                res = stats.one_tailed(
                    [value(x, m) for x in a], [value(x, m) for x in b], alt, self.kind, self.levels
                )
                entry[m] = res
                cells.append(sig(res))
            lines.append(md_row(cells))
            out[h1] = entry
        self.md += [*lines, "", sig_note(self.kind), ""]
        self.data[key] = out

    # ---- analyses -----------------------------------------------------------------------
    def summary(self) -> None:
        self.md += ["## Summary of all runs", ""]
        rows = []
        for proto in self.protocols():
            for stage in ("first", "mirror"):
                for label, items in self.groups(self.select(protocol=proto, stage=stage)):
                    where = Path(items[0].spec["world"]).stem
                    if items[0].spec.get("world_generator"):
                        seeds = {it.spec["world_generator"]["seed"] for it in items}
                        where = f"{len(seeds)} generated worlds"
                    rows.append((f"{proto}: {label} ({where})", items))
        self.metric_rows("summary", rows)
        unfinished = [r.run_id for r in self.runs if not r.result.get("finished", True)]
        self.data["unfinished"] = unfinished
        self.md += [f"Unfinished runs (timeout; t is the timeout): {len(unfinished)}", ""]
        ns = stats.describe([r.n_s for r in self.runs])["mean"]
        phi = stats.describe([r.t for r in self.runs])["mean"] / ns if ns else None
        self.data["phi_of_these_runs"] = phi
        self.md += [f"phi of these runs (eq. 17, mean t / mean n_s): {fmt(phi, 2)}", ""]
        if self.failed:
            self.md += [f"Failed runs: {len(self.failed)}", ""]
            self.md += [f"- `{f['run_id']}`: {f.get('error')}" for f in self.failed[:50]]
            self.md.append("")
        self.data["failed"] = [{"run_id": f["run_id"], "error": f.get("error")}
                               for f in self.failed]

    def main(self) -> None:
        proto = next((m["protocol"] for m in self.metas if "main" in m.get("report", [])), None)
        if proto is None:
            return
        first = self.groups(self.select(protocol=proto, stage="first"))
        mirror = self.groups(self.select(protocol=proto, stage="mirror"))
        combined = [(label, self.pairs(items)) for label, items in first]
        combined = [(label, ps) for label, ps in combined if ps]
        self.md += [f"## Table VII - Maze World, untrained robots ({proto})", ""]
        self.metric_rows("table_vii", first)
        if mirror:
            self.md += ["## Table VIII - Mirror World, trained robots", ""]
            self.metric_rows("table_viii", mirror)
            self.md += ["## Table IX - both worlds (per run: mean of its Maze and Mirror run)", ""]
            self.metric_rows("table_ix", combined)
            improved = {}
            for label, ps in combined:
                improved[label] = stats.percent([p.mirror.score < p.first.score for p in ps])
            self.md += ["Mirror run better than its Maze run (S): " + ", ".join(
                f"{k} {fmt(v, 0)}%" for k, v in improved.items()), ""]
            self.data["mirror_improved_pct"] = improved
        self.md += ["## Table X - one-tailed t-tests between systems", ""]
        for title, key, groups in (("Maze World", "maze", first), ("Mirror World", "mirror",
                                   mirror), ("both worlds", "combined", combined)):
            if not groups:
                continue
            comps = system_comparisons(groups)
            if comps:
                self.md += [f"### {title}", ""]
                self.ttest_rows(f"table_x_{key}", comps)
        self.rates(first)
        self.long_stalls(first)
        self.fig7(first, mirror, combined)

    def rates(self, groups: Sequence[tuple[str, list[Run]]]) -> None:
        self.md += ["## Rates (Maze World): mean % over runs, overall / during stalls", ""]
        head = ["system", *[f"{name} all / stalls" for _, name in RATE_KEYS]]
        lines = [md_row(head), md_row(["---"] * len(head))]
        out: dict[str, Any] = {}
        for label, items in groups:
            cells, entry = [label], {}
            for key, _ in RATE_KEYS:
                o = stats.describe([r.rate("overall", key) for r in items])
                s = stats.describe([r.rate("stalls", key) for r in items])
                entry[key] = {"overall": o, "stalls": s}
                cells.append(f"{fmt(o['mean'])} / {fmt(s['mean'])}")
            lines.append(md_row(cells))
            out[label] = entry
        self.md += [*lines, ""]
        self.data["rates"] = out
        self.md += ["Within each system, H1: rate during stalls > overall rate:", ""]

        def scoped(item: tuple[Run, str], key: str) -> float | None:
            run, scope = item
            return run.rate(scope, key)

        comps = []
        for label, items in groups:
            comps.append((f"{label} stalls", [(r, "stalls") for r in items],
                          f"{label} overall", [(r, "overall") for r in items], "greater"))
        comps += [
            (f"{la} stalls", [(r, "stalls") for r in a], f"{lb} stalls",
             [(r, "stalls") for r in b], "greater")
            for la, a, lb, b, _ in system_comparisons(groups, alt="greater")
        ]
        self.ttest_rows("rates_tests", comps, RATE_KEYS, scoped)

    def long_stalls(self, groups: Sequence[tuple[str, list[Run]]]) -> None:
        """Long stall sequences (> 1 period): all runs, and runs with n_s above their mean."""
        self.md += ["## Long stall sequences (Maze World)", ""]
        out: dict[str, Any] = {}
        for scope in ("all runs", "runs with n_s above the system mean"):
            head = ["system", "runs", "sequences", "per run", "length", "repeats", "change %",
                    "ended by difference %", "untried success %"]
            lines = [md_row(head), md_row(["---"] * len(head))]
            pooled: dict[str, list[dict[str, Any]]] = {}
            per_run: dict[str, list[float]] = {}
            for label, items in groups:
                if scope != "all runs":
                    mean_ns = stats.describe([r.n_s for r in items])["mean"]
                    items = [r for r in items if r.n_s > mean_ns]
                seqs = [s for r in items for s in (r.result.get("long_stall_sequences") or [])]
                pooled[label] = seqs
                per_run[label] = [len(r.result.get("long_stall_sequences") or []) for r in items]
                entry = {
                    "runs": len(items),
                    "sequences": len(seqs),
                    "per_run": stats.describe(per_run[label]),
                    "length": stats.describe([s["length"] for s in seqs]),
                    "repeats": stats.describe([s["repeats"] for s in seqs]),
                    "change_rate": stats.describe([s["change_rate"] for s in seqs]),
                    "ended_by_difference_pct": stats.percent(
                        [bool(s["ended_by_difference"]) for s in seqs]),
                    "untried_success_pct": stats.percent(
                        [bool(s["untried_success"]) for s in seqs]),
                }
                out.setdefault(scope, {})[label] = entry
                lines.append(md_row([
                    label, str(entry["runs"]), str(entry["sequences"]),
                    fmt(entry["per_run"]["mean"], 2), fmt(entry["length"]["mean"], 2),
                    fmt(entry["repeats"]["mean"], 2), fmt(entry["change_rate"]["mean"]),
                    fmt(entry["ended_by_difference_pct"], 0), fmt(entry["untried_success_pct"], 0),
                ]))
            self.md += [f"### {scope}", "", *lines, ""]
            comps = []
            labels = [label for label, _ in groups]
            for la, lb in ordered_pairs(labels):
                comps.append((la, pooled[la], lb, pooled[lb]))
            if comps:
                measures = (("length", "length <"), ("repeats", "repeats <"),
                            ("change_rate", "change rate >"), ("per_run", "sequences/run <"))
                head = ["H1 (better system first)", *[n for _, n in measures]]
                lines = [md_row(head), md_row(["---"] * len(head))]
                tests: dict[str, Any] = {}
                for la, sa, lb, sb in comps:
                    cells, entry = [f"{la} vs {lb}"], {}
                    for m, _ in measures:
                        if m == "per_run":
                            res = stats.one_tailed(per_run[la], per_run[lb], "less", self.kind,
                                                   self.levels)
                        else:
                            alt = "greater" if m == "change_rate" else "less"
                            res = stats.one_tailed([s[m] for s in sa], [s[m] for s in sb], alt,
                                                   self.kind, self.levels)
                        entry[m] = res
                        cells.append(sig(res))
                    lines.append(md_row(cells))
                    tests[f"{la} vs {lb}"] = entry
                out.setdefault(scope + " tests", tests)
                self.md += [*lines, ""]
        self.data["long_stalls"] = out

    def params(self) -> None:
        runs = self.select(protocol="params", stage="first")
        if not runs:
            return
        rows = self._baseline()
        rows += [(f"{label} (k1 {items[0].spec['k1']:.3f}, b {items[0].spec['b']:g})", items)
                 for label, items in self.groups(runs)]
        self.md += ["## Table XI - S3 with other parameters (Maze World)", ""]
        self.metric_rows("table_xi", rows)
        s1 = next((items for label, items in rows if label.startswith("S1")), None)
        if s1:
            self.md += ["## Table XII - significance against S1", ""]
            comps = [(label, items, "S1", s1, "less") for label, items in rows
                     if not label.startswith("S1")]
            self.ttest_rows("table_xii", comps)
        else:
            self.md += ["Table XII needs S1 runs: pass the `main` results dir too.", ""]

    def _baseline(self) -> list[tuple[str, list[Run]]]:
        rows = []
        for system in ("S1", "S3"):
            items = self.select(protocol="main", stage="first", system=system)
            if items:
                rows.append((f"{system} (main, k1 {items[0].spec['k1']:.3f}, "
                             f"b {items[0].spec['b']:g})", items))
        return rows

    def weak(self) -> None:
        runs = self.select(protocol="weak", stage="first")
        if not runs:
            return
        rows = self.groups(runs)
        strong = self.select(protocol="main", stage="first", system="S1")
        self.md += ["## Table XIII - weak learning (Maze World)", ""]
        all_rows = list(rows) + ([("S1 strong (main)", strong)] if strong else [])
        self.metric_rows("table_xiii", all_rows)
        by_sys = {items[0].spec["system"]: (label, items) for label, items in rows}
        comps = []
        if "S1" in by_sys and "S3" in by_sys:
            comps.append((*by_sys["S3"], *by_sys["S1"], "less"))
        if "S3" in by_sys and strong:
            comps.append((*by_sys["S3"], "S1 strong (main)", strong, "less"))
        if comps:
            self.md += ["## Table XIV - weak learning, significance", ""]
            self.ttest_rows("table_xiv", comps)


    def series_table(self, key: str, series: dict[str, dict[float, list[Run]]], x: str) -> None:
        xs = sorted({v for pts in series.values() for v in pts})
        head = [f"series \\ {x}", *[f"{v:g}" for v in xs]]
        lines = [md_row(head), md_row(["---"] * len(head))]
        out: dict[str, Any] = {}
        for name, pts in series.items():
            cells, entry = [name], {}
            for v in xs:
                items = pts.get(v, [])
                s = stats.describe([r.score for r in items])
                d = stats.describe([r.rate("overall", "idiotypic_difference") for r in items])
                entry[f"{v:g}"] = {"N": len(items), "S": s, "difference": d}
                cells.append(f"{fmt(s['mean'])} / {fmt(d['mean'])}%" if items else "-")
            lines.append(md_row(cells))
            out[name] = entry
        self.md += ["Cells: mean S / mean idiotypic difference rate.", "", *lines, ""]
        self.data[key] = out

