"""The `generalisation` analysis: systems compared over many generated worlds.

Per world (its generator seed and file hash, from each run's `world_generator`): mean S, t and
n_s of every system. Pooled: the systems' S, t and n_s over all worlds, and S3 vs S1, S3 vs S2,
S2 vs S1 paired by (world, paratope, run seed) - the same starting paratope in the same world -
with a one-tailed paired t-test and a Wilcoxon signed-rank test (H1: the first system lower)
at the levels of config/experiments/settings.yaml. `report.Report` mixes it in.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from idiotypic_robot.experiments import stats
from idiotypic_robot.experiments.report_runs import (
    MEASURES,
    ReportState,
    Run,
    fmt,
    md_row,
    system_comparisons,
)

PAIRED_BY = ("world", "paratope", "seed")  # what a pair of runs shares


def world_key(run: Run) -> tuple[int, str]:
    gen = run.spec["world_generator"]
    return int(gen["seed"]), str(gen.get("sha256", ""))


def pair_key(run: Run) -> tuple[Any, ...]:
    return (world_key(run), run.spec["paratope"], run.spec["seed"])


def _level_cell(level: float | None, p: float | None, stat: str, value: float | None) -> str:
    if p is None or value is None:
        return "n/a"
    mark = f"**{level * 100:g}%**" if level else "no"
    return f"{mark} ({stat}={value:.2f}, p={p:.3g})"


class ReportGeneralisation(ReportState):
    """A part of report.Report (see ReportState)."""

    protocols_reporting: Any  # set by report.Report (the protocol names asking for an analysis)

    def generalisation(self) -> None:
        runs = [r for r in self.runs
                if r.spec.get("world_generator") and r.spec.get("stage") == "first"
                and r.spec.get("protocol") in self.protocols_reporting("generalisation")]
        if not runs:
            return
        groups: dict[str, list[Run]] = {}
        for r in runs:
            groups.setdefault(r.spec["label"], []).append(r)
        labels = sorted(groups)
        worlds = sorted({world_key(r) for r in runs})
        self.md += [f"## Generalisation: {len(labels)} systems over {len(worlds)} generated "
                    "worlds", ""]
        self.md += ["Per world: mean over its runs (one per paratope and run seed).", ""]
        head = ["world (seed, sha256)", "N", *[f"{lb} {name}" for _, name in MEASURES
                                               for lb in labels], "lowest S"]
        lines = [md_row(head), md_row(["---"] * len(head))]
        per_world: dict[str, Any] = {}
        for key in worlds:
            name = f"{key[0]} ({key[1][:8]})" if key[1] else str(key[0])
            entry: dict[str, Any] = {}
            cells = [name, ""]
            for m, _ in MEASURES:
                for lb in labels:
                    items = [r for r in groups[lb] if world_key(r) == key]
                    d = stats.describe([r.value(m) for r in items])
                    entry.setdefault(lb, {"N": len(items)})[m] = d["mean"]
                    cells.append(fmt(d["mean"]))
            cells[1] = "/".join(str(entry[lb]["N"]) for lb in labels)
            scored = [(entry[lb]["S"], lb) for lb in labels if entry[lb]["S"] is not None]
            cells.append(min(scored)[1] if scored else "-")
            lines.append(md_row(cells))
            per_world[name] = entry
        self.md += [*lines, ""]
        best = {lb: sum(1 for e in per_world.values() if e[lb]["S"] is not None and all(
            e[lb]["S"] < e[o]["S"] for o in labels if o != lb and e[o]["S"] is not None))
            for lb in labels}
        self.md += ["Worlds where a system has the lowest mean S: " + ", ".join(
            f"{lb} {n}" for lb, n in best.items()) + f" (of {len(worlds)}).", ""]
        self.md += ["### Pooled over all worlds", ""]
        self.metric_rows("generalisation_pooled", [(lb, groups[lb]) for lb in labels])
        paired = self._generalisation_paired(
            system_comparisons([(lb, groups[lb]) for lb in labels]))
        self.data["generalisation"] = {"worlds": len(worlds), "per_world": per_world,
                                       "lowest_S_worlds": best, "paired": paired,
                                       "paired_by": list(PAIRED_BY)}

    def _generalisation_paired(
        self, comparisons: Sequence[tuple[str, Sequence[Run], str, Sequence[Run], str]]
    ) -> dict[str, Any]:
        """Paired one-tailed tests for each comparison and measure (the Markdown table)."""
        self.md += [f"### Paired comparisons (pairs: same {', '.join(PAIRED_BY)})", ""]
        head = ["H1", "measure", "pairs", "mean difference", "paired t-test",
                "Wilcoxon signed-rank"]
        lines = [md_row(head), md_row(["---"] * len(head))]
        out: dict[str, Any] = {}
        for la, a, lb, b, alt in comparisons:
            by_key = {pair_key(r): r for r in b}
            matched = [(r, by_key[pair_key(r)]) for r in a if pair_key(r) in by_key]
            h1 = f"{la} {'<' if alt == 'less' else '>'} {lb}"
            entry = {}
            for m, name in MEASURES:
                res = stats.paired([x.value(m) for x, _ in matched],
                                              [y.value(m) for _, y in matched], alt,
                                              self.levels)
                entry[m] = res
                lines.append(md_row([
                    h1, name, str(res["n"]), fmt(res["mean_diff"]),
                    _level_cell(res["significant"], res["p"], "t", res["t"]),
                    _level_cell(res["significant_wilcoxon"], res["p_wilcoxon"], "W", res["w"]),
                ]))
            out[h1] = entry
        self.md += [*lines, "", "One-tailed tests, H1: the first system's value is lower; a "
                    "cell gives the highest level at which H1 holds, or `no`. Mean difference: "
                    "first minus second.", ""]
        return out
