"""Stage 2.0.1's occupancy raster: what its collision test and its range sensors see.

Stage 2.0.1 tests no areas. It renders every model's polygons as outlines into one matrix of
square cells `resolution` m wide (model.c stg_model_map -> matrix.c stg_matrix_polygons ->
stg_matrix_lines), traces each edge of a moving body through that matrix to find a collision
(model.c stg_model_test_collision, raytrace.c itl_first_matching) and traces its laser and
sonar rays through it too, a range ending where the ray enters the first marked cell. Cell
(i, j) spans [i res, (i + 1) res) x [j res, (j + 1) res).

Here: walls, boxes, the goal board and each blocking line (when its doorway closes) are
rendered as Stage renders a polygon's edges; a cylinder, which Stage cannot hold, as the cells
its circle passes through. The walks are the C functions of sim/contacts/raster_kernels.c (see
there), loaded by sim/contacts/raster_native.py; sim/contacts/raster_reference.py holds the same
walks in Python (the tests compare them; a machine without a C compiler runs them, slowly).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

import numpy as np

from idiotypic_robot.sim.contacts import raster_reference as ref
from idiotypic_robot.sim.geometry import Point
from idiotypic_robot.sim.world.model import World, add_obstacles

MARGIN_CELLS = 2  # free cells kept around the world's walls
DIST_MAX = 255  # the distance field's cap, cells (raster_kernels.c)
SHARED_WORLDS = 2  # worlds whose rasters shared_raster keeps (a calibration trial has one)


class Raster:
    """A grid of cells `res` wide covering `bounds` (xmin, ymin, xmax, ymax) plus a margin."""

    def __init__(self, bounds: tuple[float, float, float, float], res: float) -> None:
        if not res > 0.0:
            raise ValueError("raster resolution must be > 0")
        x0, y0, x1, y1 = bounds
        self.res = float(res)
        self.i0 = math.floor(x0 / res) - MARGIN_CELLS
        self.j0 = math.floor(y0 / res) - MARGIN_CELLS
        self.nx = math.floor(x1 / res) + MARGIN_CELLS + 1 - self.i0
        self.ny = math.floor(y1 / res) + MARGIN_CELLS + 1 - self.j0
        self.occ = np.zeros((self.ny, self.nx), dtype=np.uint8)
        self.dist = np.zeros((self.ny, self.nx), dtype=np.uint8)  # capped at DIST_MAX
        self._native = _native()
        self._handle = self._native.grid(self) if self._native is not None else None
        self._dirty = True

    def copy(self) -> Raster:
        """A raster of its own with the same cells."""
        r = Raster.__new__(Raster)
        r.res, r.i0, r.j0, r.nx, r.ny = self.res, self.i0, self.j0, self.nx, self.ny
        r.occ, r.dist = self.occ.copy(), self.dist.copy()
        r._native, r._dirty = self._native, self._dirty
        r._handle = r._native.grid(r) if self._handle is not None else None
        return r

    # ---- rendering ----------------------------------------------------------------------
    def add_polygon(self, poly: Sequence[Point]) -> None:
        """Render a closed polygon's edges as Stage does (stg_matrix_polygons)."""
        n = len(poly)
        for k in range(n):
            (x1, y1), (x2, y2) = poly[k], poly[(k + 1) % n]
            if self._handle is not None:
                self._native.render_line(self._handle, x1, y1, x2, y2)
            else:
                ref.render_line(self, x1, y1, x2, y2)
        self._dirty = True

    def add_circle(self, center: Point, radius: float) -> None:
        """Mark every cell the circle's outline passes through (its nearest point no farther
        than the radius from the centre, its farthest no nearer)."""
        cx, cy = center
        r, res = float(radius), self.res
        i_lo, i_hi = math.floor((cx - r) / res), math.floor((cx + r) / res)
        j_lo, j_hi = math.floor((cy - r) / res), math.floor((cy + r) / res)
        ii, jj = np.meshgrid(np.arange(i_lo, i_hi + 1), np.arange(j_lo, j_hi + 1))
        xmin, ymin = ii * res, jj * res
        near = np.hypot(np.clip(cx, xmin, xmin + res) - cx, np.clip(cy, ymin, ymin + res) - cy)
        far = np.hypot(np.maximum(abs(xmin - cx), abs(xmin + res - cx)),
                       np.maximum(abs(ymin - cy), abs(ymin + res - cy)))
        hit = (near <= r) & (far >= r)
        ci, cj = ii[hit] - self.i0, jj[hit] - self.j0
        keep = (ci >= 0) & (cj >= 0) & (ci < self.nx) & (cj < self.ny)
        self.occ[cj[keep], ci[keep]] = 1
        self._dirty = True

    def _ready(self) -> None:
        if self._dirty:
            if self._handle is not None:
                self._native.distance(self._handle)
            else:
                ref.distance(self)
            self._dirty = False

    # ---- walks --------------------------------------------------------------------------
    def scan(self, ox: float, oy: float, start: float, step: float, count: int,
             max_range: float) -> np.ndarray:
        """A laser scan: `count` rays at bearings start + t step; inf where nothing is hit."""
        self._ready()
        if self._handle is not None:
            return self._native.scan(self._handle, ox, oy, start, step, count, max_range)
        return ref.scan(self, ox, oy, start, step, count, max_range)

    def cast_fan(self, ox: float, oy: float, angles: np.ndarray, max_range: float,
                 forward: float | None = None) -> np.ndarray:
        """Rays from one origin (RayGeometry.cast_fan's arguments; `forward` unused)."""
        return self.cast_rays(np.full(angles.shape, ox), np.full(angles.shape, oy), angles,
                              max_range)

    def cast_rays(self, ox: np.ndarray, oy: np.ndarray, angles: np.ndarray,
                  max_range: float | np.ndarray, cull: bool = True) -> np.ndarray:
        """Rays with origins of their own (RayGeometry.cast_rays' arguments; `cull` unused)."""
        self._ready()
        if self._handle is not None:
            return self._native.ranges(self._handle, ox, oy, angles, max_range)
        ox, oy = np.broadcast_arrays(np.asarray(ox, float), np.asarray(oy, float))
        angles = np.asarray(angles, dtype=float)
        lim = np.broadcast_to(np.asarray(max_range, dtype=float), angles.shape)
        return np.array([ref.ray_cells(self, x, y, math.cos(a), math.sin(a), m) for x, y, a, m in
                         zip(ox.ravel(), oy.ravel(), angles.ravel(), lim.ravel(), strict=True)]
                        ).reshape(angles.shape)

    def body_hits(self, foot: Sequence[Point], x: float, y: float, a: float) -> bool:
        """Whether any edge of the body `foot` (body frame) at (x, y, a) walks through a marked
        cell (stg_model_test_collision)."""
        self._ready()
        if self._handle is not None:
            return self._native.body_hits(self._handle, foot, x, y, a)
        return ref.body_hits(self, foot, x, y, a)

    def update(self, foot: Sequence[Point], pose: tuple[float, float, float], v: float,
               w: float, dt: float, max_creep: int) -> tuple[tuple[float, float, float], bool]:
        """One Stage position update (stg_model_update_pose): the new pose, and whether the
        move was refused (stall)."""
        state = np.array([*pose, v, w, dt, max_creep, 0.0])
        self.step(self.body(foot), state)
        return (float(state[0]), float(state[1]), float(state[2])), bool(state[7])

    def body(self, foot: Sequence[Point]) -> Any:
        """A handle of the outline `foot` for step()."""
        return self._native.body(foot) if self._handle is not None else tuple(foot)

    def step(self, body: Any, state: np.ndarray) -> None:
        """update() on a state array x, y, a, v, w, dt, max_creep, refused (float64, changed
        in place): what the contacts call every tick."""
        self._ready()
        if self._handle is not None:
            self._native.step(self._handle, body, state.ctypes.data)
            return
        pose, refused = ref.update(self, body, (state[0], state[1], state[2]), state[3],
                                   state[4], state[5], int(state[6]))
        state[0:3] = pose
        state[7] = float(refused)

    def cells(self) -> set[tuple[int, int]]:
        """The marked cells as plane indices (i, j)."""
        js, is_ = np.nonzero(self.occ)
        return {(int(i) + self.i0, int(j) + self.j0) for i, j in zip(is_, js, strict=True)}


def world_raster(world: World, closed: int = 0) -> Raster:
    """The raster of `world` at its resolution, with the first `closed` doorways blocked. A
    new Raster each call (callers may render into it); see shared_raster for the kept ones."""
    r = Raster(world.bounds, world.resolution)
    add_obstacles(r, world, closed)
    return r


_SHARED: OrderedDict[int, tuple[World, dict[int, Raster]]] = OrderedDict()


def shared_raster(world: World, closed: int = 0) -> Raster:
    """world_raster(world, closed), made once per process for the last SHARED_WORLDS worlds
    and shared by every simulation of them: never render into it. A run that passes a doorway
    moves on to the next one (each distance field is computed once, not once per run)."""
    key = id(world)
    found = _SHARED.get(key)
    if found is None or found[0] is not world:
        found = _SHARED[key] = (world, {})
        while len(_SHARED) > SHARED_WORLDS:
            _SHARED.popitem(last=False)
    _SHARED.move_to_end(key)
    rasters = found[1]
    r = rasters.get(closed)
    if r is None:
        r = rasters[closed] = world_raster(world, closed)
        r._ready()
    return r


def _native() -> Any:  # raster_native.Native, or None without a compiler
    from idiotypic_robot.sim.contacts import raster_native

    return raster_native.available()
