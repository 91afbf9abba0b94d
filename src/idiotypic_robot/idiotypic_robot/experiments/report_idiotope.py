"""The `idiotope` analysis: fixed vs variable idiotope (S4; paper VII-B), paired runs.

The runs of each protocol that asks for it are split into its fixed-idiotope group and its
variable-idiotope group (spec key `idiotope`); a fixed and a variable run are a pair when they
share world, system, paratope and seed. Tables: the metrics of each group, the rates, a
two-tailed paired t-test of variable - fixed for S, t and n_s, and how the variable runs'
final idiotopes compare with Table IV (config/idiotope.csv) and with their random starts.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from idiotypic_robot.core.idiotope import random_idiotope
from idiotypic_robot.core.tables import read_idiotope
from idiotypic_robot.experiments import stats
from idiotypic_robot.experiments.report_runs import (
    MEASURES,
    ReportState,
    Run,
    fmt,
    md_row,
    sig,
)

PAIR_KEYS = ("world", "system", "paratope", "seed")
# S, t and n_s, and the doorways passed: how far a run got (most informative when runs time out)
PAIRED_MEASURES = (*MEASURES, ("doorways", "doorways passed"))


def _value(run: Run, measure: str) -> float | None:
    if measure == "doorways":
        value = run.result.get("doorways_passed")
        return None if value is None else float(value)
    return run.value(measure)


def _key(run: Run) -> tuple:
    return tuple(run.spec.get(k) for k in PAIR_KEYS)


def _correlation(a: np.ndarray, b: np.ndarray) -> float | None:
    if np.std(a) == 0 or np.std(b) == 0:
        return None
    return float(np.corrcoef(a.ravel(), b.ravel())[0, 1])


class ReportIdiotope(ReportState):
    """A part of report.Report (see ReportState)."""

    def idiotope(self) -> None:
        for meta in self.metas:
            if "idiotope" in meta.get("report", []):
                self._idiotope(meta["protocol"])

    def _idiotope(self, proto: str) -> None:
        runs = self.select(protocol=proto, stage="first")
        fixed = [r for r in runs if r.spec.get("idiotope") is None]
        variable = [r for r in runs if r.spec.get("idiotope") is not None]
        if not fixed or not variable:
            self.md += [f"The idiotope analysis of {proto} needs fixed and variable runs.", ""]
            return
        label_f, label_v = fixed[0].spec["label"], variable[0].spec["label"]
        self.md += [f"## Fixed vs variable idiotope ({proto}, Maze World)", ""]
        self.metric_rows(f"idiotope_{proto}", [(label_f, fixed), (label_v, variable)])
        self.rates([(label_f, fixed), (label_v, variable)])
        by_key = {_key(r): r for r in fixed}
        pairs = [(by_key[_key(v)], v) for v in variable if _key(v) in by_key]
        self._idiotope_paired(proto, label_f, label_v, pairs)
        self._matrices(proto, variable)

    def _idiotope_paired(self, proto: str, label_f: str, label_v: str,
                pairs: Sequence[tuple[Run, Run]]) -> None:
        self.md += [f"### Paired by paratope and seed: {label_v} - {label_f} ({len(pairs)} "
                    "pairs)", ""]
        head = ["measure", "mean diff (SD)", "variable lower", "paired t-test (two-tailed)"]
        lines = [md_row(head), md_row(["---"] * len(head))]
        out: dict[str, Any] = {}
        for m, name in PAIRED_MEASURES:
            values = [(_value(f, m), _value(v, m)) for f, v in pairs]
            res = stats.paired([b for _, b in values], [a for a, _ in values],
                               levels=self.levels)
            res["variable_lower"] = sum(a is not None and b is not None and b < a
                                        for a, b in values)
            out[m] = res
            lines.append(md_row([name, f"{fmt(res['mean_diff'])} ({fmt(res['sd_diff'])})",
                                 f"{res['variable_lower']} of {len(pairs)}", sig(res)]))
        done_f = sum(bool(f.result.get("finished")) for f, _ in pairs)
        done_v = sum(bool(v.result.get("finished")) for _, v in pairs)
        out["finished"] = {label_f: done_f, label_v: done_v}
        self.md += [*lines, "", "A test cell gives the highest level (95% or 99%) at which the "
                    "mean paired difference differs from 0, or `no`. Finished runs (goal "
                    f"reached before the timeout): {label_f} {done_f}, {label_v} {done_v} of "
                    f"{len(pairs)}.", ""]
        self.data[f"idiotope_{proto}_paired"] = out

    def _matrices(self, proto: str, variable: Sequence[Run]) -> None:
        finals = [np.asarray(r.result["final_idiotope"], dtype=float) for r in variable
                  if r.result.get("final_idiotope") is not None]
        if not finals:
            return
        table4 = read_idiotope()
        starts = [random_idiotope(int(r.spec["seed"])) for r in variable
                  if r.result.get("final_idiotope") is not None]
        mean_final = np.mean(finals, axis=0)
        out = {
            "runs": len(finals),
            "corr_mean_final_vs_table_iv": _correlation(mean_final, table4),
            "corr_final_vs_table_iv": stats.describe(
                [_correlation(f, table4) for f in finals]),
            "corr_start_vs_table_iv": stats.describe(
                [_correlation(s, table4) for s in starts]),
            "mean_final_idiotope": mean_final.round(4).tolist(),
        }
        self.data[f"idiotope_{proto}_matrices"] = out
        d_final, d_start = out["corr_final_vs_table_iv"], out["corr_start_vs_table_iv"]
        self.md += ["### Variable idiotopes against Table IV", "",
                    f"Pearson correlation over the 128 elements with Table IV "
                    f"(config/idiotope.csv), {len(finals)} variable runs: random starts "
                    f"{fmt(d_start['mean'], 3)} (SD {fmt(d_start['sd'], 3)}), final idiotopes "
                    f"{fmt(d_final['mean'], 3)} (SD {fmt(d_final['sd'], 3)}); the mean final "
                    f"idiotope {fmt(out['corr_mean_final_vs_table_iv'], 3)}.", ""]
