"""Where one run's time went (`idiotypic anatomy`), from its summary (`idiotypic run --json`,
a bag's rebuilt summary, or a results record kept with --keep-trajectories).

- rooms: which room polygon of the world each trajectory point lies in (a point on a wall's
  centre line, in a doorway gap, keeps the room before it), the visits, the time per room, and
  when each doorway's to-room was first entered (in the world's order);
- stuck windows: every window of `stuck_periods` arbitration periods in which the robot never
  got farther than `stuck_distance` from where the window began marks its periods stuck;
  overlapping windows merge;
- cycles: patterns of 1 to `cycle_max_period` winners repeated at least `cycle_min_repeats`
  times in a row (6/7/6/7/...), with the displacement and path length over their span;
- rewards per (antibody, dominant antigen) pair;
- traps (experiments/anatomy_traps.py), each with its periods' rows as evidence: wedged
  windows (every tick's move refused), loops (two or three antibodies cycling at a positive
  mean reward without route progress) and wandering rooms (far beyond the median room time);
- a one-line verdict: where the run ended, and the longest stuck window or cycle.

Settings: config/params/anatomy.yaml (params.table ANATOMY). Plain Python and numpy: no ROS.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.anatomy_spans import (
    ROUND,
    Periods,
    Track,
    cycles,
    make_track,
    stuck_windows,
)
from idiotypic_robot.experiments.anatomy_traps import traps
from idiotypic_robot.headless.metrics import check_trajectory
from idiotypic_robot.params import table
from idiotypic_robot.sim.world.model import World

VERDICT_ANTIGENS = 2  # the verdict names a span's most frequent dominant antigens (JSON: all)


@dataclass(frozen=True, slots=True)
class AnatomySettings:
    stuck_distance: float
    stuck_periods: int
    cycle_max_period: int
    cycle_min_repeats: int
    table_rows: int
    wedged_periods: int
    loop_periods: int
    loop_min_antibodies: int
    loop_max_antibodies: int
    loop_min_turns: int
    loop_progress_tolerance: float
    wander_factor: float

    def __post_init__(self) -> None:
        if self.loop_min_antibodies > self.loop_max_antibodies:
            raise InputError(f"loop_min_antibodies {self.loop_min_antibodies} is more than "
                             f"loop_max_antibodies {self.loop_max_antibodies}")

    @classmethod
    def load(cls, **overrides: Any) -> AnatomySettings:
        """config/params/anatomy.yaml with `overrides` (None: the file's value) checked."""
        return cls(**table.ANATOMY.load(**overrides))


@dataclass(frozen=True, slots=True)
class Names:
    """Antibody and antigen names (config/antibodies.yaml, config/antigens.yaml)."""

    antibodies: tuple[str, ...]
    antigens: tuple[str, ...]

    @classmethod
    def from_config(cls) -> Names:
        from idiotypic_robot.core.tables import read_antibodies, read_antigens

        return cls(tuple(read_antibodies().names), tuple(a.name for a in read_antigens()))

    def antibody(self, i: int) -> str:
        return self.antibodies[i] if 0 <= i < len(self.antibodies) else f"antibody {i}"

    def antigen(self, i: int) -> str:
        return self.antigens[i] if 0 <= i < len(self.antigens) else f"antigen {i}"


# ---- checking a summary -------------------------------------------------------------------

def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


SELECTION_KEYS = ("period", "dominant", "winner")


def check_summary(doc: Any, source: str) -> dict[str, Any]:
    """The parts of a run summary the anatomy reads, checked (one-line InputError)."""
    if not isinstance(doc, dict):
        raise InputError(f"{source}: expected a JSON object (a run summary), got "
                         f"{type(doc).__name__}")
    check_trajectory(doc.get("trajectory"), source)
    sels = doc.get("selections")
    if not isinstance(sels, list):
        raise InputError(f"{source}: key 'selections' missing or not a list")
    for i, s in enumerate(sels):
        if not isinstance(s, dict):
            raise InputError(f"{source}: key 'selections[{i}]' must be an object, got {s!r}")
        for key in SELECTION_KEYS:
            if not isinstance(s.get(key), int) or isinstance(s.get(key), bool):
                raise InputError(f"{source}: key 'selections[{i}].{key}' missing or not an "
                                 f"integer: {s.get(key)!r}")
        if not _number(s.get("t")):
            raise InputError(f"{source}: key 'selections[{i}].t' missing or not a number")
        if s.get("reward") is not None and not _number(s["reward"]):
            raise InputError(f"{source}: key 'selections[{i}].reward' must be a number or null")
    if sels and not doc["trajectory"]:
        raise InputError(f"{source}: key 'trajectory' is empty (the run kept no trajectory), "
                         "so there is nothing to place its periods on")
    if not _number(doc.get("t")):
        raise InputError(f"{source}: key 't' missing or not a number: {doc.get('t')!r}")
    if not isinstance(doc.get("finished"), bool):
        raise InputError(f"{source}: key 'finished' missing or not true/false")
    return doc


# ---- the pieces ---------------------------------------------------------------------------

def rooms(track: Track, world: World) -> dict[str, Any]:
    """Visits, time per room (in the world's room order) and doorway entry times."""
    names = [r.name for r in world.rooms]
    change = np.flatnonzero(np.diff(track.room)) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [len(track.t) - 1]))
    visits = [{"room": names[int(track.room[a])], "t_in": round(float(track.t[a]), ROUND),
               "t_out": round(float(track.t[b]), ROUND)} for a, b in zip(starts, ends, strict=True)]
    order = list(world.room_order) + [n for n in names if n not in world.room_order]
    per_room = []
    for name in order:
        mine = [v for v in visits if v["room"] == name]
        per_room.append({
            "room": name, "time_s": round(sum(v["t_out"] - v["t_in"] for v in mine), ROUND),
            "visits": len(mine), "first_in": mine[0]["t_in"] if mine else None,
            "last_out": mine[-1]["t_out"] if mine else None})
    doorways: list[dict[str, Any]] = []
    since: float | None = 0.0
    for i, door in enumerate(world.doorways):
        at = None
        if since is not None:
            hits = np.flatnonzero((track.room == names.index(door.to_room)) & (track.t >= since))
            at = float(track.t[hits[0]]) if len(hits) else None
        doorways.append({"doorway": i + 1, "from": door.from_room, "to": door.to_room,
                         "entered_at": None if at is None else round(at, ROUND)})
        since = at
    return {"rooms": per_room, "visits": visits, "doorways": doorways}


def reward_stats(selections: Sequence[Mapping[str, Any]], names: Names) -> list[dict[str, Any]]:
    """Per (antibody, dominant antigen): selections, scored, mean/min/max, fraction > 0."""
    groups: dict[tuple[int, int], list[Any]] = {}
    for s in selections:
        groups.setdefault((int(s["winner"]), int(s["dominant"])), []).append(s.get("reward"))
    out = []
    for (ab, ag), rewards in sorted(groups.items(), key=lambda kv: (-len(kv[1]), kv[0])):
        scored = [r for r in rewards if r is not None]
        out.append({
            "antibody": ab, "antibody_name": names.antibody(ab), "antigen": ag,
            "antigen_name": names.antigen(ag), "count": len(rewards), "scored": len(scored),
            "mean": round(sum(scored) / len(scored), 6) if scored else None,
            "min": min(scored) if scored else None, "max": max(scored) if scored else None,
            "positive": round(sum(r > 0 for r in scored) / len(scored), ROUND) if scored
            else None})
    return out


# ---- the whole run ------------------------------------------------------------------------

def _ids(items: Sequence[Mapping[str, Any]], k: int) -> str:
    top = items[:k]
    return "/".join(str(c["id"]) for c in top) + " (" + "/".join(c["name"] for c in top) + ")"


def _overlap(c: Mapping[str, Any], span: Mapping[str, Any]) -> int:
    return max(0, min(c["end_period"], span["end_period"])
               - max(c["start_period"], span["start_period"]) + 1)


def main_pattern(span: Mapping[str, Any], found: Sequence[Mapping[str, Any]]
                 ) -> tuple[Mapping[str, Any], int] | None:
    """The cycle pattern covering most periods of `span` (its cycles may be interrupted), and
    how many; None if no pattern covers half of the span."""
    covered: Counter = Counter()
    first: dict[tuple[int, ...], Mapping[str, Any]] = {}
    for c in found:
        key = tuple(c["pattern"])
        covered[key] += _overlap(c, span)
        first.setdefault(key, c)
    if not covered:
        return None
    key, n = covered.most_common(1)[0]
    return (first[key], n) if 2 * n >= span["periods"] else None


def describe_span(span: Mapping[str, Any], found: Sequence[Mapping[str, Any]]) -> str:
    """'584 periods in room A from t = 616 s alternating 6/7 (...) in 80% of them under
    antigens 1/2 (...) with 0.24 m displacement'."""
    text = f"{span['periods']} periods in room {span['room']} from t = {span['t_start']:.0f} s"
    main = main_pattern(span, found)
    if main is not None:
        cycle, n = main
        verb = "repeating" if cycle["length"] == 1 else "alternating"
        text += (f" {verb} {'/'.join(str(k) for k in cycle['pattern'])} "
                 f"({'/'.join(cycle['names'])}) in {100 * n / span['periods']:.0f}% of them")
    else:
        text += f" with antibodies {_ids(span['antibodies'], VERDICT_ANTIGENS)}"
    text += f" under antigens {_ids(span['antigens'], VERDICT_ANTIGENS)}"
    return text + f" with {span['displacement_m']:.2f} m displacement"


def verdict(summary: Mapping[str, Any], world: World, end: Mapping[str, Any],
            stuck: Sequence[Mapping[str, Any]], found: Sequence[Mapping[str, Any]],
            total: int) -> tuple[str, str]:
    """One line saying how the run ended and why, and a short key grouping like verdicts.

    Why: the longest stuck window, or the longest cycle going nowhere if that is longer (a
    robot that keeps moving without getting anywhere), with what it did there."""
    nowhere = [c for c in found if c["goes_nowhere"]]
    longest_stuck = max(stuck, key=lambda s: s["periods"], default=None)
    longest_cycle = max(nowhere, key=lambda c: c["periods"], default=None)
    why, kind = "", ""
    if longest_stuck is not None and (longest_cycle is None
                                      or longest_stuck["periods"] >= longest_cycle["periods"]):
        n = sum(s["periods"] for s in stuck)
        why = (f"{n} of {total} periods stuck in {len(stuck)} window(s), the longest "
               + describe_span(longest_stuck, found))
        main = main_pattern(longest_stuck, found)
        kind = "stuck" + (" " + "/".join(map(str, main[0]["pattern"])) if main else "")
    elif longest_cycle is not None:
        n = sum(c["periods"] for c in nowhere)
        why = (f"{n} of {total} periods in {len(nowhere)} cycle(s) going nowhere, the longest "
               + describe_span(longest_cycle, found))
        kind = "cycle " + "/".join(map(str, longest_cycle["pattern"]))
    passed = summary.get("doorways_passed")
    doors = f"{passed} of {len(world.doorways)} doorways passed" if isinstance(passed, int) \
        else f"{len(world.doorways)} doorways"
    if summary["finished"]:
        line = f"finished at t = {summary['t']:.1f} s in room {end['room']} ({doors})"
        return (line + (f"; lost most time: {why}" if why else "")), "finished"
    where = (f"ended in room {end['room']} ({end['room_time_s']:.0f} s of the run there) at "
             f"({end['x']:.2f}, {end['y']:.2f}) m, yaw {end['yaw_deg']:.0f} deg, "
             f"t = {summary['t']:.1f} s ({doors})")
    line = f"did not finish: {why}; {where}" if why else \
        f"did not finish: no stuck window or cycle found; {where}"
    return line, f"not finished in room {end['room']}" + (f": {kind}" if kind else "")


def analyse_run(summary: Mapping[str, Any], world: World, settings: AnatomySettings,
                names: Names) -> dict[str, Any]:
    """The anatomy of one run (a JSON-ready dict); `summary` as check_summary accepts."""
    track = make_track(summary, world)
    periods = Periods(summary, track, world, names)
    place = rooms(track, world)
    stuck = stuck_windows(periods, settings)
    found = cycles(periods, settings)
    traj = summary["trajectory"]
    last = traj[-1] if traj else [0.0, world.start.x, world.start.y,
                                  math.radians(world.start.yaw_deg), -1]
    end = {"room": world.rooms[int(track.room[-1])].name, "x": round(float(last[1]), ROUND),
           "y": round(float(last[2]), ROUND), "yaw_deg": round(math.degrees(last[3]), 1)}
    end["room_time_s"] = next(r["time_s"] for r in place["rooms"] if r["room"] == end["room"])
    total = len(periods.sels)
    line, key = verdict(summary, world, end, stuck, found, total)
    return {
        "world": world.name, "world_file": world.source, "finished": bool(summary["finished"]),
        "t": float(summary["t"]), "periods": total,
        "doorways_passed": summary.get("doorways_passed"), "end": end,
        "settings": asdict(settings), **place,
        "stuck": stuck, "stuck_periods": sum(s["periods"] for s in stuck),
        "cycles": sorted(found, key=lambda c: -c["periods"]),
        "rewards": reward_stats(periods.sels, names),
        "traps": traps(summary, periods, place, settings), "verdict": line, "verdict_key": key,
    }
