"""The traps of a run `idiotypic anatomy` names (experiments/anatomy.py), each with its evidence.

- wedged: `wedged_periods` or more consecutive arbitration periods in which every control
  tick's move was refused by the contact model (the trajectory's refused column,
  headless.metrics TRAJECTORY_COLUMNS), whatever antibody was tried. A trajectory without the
  column (a launch's or a bag's summary, a run made before the column) cannot show it: the
  finding is then not available (`wedged` None, `refused_recorded` false, a note), never
  guessed from the stall antigens or the stall topic;
- loops: `loop_periods` or more consecutive periods whose winners cycle between
  `loop_min_antibodies` to `loop_max_antibodies` antibodies, each of them winning at least
  `loop_min_turns` separate stretches of the span (so the robot returns to it), at a positive
  mean reward (over the span's scored periods), with no route progress: route_left
  (sim.world.model.route_left: the straight legs through the doorways still ahead to the goal line)
  at the span's end is not below its value at the start by more than `loop_progress_tolerance`
  m. Scanned from the left: each loop is the longest span from its first period that meets
  every condition, and the next is looked for after it;
- wandering: a room whose time exceeds `wander_factor` times the median of the per-room times
  of the rooms the run entered (rooms never entered are left out, so an unfinished run's
  unreached rooms do not pull the median to 0). The reference is the run itself: there is no
  per-room reference time for every world (generated worlds included), and the run's median
  says which rooms took far longer than its typical room. With fewer than three rooms entered
  a factor of 2 or more can flag none (no time exceeds twice the mean of two).

Every finding lists its periods, one row each: period, t (its start), the pose at its start
(x, y, yaw_deg), room, the antibody tried (winner) and the dominant antigen with their names,
the reward, its control ticks, how many of them were refused and the per-tick flags (None when
the trajectory has no refused column), and route_left at its start. A finding's figures
(refused ticks, mean reward, antibodies, progress) are summed from its rows and its
explanation is written from those sums. Doorways passed at a time (route_left needs them) are
the doorways whose to-room the track had entered by then (anatomy.rooms). No ROS.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import TYPE_CHECKING, Any

import numpy as np

from idiotypic_robot.experiments.anatomy_spans import ROUND, Periods, true_runs
from idiotypic_robot.headless.metrics import (
    TRAJECTORY_COLUMNS,
    TRAJECTORY_DECIMALS,
    TRAJECTORY_WIDTHS,
    refused_flags,
)
from idiotypic_robot.sim.world.model import route_left

if TYPE_CHECKING:
    from idiotypic_robot.experiments.anatomy import AnatomySettings

# A trajectory time within half its last kept decimal of a period's start or end is that time.
TIME_EPS = 0.5 * 10.0 ** -TRAJECTORY_DECIMALS
YAW_DECIMALS = 1  # degrees of a row's yaw
YAW_COLUMN = TRAJECTORY_COLUMNS.index("yaw")
EXPLAIN_ANTIBODIES = 3  # a wandering room's explanation names its most frequent (JSON: all)
NO_REFUSED = ("the trajectory has no refused column (a launch's or a bag's summary, or a run "
              "made before the column): wedged windows cannot be found and no row says "
              "whether its moves were refused")


@dataclass
class PeriodTable:
    """Per period: the trajectory rows of its ticks, its start pose and room, route_left at its
    start and end; the refused flags of the rows (None: not recorded)."""

    periods: Periods
    lo: np.ndarray  # first trajectory row of the period's ticks
    hi: np.ndarray  # one past its last
    yaw: np.ndarray  # per track point (the start pose first), rad
    flags: np.ndarray | None  # per trajectory row, 0/1
    refused: np.ndarray | None  # refused ticks per period
    route_start: np.ndarray
    route_end: np.ndarray

    @property
    def ticks(self) -> np.ndarray:
        return self.hi - self.lo

    def row(self, p: int) -> dict[str, Any]:
        ps, tr = self.periods, self.periods.track
        s = ps.sels[p]
        k = int(self.lo[p])  # track point k is the pose before the period's first tick
        flags = None if self.flags is None else [int(v) for v in self.flags[k:int(self.hi[p])]]
        return {
            "period": int(s["period"]), "t": round(float(ps.t0[p]), ROUND),
            "x": round(float(tr.x[k]), ROUND), "y": round(float(tr.y[k]), ROUND),
            "yaw_deg": round(math.degrees(float(self.yaw[k])), YAW_DECIMALS),
            "room": ps.world.rooms[int(tr.room[k])].name,
            "winner": ps.winners[p], "winner_name": ps.names.antibody(ps.winners[p]),
            "dominant": ps.dominant[p], "dominant_name": ps.names.antigen(ps.dominant[p]),
            "reward": s.get("reward"), "ticks": int(self.ticks[p]),
            "refused_ticks": None if flags is None else sum(flags), "refused": flags,
            "route_left_m": round(float(self.route_start[p]), ROUND),
        }


def _passed(doorways: Sequence[Mapping[str, Any]], t: float) -> int:
    """Doorways whose to-room the track had entered by time t (they are entered in order)."""
    n = 0
    for d in doorways:
        if d["entered_at"] is None or d["entered_at"] > t + TIME_EPS:
            break
        n += 1
    return n


def period_table(summary: Mapping[str, Any], periods: Periods,
                 doorways: Sequence[Mapping[str, Any]]) -> PeriodTable:
    """A period's ticks are the trajectory rows after its start, up to and including its end;
    `doorways` as anatomy.rooms gives them (when each doorway's to-room was first entered)."""
    traj = summary["trajectory"]
    width = len(traj[0]) if traj else TRAJECTORY_WIDTHS[0]
    rows = np.asarray(traj, dtype=float).reshape(-1, width)
    lo = np.searchsorted(rows[:, 0], periods.t0 + TIME_EPS, "left")
    hi = np.maximum(np.searchsorted(rows[:, 0], periods.t1 + TIME_EPS, "right"), lo)
    world, tr = periods.world, periods.track
    yaw = np.concatenate(([math.radians(world.start.yaw_deg)], rows[:, YAW_COLUMN]))
    listed = refused_flags(traj)
    flags = refused = None
    if listed is not None:
        flags = np.asarray(listed, dtype=int)
        total = np.concatenate(([0], np.cumsum(flags)))
        refused = total[hi] - total[lo]

    def left(k: int, t: float) -> float:
        return route_left(world, float(tr.x[k]), float(tr.y[k]), _passed(doorways, t))

    start = np.asarray([left(int(k), float(t)) for k, t in zip(lo, periods.t0, strict=True)])
    end = np.asarray([left(int(k), float(t)) for k, t in zip(hi, periods.t1, strict=True)])
    return PeriodTable(periods, lo, hi, yaw, flags, refused, start, end)


# ---- finding the spans --------------------------------------------------------------------

def segment_ends(periods: Periods) -> np.ndarray:
    """For each period, one past the last of the consecutive period numbers it is in (a
    summary rebuilt from a damaged recording may lack periods: no span crosses the gap)."""
    numbers = np.asarray([int(s["period"]) for s in periods.sels], dtype=int)
    starts = np.flatnonzero(np.diff(numbers) != 1) + 1
    return np.concatenate((starts, [len(numbers)]))[np.searchsorted(starts, np.arange(
        len(numbers)), "right")]


def wedged_spans(pt: PeriodTable, settings: AnatomySettings) -> list[tuple[int, int]] | None:
    """Runs of `wedged_periods` or more consecutive periods with ticks, every one refused;
    None without the refused column."""
    if pt.refused is None:
        return None
    mask = (pt.ticks > 0) & (pt.refused == pt.ticks)
    out = []
    ends = segment_ends(pt.periods)
    for a, b in true_runs(mask):
        while a <= b:  # split at gaps in the period numbers
            last = min(b, int(ends[a]) - 1)
            if last - a + 1 >= settings.wedged_periods:
                out.append((a, last))
            a = last + 1
    return out


def _window_ends(w: np.ndarray, most: int) -> np.ndarray:
    """For each period i, one past the last period of the longest span from i whose winners
    are at most `most` antibodies (two pointers)."""
    n = len(w)
    ends = np.empty(n, dtype=int)
    counts: Counter = Counter()
    j = 0
    for i in range(n):
        while j < n and (w[j] in counts or len(counts) < most):
            counts[w[j]] += 1
            j += 1
        ends[i] = j
        counts[w[i]] -= 1
        if not counts[w[i]]:
            del counts[w[i]]
    return ends


def loop_spans(pt: PeriodTable, settings: AnatomySettings) -> list[tuple[int, int]]:
    """(first, last) period index of each loop (the module docstring's conditions)."""
    w = np.asarray(pt.periods.winners, dtype=int)
    n, length = len(w), settings.loop_periods
    if n < length:
        return []
    rewards = np.asarray([np.nan if s.get("reward") is None else float(s["reward"])
                          for s in pt.periods.sels])
    scored = ~np.isnan(rewards)
    reward_sum = np.concatenate(([0.0], np.cumsum(np.where(scored, rewards, 0.0))))
    reward_count = np.concatenate(([0], np.cumsum(scored)))
    stretch = np.ones(n, dtype=bool)  # where a stretch of one winner begins
    stretch[1:] = w[1:] != w[:-1]
    begun = {int(a): np.cumsum(stretch & (w == a)) for a in np.unique(w)}
    ends = np.minimum(_window_ends(w, settings.loop_max_antibodies), segment_ends(pt.periods))
    out, i = [], 0
    while i + length <= n:
        j = int(ends[i])
        if j - i < length:
            i += 1
            continue
        last = np.arange(i + length - 1, j)  # candidate last periods
        ok = np.ones(len(last), dtype=bool)
        distinct = np.zeros(len(last), dtype=int)
        for a in dict.fromkeys(w[i:j].tolist()):
            present = last >= i + int(np.argmax(w[i:j] == a))
            turns = begun[a][last] - begun[a][i] + int(w[i] == a)
            distinct += present
            ok &= ~present | (turns >= settings.loop_min_turns)
        ok &= distinct >= settings.loop_min_antibodies
        total = reward_sum[last + 1] - reward_sum[i]
        ok &= (reward_count[last + 1] - reward_count[i] > 0) & (total > 0.0)
        ok &= pt.route_end[last] >= pt.route_start[i] - settings.loop_progress_tolerance
        if ok.any():
            b = int(last[ok][-1])
            out.append((i, b))
            i = b + 1
        else:
            i += 1
    return out


# ---- what the rows say --------------------------------------------------------------------

def _tally(rows: Sequence[Mapping[str, Any]], key: str) -> list[dict[str, Any]]:
    n = len(rows)
    names = {r[key]: r[key + "_name"] for r in rows}
    return [{"id": k, "name": names[k], "periods": c, "share": round(c / n, ROUND)}
            for k, c in Counter(r[key] for r in rows).most_common()]


def _ids(items: Sequence[Mapping[str, Any]]) -> str:
    return ("/".join(str(c["id"]) for c in items) + " ("
            + "/".join(str(c["name"]) for c in items) + ")")


def from_rows(rows: list[dict[str, Any]], t_end: float, route_end: float) -> dict[str, Any]:
    """What a finding's rows add up to (and the rows)."""
    scored = [r["reward"] for r in rows if r["reward"] is not None]
    known = all(r["refused"] is not None for r in rows)
    start = rows[0]["route_left_m"]
    rooms = Counter(r["room"] for r in rows)
    return {
        "start_period": rows[0]["period"], "end_period": rows[-1]["period"],
        "periods": len(rows), "t_start": rows[0]["t"], "t_end": round(t_end, ROUND),
        "room": rooms.most_common(1)[0][0],
        "x": round(sum(r["x"] for r in rows) / len(rows), ROUND),
        "y": round(sum(r["y"] for r in rows) / len(rows), ROUND),
        "antibodies": _tally(rows, "winner"), "antigens": _tally(rows, "dominant"),
        "changes": sum(a["winner"] != b["winner"] for a, b in pairwise(rows)),
        "ticks": sum(r["ticks"] for r in rows),
        "refused_ticks": sum(r["refused_ticks"] for r in rows) if known else None,
        "scored": len(scored),
        "mean_reward": round(sum(scored) / len(scored), 6) if scored else None,
        "route_left_start_m": start, "route_left_end_m": round(route_end, ROUND),
        "progress_m": round(start - route_end, ROUND), "rows": rows,
    }


def _refused_text(f: Mapping[str, Any]) -> str:
    return ("refused ticks not recorded" if f["refused_ticks"] is None
            else f"{f['refused_ticks']} of {f['ticks']} ticks refused")


def _reward_text(f: Mapping[str, Any]) -> str:
    return ("no reward scored" if f["mean_reward"] is None
            else f"mean reward {f['mean_reward']:+.4f} over {f['scored']} scored periods")


def _span(pt: PeriodTable, a: int, b: int) -> dict[str, Any]:
    return from_rows([pt.row(p) for p in range(a, b + 1)], float(pt.periods.t1[b]),
                     float(pt.route_end[b]))


def wedged(pt: PeriodTable, spans: list[tuple[int, int]]) -> list[dict[str, Any]]:
    out = []
    for a, b in spans:
        f = _span(pt, a, b)
        f["explanation"] = (
            f"{f['periods']} periods from t = {f['t_start']:.1f} s at ({f['x']:.2f}, "
            f"{f['y']:.2f}) m in room {f['room']}: all {f['ticks']} ticks' moves refused "
            f"whatever antibody was tried ({_ids(f['antibodies'])}), under antigens "
            f"{_ids(f['antigens'])}; {_reward_text(f)}")
        out.append({"kind": "wedged", **f})
    return out


def loops(pt: PeriodTable, spans: list[tuple[int, int]], tolerance: float
          ) -> list[dict[str, Any]]:
    out = []
    for a, b in spans:
        f = _span(pt, a, b)
        f["explanation"] = (
            f"{f['periods']} periods from t = {f['t_start']:.1f} s in room {f['room']} "
            f"cycling between {_ids(f['antibodies'])} ({f['changes']} changes), "
            f"{_reward_text(f)}, route_left {f['route_left_start_m']:.2f} -> "
            f"{f['route_left_end_m']:.2f} m (progress {f['progress_m']:+.2f} m, at most "
            f"{tolerance:g} m allowed); {_refused_text(f)}")
        out.append({"kind": "loop", **f})
    return out


def wandering(pt: PeriodTable, rooms: Sequence[Mapping[str, Any]], settings: AnatomySettings,
              marked: Mapping[str, set[int]]) -> tuple[list[dict[str, Any]], float | None]:
    """The wandering rooms (module docstring) and the median they are measured against."""
    entered = [r for r in rooms if r["visits"] > 0]
    if not entered:
        return [], None
    median = float(np.median([r["time_s"] for r in entered]))
    names = [r.name for r in pt.periods.world.rooms]
    start_room = pt.periods.track.room[pt.lo]
    out = []
    for r in entered:
        inside = np.flatnonzero(start_room == names.index(r["room"]))
        if r["time_s"] <= settings.wander_factor * median or not len(inside):
            continue
        f = from_rows([pt.row(int(p)) for p in inside], float(pt.periods.t1[inside[-1]]),
                      float(pt.route_end[inside[-1]]))
        periods = {row["period"] for row in f["rows"]}
        within = {kind: len(periods & got) for kind, got in marked.items()}
        ratio = r["time_s"] / median
        f.update(room=r["room"], time_s=r["time_s"], visits=r["visits"],
                 median_room_time_s=round(median, ROUND), ratio=round(ratio, ROUND),
                 excess_s=round(r["time_s"] - median, ROUND), **{f"{k}_periods": v
                                                                 for k, v in within.items()})
        f["explanation"] = (
            f"room {r['room']}: {r['time_s']:.1f} s in {r['visits']} visit(s), {ratio:.1f} x "
            f"the median room time {median:.1f} s over the {len(entered)} rooms entered; its "
            f"{f['periods']} periods: antibodies {_ids(f['antibodies'][:EXPLAIN_ANTIBODIES])}, "
            f"{_reward_text(f)}, {_refused_text(f)}, route_left {f['route_left_start_m']:.2f}"
            f" -> {f['route_left_end_m']:.2f} m; {within['wedged']} of them in wedged "
            f"windows, {within['loop']} in loops")
        out.append({"kind": "wandering", **f})
    return out, median


def traps(summary: Mapping[str, Any], periods: Periods, place: Mapping[str, Any],
          settings: AnatomySettings) -> dict[str, Any]:
    """The three kinds of finding of one run (JSON-ready); `place` is anatomy.rooms's."""
    pt = period_table(summary, periods, place["doorways"])
    stuck = wedged_spans(pt, settings)
    found_wedged = None if stuck is None else wedged(pt, stuck)
    found_loops = loops(pt, loop_spans(pt, settings), settings.loop_progress_tolerance)
    marked = {kind: {p for f in (found or []) for p in range(f["start_period"],
                                                             f["end_period"] + 1)}
              for kind, found in (("wedged", found_wedged), ("loop", found_loops))}
    rooms_found, median = wandering(pt, place["rooms"], settings, marked)
    return {
        "refused_recorded": pt.flags is not None,
        "note": None if pt.flags is not None else NO_REFUSED,
        "wedged": found_wedged, "loops": found_loops, "wandering": rooms_found,
        "median_room_time_s": None if median is None else round(median, ROUND),
        "rooms_entered": sum(r["visits"] > 0 for r in place["rooms"]),
    }
