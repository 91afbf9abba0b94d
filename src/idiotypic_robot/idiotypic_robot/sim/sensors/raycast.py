"""Fast vectorised ray casting for the simulator's sensors, and the ray kernel sets it runs in.

The laser, sonars and camera occlusion all cast rays against one `RayGeometry`: a flat array
of polygon edges (with outward normals) and an array of circles. A scan is a handful of numpy
operations over (rays x edges) after culling the edges that cannot be hit first, which is
far cheaper than one physics-engine query per ray (see benchmarks/bench_sim.py).

`scan` and `cast_rays` (and the camera's pixel counting) run in one of three kernel sets with
bit-identical results: "c" (sim/sensors/ray_kernels.c through sim/sensors/ray_native.py:
compiled once per content, then loaded in a few milliseconds), "numba"
(sim/sensors/ray_kernels.py: loading costs a process about a second) and "numpy" (the
reference, sim/sensors/ray_reference.py). `use_ray_kernels` picks one (default:
config/kernels.yaml `kernels`, or $IDIOTYPIC_RAY_KERNELS); a set that cannot be loaded falls
back to the next in RAY_KERNELS (a one-line note when it was asked for by name).
sim/sensors/kernel_loading.py decides for a simulation about to run. The plane geometry
(polygons, point tests) is sim/geometry.py.
"""

from __future__ import annotations

import importlib
import math
import os
import sys
from collections.abc import Sequence
from types import ModuleType

import numpy as np

from idiotypic_robot.errors import InputError
from idiotypic_robot.sim.geometry import Point, polygon_area

RAY_KERNELS = ("c", "numba", "numpy")  # each falls back to the next when it cannot be loaded
KERNELS_ENV = "IDIOTYPIC_RAY_KERNELS"
_MODULES = {"c": "ray_native", "numba": "ray_kernels", "numpy": "ray_reference"}
_selected: list = []  # [module whose scan/cast_rays/pixel_columns run, its name]
TABLES_KEPT = 8  # beam tables (one per (step, count)) a RayGeometry keeps


def use_ray_kernels(name: str | None = None) -> str:
    """Select the ray kernels (one of RAY_KERNELS; None = $IDIOTYPIC_RAY_KERNELS, else
    config/kernels.yaml `kernels`). Returns the set in use: a set that cannot be loaded falls
    back to the next in RAY_KERNELS, with a one-line note when it was named (argument or
    environment), silently when it was only the configured default."""
    named = name is not None
    if name is None:
        name = os.environ.get(KERNELS_ENV) or None
        named = name is not None
        if name is None:
            from idiotypic_robot.sim.sensors.kernel_loading import settings

            name = settings()["kernels"]
    if name not in RAY_KERNELS:
        raise InputError(f"{KERNELS_ENV}: {name!r} is not one of {', '.join(RAY_KERNELS)}")
    chain = RAY_KERNELS[RAY_KERNELS.index(name):]
    for i, candidate in enumerate(chain):
        try:
            module = load_kernels(candidate)
        except ImportError as exc:
            if named:
                print(f"note: {candidate} unavailable ({exc}); ray casting uses {chain[i + 1]}",
                      file=sys.stderr)
            continue
        _selected[:] = [module, candidate]
        return candidate
    raise AssertionError("the numpy reference always loads")  # pragma: no cover


def load_kernels(name: str) -> ModuleType:
    """The module of kernel set `name`, loaded (ImportError when it cannot be)."""
    module = importlib.import_module(f"idiotypic_robot.sim.sensors.{_MODULES[name]}")
    if name == "c":
        module.load()
    return module


def selected() -> str | None:
    """The name of the selected kernel set (None: none selected yet)."""
    return _selected[1] if _selected else None


def kernels() -> ModuleType:
    """The selected kernel module (selecting the default set first if none is)."""
    if not _selected:
        use_ray_kernels()
    return _selected[0]


def _ccw(poly: Sequence[Point]) -> tuple[Point, ...]:
    return tuple(poly) if polygon_area(poly) > 0 else tuple(reversed(poly))


class RayGeometry:
    """Static obstacles as arrays of edges and circles, for batched ray casting.

    Polygons must be convex and closed; their edges get outward normals so a scan from a point
    outside every polygon can drop the edges that face away from it (they are never the first hit).
    """

    def __init__(self) -> None:
        self._edges: list[tuple[float, float, float, float]] = []
        self._circles: list[tuple[float, float, float]] = []
        self._tables: dict[tuple[float, int], tuple[np.ndarray, np.ndarray]] = {}  # beam_table
        self._rebuild()

    def add_polygon(self, poly: Sequence[Point]) -> None:
        poly = _ccw(poly)
        n = len(poly)
        for i in range(n):
            x1, y1 = poly[i]
            x2, y2 = poly[(i + 1) % n]
            self._edges.append((x1, y1, x2, y2))
        self._rebuild()

    def add_circle(self, center: Point, radius: float) -> None:
        self._circles.append((center[0], center[1], radius))
        self._rebuild()

    @property
    def edges(self) -> np.ndarray:
        return self.e

    @property
    def circles(self) -> np.ndarray:
        return self.c

    def _rebuild(self) -> None:
        e = np.array(self._edges, dtype=float).reshape(-1, 4)
        self.e = e
        self.ex = e[:, 2] - e[:, 0]
        self.ey = e[:, 3] - e[:, 1]
        # Outward normal of a counter-clockwise polygon edge (dx, dy) is (dy, -dx).
        self.nx = self.ey
        self.ny = -self.ex
        self.length = np.hypot(self.ex, self.ey)
        c = np.array(self._circles, dtype=float).reshape(-1, 3)
        self.c = c
        self.native: object | None = None  # the C kernels' view of these arrays (ray_native)

    # ---- casting ----------------------------------------------------------------------
    def cast_fan(self, ox: float, oy: float, angles: np.ndarray, max_range: float,
                 forward: float | None = None) -> np.ndarray:
        """Distance along each ray from one origin to the first hit; inf beyond max_range.

        `forward` (a heading) says every ray lies within +-90 deg of it, so edges wholly behind
        the origin are skipped. Assumes the origin lies outside every polygon.
        """
        e = self.e
        x1, y1 = e[:, 0] - ox, e[:, 1] - oy
        x2, y2 = e[:, 2] - ox, e[:, 3] - oy
        # Front-facing: the origin is on the outer side of the edge.
        keep = (x1 * self.nx + y1 * self.ny) < 0.0
        # Within range: the closest point of the edge is nearer than max_range.
        ex, ey = self.ex, self.ey
        den = ex * ex + ey * ey
        t = np.clip(-(x1 * ex + y1 * ey) / den, 0.0, 1.0)
        keep &= (x1 + t * ex) ** 2 + (y1 + t * ey) ** 2 < max_range * max_range
        if forward is not None:
            fx, fy = math.cos(forward), math.sin(forward)
            keep &= (x1 * fx + y1 * fy >= 0.0) | (x2 * fx + y2 * fy >= 0.0)
        ca = np.cos(angles)
        sa = np.sin(angles)
        best = np.full(angles.shape, np.inf)
        if keep.any():
            qx, qy = x1[keep], y1[keep]
            sx, sy = ex[keep], ey[keep]
            c = ca[:, None]
            s = sa[:, None]
            denom = c * sy - s * sx  # cross(d, e); < 0 for front-facing hits
            with np.errstate(divide="ignore", invalid="ignore"):
                inv = 1.0 / denom
                tt = (qx * sy - qy * sx) * inv
                ss = (qx * s - qy * c) * inv
            ok = (ss >= 0.0) & (ss <= 1.0) & (tt > 0.0)
            best = np.where(ok, tt, np.inf).min(axis=1)
        if len(self.c):
            best = np.minimum(best, self._cast_circles(ox, oy, ca, sa, max_range))
        best[best > max_range] = np.inf
        return best

    def scan(self, ox: float, oy: float, start: float, step: float, count: int,
             max_range: float) -> np.ndarray:
        """A laser scan: `count` beams at angles start + i*step (world frame, span <= 180 deg).

        Each front-facing edge in range is drawn into the beams its angular extent covers, so
        the work is proportional to the beams each edge actually spans, not rays x edges.
        Matches `cast_fan` (tested); assumes the origin lies outside every polygon.
        """
        return kernels().scan(self, ox, oy, start, step, count, max_range)

    def beam_table(self, step: float, count: int) -> tuple[np.ndarray, np.ndarray]:
        """cos and sin of i*step, i < count (the scans of the laser and the camera alternate
        between two tables: the last TABLES_KEPT are kept)."""
        key = (step, count)
        table = self._tables.get(key)
        if table is None:
            rel = step * np.arange(count)
            if len(self._tables) >= TABLES_KEPT:
                self._tables.pop(next(iter(self._tables)))
            table = self._tables[key] = (np.cos(rel), np.sin(rel))
        return table

    def _cast_circles(self, ox: float, oy: float, ca: np.ndarray, sa: np.ndarray,
                      max_range: float) -> np.ndarray:
        cx = self.c[:, 0] - ox
        cy = self.c[:, 1] - oy
        r = self.c[:, 2]
        near = np.hypot(cx, cy) - r < max_range
        if not near.any():
            return np.full(ca.shape, np.inf)
        cx, cy, r = cx[near], cy[near], r[near]
        b = ca[:, None] * cx + sa[:, None] * cy
        disc = b * b - (cx * cx + cy * cy - r * r)
        with np.errstate(invalid="ignore"):
            root = np.sqrt(disc)
        t = b - root
        t = np.where(t > 0.0, t, b + root)  # origin inside a circle: the exit point
        ok = (disc >= 0.0) & (t > 0.0)
        return np.where(ok, t, np.inf).min(axis=1)

    def cast_rays(self, ox: np.ndarray, oy: np.ndarray, angles: np.ndarray,
                  max_range: float | np.ndarray, cull: bool = True) -> np.ndarray:
        """Like cast_fan but each ray has its own origin (and may have its own max_range).

        With `cull`, edges outside the rays' bounding box and edges facing away from every
        origin are skipped (exact when each origin lies outside every polygon; an origin inside
        one reads 0 m either way).
        """
        return kernels().cast_rays(self, ox, oy, angles, max_range, cull)

    def blocked(self, ox: float, oy: float, tx: np.ndarray, ty: np.ndarray,
                margin: float = 1e-6) -> np.ndarray:
        """For each target point, whether the straight line from the origin hits anything first."""
        dx = tx - ox
        dy = ty - oy
        dist = np.hypot(dx, dy)
        ang = np.arctan2(dy, dx)
        hit = self.cast_rays(np.full(tx.shape, ox), np.full(ty.shape, oy), ang,
                             float(dist.max()) + 1e-3)
        return hit < dist - margin
