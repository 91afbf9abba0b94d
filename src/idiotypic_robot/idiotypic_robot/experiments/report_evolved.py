"""The `evolved` analysis: a starting paratope made by `idiotypic evolve` against P1-P5.

In each world of the protocols that ask for it, the runs from the paratopes named in
PAPER_PARATOPES (the paper's eq. 10 matrices P1-P5) are pooled, and each other paratope's
runs (the evolved one) are tested against them: one-tailed t-tests (the settings' kind, Welch
by default), H1: the evolved paratope's S, t and n_s are lower. The held evaluation of
docs/beyond/evolved-paratopes.md.
"""

from __future__ import annotations

from pathlib import Path

from idiotypic_robot.experiments.report_runs import ReportState

PAPER_PARATOPES = ("P1", "P2", "P3", "P4", "P5")


class ReportEvolved(ReportState):
    """A part of report.Report (see ReportState)."""

    def evolved(self) -> None:
        for proto in sorted(self.protocols_reporting("evolved")):
            runs = self.select(protocol=proto, stage="first")
            comparisons = []
            for world in sorted({r.spec["world"] for r in runs}):
                here = [r for r in runs if r.spec["world"] == world]
                paper = [r for r in here if r.spec["paratope"] in PAPER_PARATOPES]
                where = Path(world).stem
                for name in sorted({r.spec["paratope"] for r in here} - set(PAPER_PARATOPES)):
                    mine = [r for r in here if r.spec["paratope"] == name]
                    comparisons.append((f"{Path(name).stem} ({where})", mine,
                                        f"P1-P5 ({where})", paper, "less"))
            if not comparisons:
                self.md += [f"The evolved analysis of {proto} needs runs from a paratope "
                            "other than P1-P5.", ""]
                continue
            self.md += [f"## Evolved starting paratope vs P1-P5 ({proto})", ""]
            rows: dict[str, list] = {}
            for la, a, lb, b, _ in comparisons:
                rows.setdefault(la, a)
                rows.setdefault(lb, b)
            self.metric_rows(f"evolved_{proto}", list(rows.items()))
            self.ttest_rows(f"evolved_{proto}_tests", comparisons)
