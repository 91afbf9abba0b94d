"""`idiotypic report`: the paper's Tables VII-XIV (report.md) and Figs. 3-7 (PNG) from results.

Every number comes from results.jsonl: S is recomputed from each run's t and n_s with the phi
the run used (S = (phi n_s + t) / 2). report.json holds the same numbers for scripts and tests;
runs.csv one row per run (experiments/runs_table.py) for pandas, R or a spreadsheet.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from idiotypic_robot.core.files import output_dir
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.figures import ReportFigures, plot_good_bad
from idiotypic_robot.experiments.report_evolved import ReportEvolved
from idiotypic_robot.experiments.report_generalisation import ReportGeneralisation
from idiotypic_robot.experiments.report_idiotope import ReportIdiotope
from idiotypic_robot.experiments.report_runs import Pair, Run
from idiotypic_robot.experiments.report_tables import ReportTables
from idiotypic_robot.experiments.runs_table import RUNS_CSV, write_runs_csv
from idiotypic_robot.experiments.store import read_meta, read_records
from idiotypic_robot.outputs import write_output


class Report(ReportTables, ReportFigures, ReportGeneralisation, ReportIdiotope, ReportEvolved):
    """One report over results dirs: loads the runs, selects them, runs the analyses, writes."""

    def __init__(self, folders: Sequence[Path], settings: dict[str, Any]) -> None:
        self.settings = settings
        self.levels = tuple(settings["levels"])
        self.kind = settings["t_test"]
        self.metas: list[dict[str, Any]] = []
        self.runs: list[Run] = []
        self.failed: list[dict[str, Any]] = []
        for folder in folders:
            meta = read_meta(folder)
            self.metas.append(meta)
            records = read_records(folder)
            # In the protocol's order, not the order the workers finished in: every sum and
            # mean of the report is then the same whichever order the runs ended in.
            planned = {rid: i for i, rid in enumerate(meta.get("run_ids", []))}
            order = sorted(records, key=lambda rid: (planned.get(rid, len(planned)), rid))
            for rid in order:
                rec = records[rid]
                if rec["status"] == "ok" and rec.get("result"):
                    self.runs.append(Run(rid, rec["spec"], rec["result"]))
                else:
                    self.failed.append(rec)
        self.md: list[str] = []
        self.data: dict[str, Any] = {"sources": [str(f) for f in folders]}
        self.figures: list[str] = []

    # ---- selection helpers -------------------------------------------------------------
    def select(self, **where: Any) -> list[Run]:
        return [r for r in self.runs if all(r.spec.get(k) == v for k, v in where.items())]

    def protocols(self) -> list[str]:
        return [m["protocol"] for m in self.metas]

    def protocols_reporting(self, item: str) -> set[str]:
        """The protocols whose `report` list asks for analysis `item`."""
        return {m["protocol"] for m in self.metas if item in m.get("report", ["summary"])}

    def analyses(self) -> list[str]:
        seen: list[str] = []
        for meta in self.metas:
            for item in meta.get("report", ["summary"]):
                if item not in seen:
                    seen.append(item)
        return seen

    def groups(self, runs: Sequence[Run]) -> list[tuple[str, list[Run]]]:
        order: dict[str, list[Run]] = {}
        for r in runs:
            order.setdefault(r.spec["label"], []).append(r)
        return list(order.items())

    def pairs(self, runs_first: Sequence[Run]) -> list[Pair]:
        by_parent = {r.spec.get("depends_on"): r for r in self.runs if r.spec["stage"] == "mirror"}
        return [Pair(r, by_parent[r.run_id]) for r in runs_first if r.run_id in by_parent]

    def _count_not_run(self) -> str:
        """report.json's runs_planned (the results dirs' n_runs) and runs_not_run (planned runs
        with no record yet: an interrupted protocol); the report.md note on them, if any."""
        planned = sum(int(m.get("n_runs", 0)) for m in self.metas)
        missing = max(0, planned - len(self.runs) - len(self.failed))
        self.data["runs_planned"], self.data["runs_not_run"] = planned, missing
        return (f", not run yet: {missing} of the {planned} planned (an interrupted protocol: "
                "`idiotypic experiment ... --resume` runs them)") if missing else ""

    def write(self, out: Path) -> Path:
        output_dir(out)
        return self._write(out)

    def _write(self, out: Path) -> Path:
        not_run = self._count_not_run()
        phis = ", ".join(sorted({format(m["phi"], "g") for m in self.metas}))
        self.md = ["# Experiment report", "",
                   f"Sources: {', '.join(self.data['sources'])}. Protocols: "
                   f"{', '.join(self.protocols())}. Runs ok: {len(self.runs)}, failed: "
                   f"{len(self.failed)}{not_run}. S = (phi n_s + t) / 2 with phi "
                   f"{phis}; good S < "
                   f"{self.settings['good_score']:g}, bad S > {self.settings['bad_score']:g}.", ""]
        self._fig7_groups = []
        for item in self.analyses():
            if item == "summary":
                self.summary()
            elif item == "main":
                self.main()
            elif item == "params":
                self.params()
            elif item == "weak":
                self.weak()
            elif item == "idiotope":
                self.idiotope()
            elif item == "k1-sweep":
                self.k1_sweep(out)
            elif item == "b-sweep":
                self.b_sweep(out)
            elif item == "generalisation":
                self.generalisation()
            elif item == "evolved":
                self.evolved()
        if self._fig7_groups and any(g for _, g in self._fig7_groups):
            plot_good_bad(out / "fig7_good_bad.png", self._fig7_groups, self.settings)
            self.figures.append("fig7_good_bad.png")
        if self.figures:
            self.md += ["## Figures", ""] + [f"![{f}]({f})" for f in self.figures] + [""]
        self.data["figures"] = self.figures
        write_runs_csv(out / RUNS_CSV, self.runs, self.settings)
        self.md += [f"One row per run (spec and summary measures): [{RUNS_CSV}]({RUNS_CSV}).", ""]
        write_output(out / "report.md", "\n".join(self.md), "report")
        write_output(out / "report.json", json.dumps(self.data, indent=1, sort_keys=True),
                     "report")
        return out / "report.md"


def build_report(folders: Sequence[Path], out: Path | None, settings: dict[str, Any]
                 ) -> tuple[Path, dict[str, Any]]:
    """Write the report; its report.md and the numbers of report.json."""
    if not folders:
        raise InputError("report: give at least one results dir")
    report = Report(folders, settings)
    if not report.runs and not report.failed:
        raise InputError(f"{folders[0]}: no runs recorded yet")
    return report.write(out or folders[0]), report.data
