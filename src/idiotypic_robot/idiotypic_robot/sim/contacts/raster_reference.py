"""The walks of sim/contacts/raster_kernels.c in plain Python, step for step (no jumps across free
squares: every cell on the way is tested). The tests compare the C walks with these; without a
C compiler sim/contacts/raster.py runs them (slowly). See raster_kernels.c for what Stage does."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from idiotypic_robot.sim.contacts.raster import Raster

PRECISION = 100000.0  # Stage's stage.h: coordinates are compared after rounding to 1e-5 m
LEAVE_NUDGE = 0.00001  # m past a cell's left or lower edge where a walk lands (raytrace.c)
AXIS_NUDGE = 0.001  # m, the same for a horizontal or vertical line (matrix.c)


def _q(v: float) -> int:
    if math.isfinite(v):
        return round(v * PRECISION)  # lrint: round half to even, as Python's round
    return 2**63 - 1 if v > 0 else -(2**63)


def locate(r: Raster, x: float, y: float) -> tuple[int, int] | None:
    """Grid indices of the cell holding (x, y), None outside the grid."""
    step = _q(r.res)
    i, j = _q(x) // step - r.i0, _q(y) // step - r.j0
    if 0 <= i < r.nx and 0 <= j < r.ny:
        return i, j
    return None


def _bounds(r: Raster, i: int, j: int) -> tuple[float, float, float, float]:
    return ((i + r.i0) * r.res, (i + r.i0 + 1) * r.res, (j + r.j0) * r.res,
            (j + r.j0 + 1) * r.res)


def render_line(r: Raster, x1: float, y1: float, x2: float, y2: float) -> list[tuple[int, int]]:
    """stg_matrix_lines: mark the line's cells; the cells marked, in order (plane indices)."""
    q = _q
    theta = math.atan2(y2 - y1, x2 - x1)
    m = math.tan(theta)
    res = r.res
    marked: list[tuple[int, int]] = []
    limit = 4 * int((abs(x2 - x1) + abs(y2 - y1)) / res) + 16
    while (q(abs(x2 - x1)) >= q(res) or q(abs(y2 - y1)) >= q(res)) and len(marked) < limit:
        cell = locate(r, x1, y1)
        if cell is None:
            break
        i, j = cell
        r.occ[j, i] = 1
        marked.append((i + r.i0, j + r.j0))
        xmin, xmax, ymin, ymax = _bounds(r, i, j)
        if q(y1) == q(y2):
            x1 = xmin - AXIS_NUDGE if q(x1) > q(x2) else xmax
        elif q(x1) == q(x2):
            y1 = ymin - AXIS_NUDGE if q(y1) > q(y2) else ymax
        else:
            c = y1 - m * x1
            if q(theta) > 0:
                y1 = ymax
                x1 = (y1 - c) / m
                if not (q(x1) >= q(xmin) and q(x1) < q(xmax)):
                    x1 = xmin - LEAVE_NUDGE if q(theta) > q(math.pi / 2.0) else xmax
                    y1 = m * x1 + c
            else:
                y1 = ymin - LEAVE_NUDGE
                x1 = (y1 - c) / m
                if not (q(x1) >= q(xmin) and q(x1) < q(xmax)):
                    x1 = xmin - LEAVE_NUDGE if theta < -math.pi / 2.0 else xmax
                    y1 = m * x1 + c
    return marked


def walk(r: Raster, x: float, y: float, a: float, max_range: float
         ) -> tuple[list[tuple[int, int]], float | None]:
    """itl_first_matching: the cells tested in order (plane indices) and the range of the
    first marked one (None: nothing within max_range)."""
    q = _q
    a = math.atan2(math.sin(a), math.cos(a))
    tana = math.tan(a)
    walked, cells = 0.0, []
    limit = 4 * int(max_range / r.res) + 64
    while q(walked) < q(max_range) and len(cells) < limit:
        cell = locate(r, x, y)
        if cell is None:
            break
        i, j = cell
        cells.append((i + r.i0, j + r.j0))
        if r.occ[j, i]:
            return cells, walked
        xmin, xmax, ymin, ymax = _bounds(r, i, j)
        c = y - tana * x
        if q(a) > 0:
            yl = ymax
            xl = (yl - c) / tana if tana else math.inf
            if not (q(xl) >= q(xmin) and q(xl) < q(xmax)):
                xl = xmin - LEAVE_NUDGE if q(a) > q(math.pi / 2.0) else xmax
                yl = tana * xl + c
        else:
            yl = ymin
            xl = (yl - c) / tana if tana else math.inf
            if not (q(xl) >= q(xmin) and q(xl) < q(xmax)):
                xl = xmin - LEAVE_NUDGE if q(a) < q(-math.pi / 2.0) else xmax
                yl = tana * xl + c
            else:
                yl -= LEAVE_NUDGE
        walked += math.hypot(yl - y, xl - x)
        x, y = xl, yl
    return cells, None


def ray(r: Raster, x: float, y: float, a: float, max_range: float) -> float:
    """Stage's literal walk's range (within a few mm of ray_cells'; the tests compare them)."""
    _, found = walk(r, x, y, a, max_range)
    return math.inf if found is None else found


def ray_cells(r: Raster, ox: float, oy: float, c: float, s: float, max_range: float) -> float:
    """raster_kernels.c's range walk (ray_start + ray_move), operation for operation, so the
    ranges are the C walk's to the last bit: the range to the entry boundary of the first
    marked cell along bearing (c, s) = (cos, sin); inf when none is within max_range."""
    cell = locate(r, ox, oy)
    if cell is None:
        return math.inf
    i, j = cell
    res, nx, ny, dist = r.res, r.nx, r.ny, r.dist
    rx, ry = ox - float(r.i0) * res, oy - float(r.j0) * res
    X, Y, lim = rx / res, ry / res, max_range / res
    si = 1 if c > 0 else (-1 if c < 0 else 0)
    sj = 1 if s > 0 else (-1 if s < 0 else 0)
    ica = 1.0 / c if si else 0.0
    isa = 1.0 / s if sj else 0.0
    dx = abs(ica) if si else math.inf
    dy = abs(isa) if sj else math.inf
    t, axis = 0.0, -1
    tx = (float(i + (si > 0)) - X) * ica if si else math.inf
    ty = (float(j + (sj > 0)) - Y) * isa if sj else math.inf
    while t < lim:
        d = int(dist[j, i])
        if d == 0:
            if axis < 0:
                return 0.0
            if axis == 0:
                return (float(i + (si < 0)) * res - rx) / c
            return (float(j + (sj < 0)) * res - ry) / s
        if d >= 3:
            h = float(d - 1)
            ex = (float(i) + (1.0 + h if si > 0 else -h) - X) * ica if si else math.inf
            ey = (float(j) + (1.0 + h if sj > 0 else -h) - Y) * isa if sj else math.inf
            te = (ex if ex < ey else ey) - 1e-6
            if te > t + 1.0:
                if te >= lim:
                    return math.inf
                px, py = X + te * c, Y + te * s
                if px < 0.0 or py < 0.0:
                    return math.inf
                i, j = int(px), int(py)
                if i >= nx or j >= ny:
                    return math.inf
                t = te
                tx = (float(i + (si > 0)) - X) * ica if si else math.inf
                ty = (float(j + (sj > 0)) - Y) * isa if sj else math.inf
                continue
        if tx <= ty:
            t, tx, i, axis = tx, tx + dx, i + si, 0
            if i < 0 or i >= nx:
                return math.inf
        else:
            t, ty, j, axis = ty, ty + dy, j + sj, 1
            if j < 0 or j >= ny:
                return math.inf
    return math.inf


def scan(r: Raster, ox: float, oy: float, start: float, step: float, count: int,
         max_range: float) -> np.ndarray:
    """rs_scan: ray_cells at bearings start + t step, each bearing's cosine and sine by turning
    the previous one's through step (as the C does)."""
    out = np.full(count, math.inf)
    if locate(r, ox, oy) is None:
        return out
    c, s, cs, ss = math.cos(start), math.sin(start), math.cos(step), math.sin(step)
    for t in range(count):
        out[t] = ray_cells(r, ox, oy, c, s, max_range)
        c, s = c * cs - s * ss, s * cs + c * ss
    return out


def _edges(foot: Sequence[tuple[float, float]], x: float, y: float, a: float
           ) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    c, s = math.cos(a), math.sin(a)
    pts = [(x + px * c - py * s, y + px * s + py * c) for px, py in foot]
    return [(pts[k], pts[(k + 1) % len(pts)]) for k in range(len(pts))]


def body_hits(r: Raster, foot: Sequence[tuple[float, float]], x: float, y: float,
              a: float) -> bool:
    for (x1, y1), (x2, y2) in _edges(foot, x, y, a):
        _, found = walk(r, x1, y1, math.atan2(y2 - y1, x2 - x1), math.hypot(x2 - x1, y2 - y1))
        if found is not None:
            return True
    return False


def update(r: Raster, foot: Sequence[tuple[float, float]], pose: tuple[float, float, float],
           v: float, w: float, dt: float, max_creep: int
           ) -> tuple[tuple[float, float, float], bool]:
    x, y, a = pose
    new = (x + v * math.cos(a) * dt, y + v * math.sin(a) * dt, a + w * dt)
    if not body_hits(r, foot, *new):
        return new, False
    sub = 0.2 * dt
    for _ in range(max_creep):
        new = (x + v * math.cos(a) * sub, y + v * math.sin(a) * sub, a + w * sub)
        if body_hits(r, foot, *new):
            break
        x, y, a = new
    return (x, y, a), True


def distance(r: Raster) -> None:
    """Chebyshev distance (cells) to the nearest marked cell, into r.dist."""
    occ = r.occ.astype(bool)
    far = r.nx + r.ny + 1
    d = np.where(occ, 0, far).astype(np.int64)
    # repeated 3 x 3 minimum filters until nothing changes: exact, and fast enough here
    while True:
        p = np.pad(d, 1, constant_values=far)
        nb = np.min([p[1 + dj:1 + dj + r.ny, 1 + di:1 + di + r.nx]
                     for dj in (-1, 0, 1) for di in (-1, 0, 1)], axis=0) + 1
        new = np.minimum(d, nb)
        if np.array_equal(new, d):
            break
        d = new
    r.dist[:] = np.minimum(d, 255)  # raster.DIST_MAX
