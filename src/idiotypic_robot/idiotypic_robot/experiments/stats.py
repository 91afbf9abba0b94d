"""Descriptive statistics and one-tailed t-tests as used in the paper's Tables VII-XIV."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy import stats as sps


def clean(values: Sequence[float | None]) -> list[float]:
    """Drop missing values (e.g. difference_success of a run with no difference)."""
    return [float(v) for v in values if v is not None and math.isfinite(float(v))]


def describe(values: Sequence[float | None]) -> dict[str, Any]:
    """n, mean, sample SD (n-1), min, max; None where undefined."""
    xs = clean(values)
    n = len(xs)
    if n == 0:
        return {"n": 0, "mean": None, "sd": None, "min": None, "max": None}
    arr = np.asarray(xs)
    return {
        "n": n,
        "mean": float(arr.mean()),
        "sd": float(arr.std(ddof=1)) if n > 1 else None,
        "min": float(arr.min()),
        "max": float(arr.max()),
    }


def one_tailed(
    a: Sequence[float | None],
    b: Sequence[float | None],
    alternative: str = "less",
    kind: str = "welch",
    levels: Sequence[float] = (0.95, 0.99),
) -> dict[str, Any]:
    """H1: mean(a) < mean(b) ("less") or > ("greater"); Welch or Student (pooled) t-test.

    `significant` is the highest level at which H0 is rejected (e.g. 0.99), or None.
    """
    xa, xb = clean(a), clean(b)
    out: dict[str, Any] = {"n_a": len(xa), "n_b": len(xb), "t": None, "df": None, "p": None,
                           "significant": None, "alternative": alternative, "kind": kind}
    if len(xa) < 2 or len(xb) < 2:
        return out
    if np.std(xa) == 0 and np.std(xb) == 0:
        return out  # t undefined: both samples constant
    res = sps.ttest_ind(xa, xb, equal_var=(kind == "student"), alternative=alternative)
    out.update(t=float(res.statistic), df=float(res.df), p=float(res.pvalue))
    passed = [lvl for lvl in levels if out["p"] < 1.0 - lvl]
    out["significant"] = max(passed) if passed else None
    return out


def confidence_interval(values: Sequence[float | None], level: float = 0.95) -> tuple | None:
    """Two-sided t interval for the mean: mean -/+ t_{(1+level)/2, n-1} * sd / sqrt(n)."""
    xs = clean(values)
    if len(xs) < 2:
        return None
    d = describe(xs)
    half = float(sps.t.ppf((1.0 + level) / 2.0, len(xs) - 1)) * d["sd"] / math.sqrt(len(xs))
    return (d["mean"] - half, d["mean"] + half)


def percent(flags: Sequence[bool]) -> float | None:
    return 100.0 * sum(flags) / len(flags) if flags else None


def paired(
    a: Sequence[float | None],
    b: Sequence[float | None],
    alternative: str = "two-sided",
    levels: Sequence[float] = (0.95, 0.99),
) -> dict[str, Any]:
    """Paired tests of a against b (a[i] with b[i]; a pair with a value missing is dropped):
    the paired t-test and, as the non-parametric check, the Wilcoxon signed-rank test (zero
    differences dropped). `alternative`: "two-sided" (H1: the mean difference a - b is not 0),
    "less" (a below b) or "greater". `significant` / `significant_wilcoxon`: the highest level
    at which H0 is rejected, or None."""
    pairs = [(float(x), float(y)) for x, y in zip(a, b, strict=True)
             if x is not None and y is not None and math.isfinite(float(x))
             and math.isfinite(float(y))]
    diffs = [x - y for x, y in pairs]
    out: dict[str, Any] = {"n": len(pairs), "mean_diff": describe(diffs)["mean"],
                           "sd_diff": describe(diffs)["sd"], "t": None, "df": None, "p": None,
                           "significant": None, "w": None, "p_wilcoxon": None,
                           "significant_wilcoxon": None, "alternative": alternative}
    if len(pairs) < 2 or np.std(diffs) == 0:
        return out  # t undefined: too few pairs, or every difference the same
    xa, xb = np.asarray([p[0] for p in pairs]), np.asarray([p[1] for p in pairs])

    def level(p: float) -> float | None:
        passed = [lvl for lvl in levels if p < 1.0 - lvl]
        return max(passed) if passed else None

    res = sps.ttest_rel(xa, xb, alternative=alternative)
    out.update(t=float(res.statistic), df=float(len(pairs) - 1), p=float(res.pvalue))
    out["significant"] = level(out["p"])
    if np.any(np.asarray(diffs) != 0):
        w = sps.wilcoxon(xa, xb, alternative=alternative)
        out.update(w=float(w.statistic), p_wilcoxon=float(w.pvalue))
        out["significant_wilcoxon"] = level(out["p_wilcoxon"])
    return out
