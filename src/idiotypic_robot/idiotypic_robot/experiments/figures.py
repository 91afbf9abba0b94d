"""The report's figures: Figs. 3-6 (the k1 and b sweeps) and Fig. 7 (good/bad runs), as PNG.

`ReportFigures` holds the sweep analyses, which write their table and their figures;
`report.Report` mixes it in. matplotlib is imported only when a figure is drawn.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from idiotypic_robot.experiments import stats
from idiotypic_robot.experiments.report_runs import ReportState, Run, fmt, group_series
from idiotypic_robot.outputs import save_figure


class ReportFigures(ReportState):
    """A part of report.Report (see ReportState)."""





    def k1_sweep(self, out: Path) -> None:
        runs = self.select(protocol="k1-sweep", stage="first")
        if not runs:
            return
        series = group_series(runs, lambda r: r.spec["system"] != "S1",
                         lambda r: r.spec["system"] + (f" b={r.spec['b']:g}"
                                                       if r.spec["system"] == "S3" else ""),
                         lambda r: r.spec["k1"])
        s1 = [r.score for r in runs if r.spec["system"] == "S1"]
        band = stats.confidence_interval(s1, 0.95)
        self.md += ["## k1 sweep (Figs. 3-4): mean S and idiotypic difference % per k1", ""]
        self.series_table("k1_sweep", series, "k1")
        if s1:
            self.md += [f"S1 ({len(s1)} runs): mean S {fmt(stats.describe(s1)['mean'])}, two-sided "
                        f"95% interval {fmt(band[0]) if band else '-'} to "
                        f"{fmt(band[1]) if band else '-'}.", ""]
        self.data["k1_sweep_s1"] = {"S": stats.describe(s1), "ci95": band}
        plot_series(out / "fig3_score_vs_k1.png", series, "k1", "mean S", lambda r: r.score,
                     s1_band=(stats.describe(s1)["mean"], band) if band else None)
        plot_series(out / "fig4_difference_vs_k1.png", series, "k1",
                     "mean idiotypic difference rate (%)",
                     lambda r: r.rate("overall", "idiotypic_difference"))
        self.figures += ["fig3_score_vs_k1.png", "fig4_difference_vs_k1.png"]

    def b_sweep(self, out: Path) -> None:
        runs = self.select(protocol="b-sweep", stage="first")
        if not runs:
            return
        series = group_series(runs, lambda r: True, lambda r: f"k1={r.spec['k1']:.2f}",
                         lambda r: r.spec["b"])
        self.md += ["## b sweep (Fig. 5): mean S per b and k1", ""]
        self.series_table("b_sweep", series, "b")
        lo, hi = self.settings["stable_b_range"]
        band_runs = [r for r in runs if lo <= r.spec["b"] <= hi]
        pooled = group_series(band_runs, lambda r: True, lambda r: f"S3 {lo:g}<=b<={hi:g}",
                         lambda r: r.spec["k1"])
        self.md += [f"## Fig. 6: mean S per k1 for {lo:g} <= b <= {hi:g}", ""]
        self.series_table("b_sweep_stable", pooled, "k1")
        by_k1: dict[float, list[Run]] = {}
        for r in band_runs:
            by_k1.setdefault(r.spec["k1"], []).append(r)
        if by_k1:
            best = min(by_k1, key=lambda k: stats.describe([r.score for r in by_k1[k]])["mean"])
            comps = [(f"k1={best:.2f}", by_k1[best], f"k1={k:.2f}", by_k1[k], "less")
                     for k in sorted(by_k1) if k != best]
            if comps:
                self.md += [f"Best k1 in the stable band: {best:.2f}; one-tailed tests:", ""]
                self.ttest_rows("b_sweep_best_k1", comps, (("S", "S"),))
        s1 = [r.score for r in self.runs if r.spec["system"] == "S1" and r.spec["stage"] == "first"
              and not r.spec["weak"] and r.spec["protocol"] in ("k1-sweep", "main")]
        band = stats.confidence_interval(s1, 0.95)
        s1_band = (stats.describe(s1)["mean"], band) if band else None
        plot_series(out / "fig5_score_vs_b.png", series, "b", "mean S", lambda r: r.score,
                     s1_band=s1_band, logx=True)
        plot_series(out / "fig6_score_vs_k1_stable_b.png", pooled, "k1", "mean S",
                     lambda r: r.score, s1_band=s1_band)
        self.figures += ["fig5_score_vs_b.png", "fig6_score_vs_k1_stable_b.png"]


    def fig7(self, first: Sequence, mirror: Sequence, combined: Sequence) -> None:
        self._fig7_groups = [("Maze", first), ("Mirror", mirror), ("both", combined)]


def plot_series(path: Path, series: dict, xlabel: str, ylabel: str, value: Callable,
                 s1_band: tuple | None = None, logx: bool = False) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name, pts in series.items():
        xs = sorted(pts)
        ys = [stats.describe([value(r) for r in pts[x]])["mean"] for x in xs]
        ax.plot(xs, [float("nan") if y is None else y for y in ys], marker="o", label=name)
    if s1_band is not None:
        mean, (lo, hi) = s1_band
        ax.axhline(mean, color="k", lw=1, label="S1 mean")
        ax.axhspan(lo, hi, color="0.8", alpha=0.5, label="S1 95% interval")
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)


def plot_good_bad(path: Path, worlds: Sequence, settings: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    good, bad = settings["good_score"], settings["bad_score"]
    worlds = [(w, g) for w, g in worlds if g]
    fig, axes = plt.subplots(1, len(worlds), figsize=(4 * len(worlds), 4), squeeze=False)
    for ax, (world, groups) in zip(axes[0], worlds, strict=True):
        labels = [label for label, _ in groups]
        g = [stats.percent([it.score < good for it in items]) or 0.0 for _, items in groups]
        b = [stats.percent([it.score > bad for it in items]) or 0.0 for _, items in groups]
        xs = range(len(labels))
        ax.bar([x - 0.2 for x in xs], g, 0.4, label=f"good (S<{good:g})", color="tab:green")
        ax.bar([x + 0.2 for x in xs], b, 0.4, label=f"bad (S>{bad:g})", color="tab:red")
        ax.set_xticks(list(xs), labels)
        ax.set_ylim(0, 100)
        ax.set_title(world)
        ax.set_ylabel("% of runs")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)

