"""The spans of a run the anatomy reports (experiments/anatomy.py): the track, the periods,
stuck windows and repeated antibody cycles (the traps: experiments/anatomy_traps.py). Plain
Python and numpy: no ROS."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from idiotypic_robot.core.antigens import STALL_ANTIGENS
from idiotypic_robot.headless.metrics import TRAJECTORY_WIDTHS
from idiotypic_robot.sim import geometry as geo
from idiotypic_robot.sim.world.model import World

if TYPE_CHECKING:
    from idiotypic_robot.experiments.anatomy import AnatomySettings, Names

ROUND = 3  # decimals of the metres and seconds reported


@dataclass
class Track:
    """The trajectory as arrays, starting at the world's start pose at t = 0."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    room: np.ndarray  # index into world.rooms of each point

    def at(self, t: float) -> tuple[float, float]:
        return float(np.interp(t, self.t, self.x)), float(np.interp(t, self.t, self.y))

    def span(self, t0: float, t1: float) -> slice:
        return slice(int(np.searchsorted(self.t, t0, "left")),
                     int(np.searchsorted(self.t, t1, "right")))


def make_track(summary: Mapping[str, Any], world: World) -> Track:
    traj = summary["trajectory"]
    rows = np.asarray(traj, dtype=float).reshape(-1, len(traj[0]) if traj else
                                                 TRAJECTORY_WIDTHS[0])
    start = world.start
    t = np.concatenate(([0.0], rows[:, 0]))
    x = np.concatenate(([start.x], rows[:, 1]))
    y = np.concatenate(([start.y], rows[:, 2]))
    room = np.full(len(t), -1)
    for i, r in enumerate(world.rooms):
        room[(room < 0) & geo.points_in_polygon(x, y, r.polygon)] = i
    last = max(int(room[0]), 0)
    for i in range(len(room)):  # a point in no room (doorway gap, wall line) keeps the last one
        if room[i] < 0:
            room[i] = last
        last = room[i]
    return Track(t, x, y, room)


def _counts(values: Sequence[int], name: Any) -> list[dict[str, Any]]:
    n = len(values)
    return [{"id": k, "name": name(k), "periods": c, "share": round(c / n, ROUND)}
            for k, c in Counter(values).most_common()]


def _room_of(track: Track, world: World, sl: slice) -> str:
    rooms_in = track.room[sl]
    if not len(rooms_in):
        return world.rooms[int(track.room[-1])].name
    return world.rooms[int(np.bincount(rooms_in).argmax())].name


class Periods:
    """The selections with their start and end times and the track they span."""

    def __init__(self, summary: Mapping[str, Any], track: Track, world: World,
                 names: Names) -> None:
        self.sels = list(summary["selections"])
        self.track, self.world, self.names = track, world, names
        ts = [float(s["t"]) for s in self.sels]
        end = float(summary["t"])
        self.t0 = np.asarray(ts)
        self.t1 = np.asarray([*ts[1:], end] if ts else [])
        self.t1 = np.maximum(self.t1, self.t0)
        self.winners = [int(s["winner"]) for s in self.sels]
        self.dominant = [int(s["dominant"]) for s in self.sels]

    def describe(self, a: int, b: int) -> dict[str, Any]:
        """Periods a..b (inclusive): times, place, displacement, antigens, antibodies, rewards."""
        t0, t1 = float(self.t0[a]), float(self.t1[b])
        sl = self.track.span(t0, t1)
        x0, y0 = self.track.at(t0)
        x1, y1 = self.track.at(t1)
        xs, ys = self.track.x[sl], self.track.y[sl]
        extent = float(np.hypot(xs - x0, ys - y0).max()) if len(xs) else 0.0
        path = float(np.hypot(np.diff(xs), np.diff(ys)).sum()) if len(xs) > 1 else 0.0
        rewards = [s["reward"] for s in self.sels[a:b + 1] if s.get("reward") is not None]
        return {
            "start_period": int(self.sels[a]["period"]), "end_period": int(self.sels[b]["period"]),
            "periods": b - a + 1, "t_start": round(t0, ROUND), "t_end": round(t1, ROUND),
            "duration_s": round(t1 - t0, ROUND),
            "x": round(float(xs.mean()) if len(xs) else x0, ROUND),
            "y": round(float(ys.mean()) if len(ys) else y0, ROUND),
            "room": _room_of(self.track, self.world, sl),
            "displacement_m": round(math.hypot(x1 - x0, y1 - y0), ROUND),
            "extent_m": round(extent, ROUND), "path_m": round(path, ROUND),
            "stall_periods": sum(d in STALL_ANTIGENS for d in self.dominant[a:b + 1]),
            "antigens": _counts(self.dominant[a:b + 1], self.names.antigen),
            "antibodies": _counts(self.winners[a:b + 1], self.names.antibody),
            "pairs": [{"antibody": ab, "antigen": ag, "periods": c} for (ab, ag), c in
                      Counter(zip(self.winners[a:b + 1], self.dominant[a:b + 1],
                                  strict=True)).most_common()],
            "mean_reward": round(sum(rewards) / len(rewards), 6) if rewards else None,
        }


def stuck_windows(p: Periods, settings: AnatomySettings) -> list[dict[str, Any]]:
    n, w = len(p.sels), settings.stuck_periods
    stuck = np.zeros(n, dtype=bool)
    tr = p.track
    for k in range(n - w + 1):
        sl = tr.span(float(p.t0[k]), float(p.t1[k + w - 1]))
        x0, y0 = tr.at(float(p.t0[k]))
        far = np.hypot(tr.x[sl] - x0, tr.y[sl] - y0)
        if len(far) and far.max() < settings.stuck_distance:
            stuck[k:k + w] = True
    out = []
    for a, b in true_runs(stuck):
        out.append(p.describe(a, b))
    return out


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True."""
    edges = np.diff(np.concatenate(([0], mask.astype(int), [0])))
    return [(int(a), int(b)) for a, b in
            zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True)]


def _primitive(pattern: Sequence[int]) -> bool:
    """Not itself a shorter pattern repeated (6,6 is 6 twice; 6,7,6,7 is 6,7)."""
    n = len(pattern)
    return not any(n % q == 0 and list(pattern) == list(pattern[:q]) * (n // q)
                   for q in range(1, n))


def canonical(pattern: Sequence[int]) -> tuple[int, ...]:
    """The rotation that sorts first: 7,6 and 6,7 are one cycle."""
    return min(tuple(pattern[i:]) + tuple(pattern[:i]) for i in range(len(pattern)))


def cycles(p: Periods, settings: AnatomySettings) -> list[dict[str, Any]]:
    """Maximal spans where a short pattern of winners repeats, scanned from the left."""
    w, n, out, i = p.winners, len(p.winners), [], 0
    while i < n:
        best = None  # (periods covered, period)
        for q in range(1, settings.cycle_max_period + 1):
            if i + q > n or not _primitive(w[i:i + q]):
                continue
            j = i + q
            while j < n and w[j] == w[j - q]:
                j += 1
            reps = (j - i) // q
            if reps >= settings.cycle_min_repeats and (best is None or reps * q > best[0]):
                best = (reps * q, q)
        if best is None:
            i += 1
            continue
        covered, q = best
        pattern = w[i:i + q]
        span = p.describe(i, i + covered - 1)
        # Going nowhere: less net displacement than a stuck window allows over as many periods.
        nowhere = span["displacement_m"] < (settings.stuck_distance * covered
                                            / settings.stuck_periods)
        out.append({"pattern": list(canonical(pattern)), "first": pattern, "length": q,
                    "repeats": covered // q,
                    "names": [p.names.antibody(k) for k in canonical(pattern)],
                    "goes_nowhere": bool(nowhere), **span})
        i += covered
    return out
