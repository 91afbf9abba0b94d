"""Issue 25's acceptance of an S1 results dir: the adopted S1 on the evaluation seeds.

    .venv/bin/idiotypic experiment s1-eval --out results/s1-eval --keep-trajectories
    .venv/bin/python scripts/s1_acceptance.py results/s1-eval

Prints one line per criterion (its figure, its bound, pass or FAIL) and exits 0 when all
pass, 1 when any fails. The criteria (the paper's S1 in Maze World, section VI-D):
finished >= 28 of 30; mean t within 25% of 277 s; max t <= 800 s; mean n_s within 25% of 45;
the long stall sequences of the runs with above-mean n_s (as the paper sampled them) within
25% of 8.53 periods with a pooled change rate <= 30%; no stall sequence longer than 100
periods; no 60 s window in which the pose stays within 1 cm and 1 degree; no wedged window
found by `idiotypic anatomy`.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.anatomy import AnatomySettings, Names
from idiotypic_robot.experiments.anatomy_results import analyse_results
from idiotypic_robot.experiments.calibration.objective import busy_runs
from idiotypic_robot.experiments.store import read_records

PAPER = {"t": 277.0, "stalls": 45.0, "long_length": 8.53}
WITHIN = 0.25
MIN_FINISHED = 28
MAX_T = 800.0
MAX_CHANGE = 30.0
MAX_SEQUENCE = 100
STILL_WINDOW_S = 60.0
STILL_M = 0.01
STILL_RAD = math.radians(1.0)


def still_windows(traj: list[list[float]]) -> int:
    """Windows of STILL_WINDOW_S s (from each row) whose poses stay within STILL_M of and
    STILL_RAD from the first one."""
    a = np.asarray(traj, dtype=float)
    if len(a) < 2:
        return 0
    t, x, y, yaw = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
    found, k, n = 0, 0, len(a)
    while k < n:
        end = int(np.searchsorted(t, t[k] + STILL_WINDOW_S))
        if end >= n:
            break
        d = np.hypot(x[k:end + 1] - x[k], y[k:end + 1] - y[k])
        turn = np.abs(np.angle(np.exp(1j * (yaw[k:end + 1] - yaw[k]))))
        if d.max() <= STILL_M and turn.max() <= STILL_RAD:
            found += 1
            k = end  # count windows that do not overlap
        else:
            k += 1
    return found


def within(value: float | None, paper: float) -> bool:
    return value is not None and abs(value - paper) <= WITHIN * paper


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: s1_acceptance.py RESULTS_DIR", file=sys.stderr)
        return 2
    folder = Path(argv[0])
    try:
        records = [r for r in read_records(folder).values() if r.get("status") == "ok"]
        anatomy = analyse_results(folder, AnatomySettings.load(), Names.from_config())
    except InputError as exc:
        print(exc, file=sys.stderr)
        return 2
    runs = [r["result"] for r in records]
    if not runs:
        print(f"{folder}: no successful runs", file=sys.stderr)
        return 2
    seqs = [s for r in runs for s in r.get("long_stall_sequences") or []]
    busy = [s for r in busy_runs(runs) for s in r.get("long_stall_sequences") or []]
    lengths = [s["length"] for s in busy]
    changes = [s["change_rate"] for s in busy if s.get("change_rate") is not None]
    mean_t = float(np.mean([r["t"] for r in runs]))
    mean_n = float(np.mean([r["stalls"] for r in runs]))
    long_len = float(np.mean(lengths)) if lengths else None
    change = float(np.mean(changes)) if changes else None
    longest = max((s["length"] for s in seqs), default=0)
    still = sum(still_windows(r["trajectory"]) for r in runs if r.get("trajectory"))
    with_traj = sum(bool(r.get("trajectory")) for r in runs)
    wedged = next(k for k in anatomy["traps"]["kinds"] if k["kind"] == "wedged")
    finished = sum(bool(r["finished"]) for r in runs)
    rows = [
        ("finished", f"{finished} of {len(runs)}", f">= {MIN_FINISHED}", finished >= MIN_FINISHED),
        ("mean t", f"{mean_t:.1f} s", "277 +- 25%", within(mean_t, PAPER["t"])),
        ("max t", f"{max(r['t'] for r in runs):.1f} s", f"<= {MAX_T:g}",
         max(r["t"] for r in runs) <= MAX_T),
        ("mean n_s", f"{mean_n:.1f}", "45 +- 25%", within(mean_n, PAPER["stalls"])),
        ("long stall length (above-mean n_s runs)",
         "none" if long_len is None else f"{long_len:.2f} ({len(lengths)} seqs)",
         "8.53 +- 25%", within(long_len, PAPER["long_length"])),
        ("long stall change rate (same)", "none" if change is None else f"{change:.1f}%",
         f"<= {MAX_CHANGE:g}%", change is not None and change <= MAX_CHANGE),
        ("longest stall sequence", f"{longest} periods", f"<= {MAX_SEQUENCE}",
         longest <= MAX_SEQUENCE),
        ("60 s windows within 1 cm and 1 deg", f"{still} ({with_traj} runs with trajectory)",
         "0", still == 0 and with_traj == len(runs)),
        ("wedged windows (anatomy)", f"{wedged['findings']} in {wedged['runs']} runs", "0",
         wedged["findings"] == 0 and anatomy["detailed"] == len(runs)),
    ]
    width = max(len(r[0]) for r in rows)
    for name, figure, bound, ok in rows:
        print(f"{name:<{width}}  {figure:>26}  {bound:>12}  {'pass' if ok else 'FAIL'}")
    return 0 if all(r[3] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
