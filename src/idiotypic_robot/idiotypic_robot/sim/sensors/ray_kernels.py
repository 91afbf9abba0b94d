"""numba kernels for `RayGeometry.scan` and `RayGeometry.cast_rays` (sim/sensors/raycast.py) and the
camera's pixel counting (`pixel_columns`, sim/sensors/camera.py).

They do the numpy reference's (sim/sensors/ray_reference.py) float operations one element at a time,
in the same order, so their results are bit-identical to it (test/test_sim_kernels.py). Only
+, -, *, /, comparisons, floor, ceil, fmod (exact or correctly rounded in IEEE arithmetic) and
sqrt (correctly rounded) happen in the kernels. arctan2, hypot, arcsin, cos and sin do not:
numpy may use SIMD versions that round differently from the C library numba would call, so
the wrappers at the end evaluate them with numpy, on contiguous arrays as the reference does,
and pass them in.

`cache=True`: the compiled code is stored in __pycache__ beside this file (numba falls back
to a per-user cache directory, or NUMBA_CACHE_DIR, where that is not writable), so a process
compiles these once and later processes load them. Importing this module raises ImportError
when numba is missing; raycast.py then uses the numpy path.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from idiotypic_robot.sim.sensors.raycast import RayGeometry

_JIT = {"cache": True, "error_model": "numpy", "nogil": True}  # IEEE division, no exceptions
TWO_PI = 2.0 * np.pi


@njit(**_JIT)
def scan_prepare(e: np.ndarray, ex: np.ndarray, ey: np.ndarray, nx: np.ndarray,
                 ny: np.ndarray, circles: np.ndarray, ox: float, oy: float, max_range: float,
                 ys: np.ndarray, xs: np.ndarray, kept: np.ndarray) -> int:
    """The front-facing edges in range (indices into `kept`, their count returned) and the
    arguments of the arctan2 calls: circles' centres first, then each kept edge's two ends."""
    n_c = circles.shape[0]
    for j in range(n_c):
        xs[j] = circles[j, 0] - ox
        ys[j] = circles[j, 1] - oy
    r2 = max_range * max_range
    k = 0
    for i in range(e.shape[0]):
        x1 = e[i, 0] - ox
        y1 = e[i, 1] - oy
        if not (x1 * nx[i] + y1 * ny[i]) < 0.0:
            continue
        den = ex[i] * ex[i] + ey[i] * ey[i]
        t = -(x1 * ex[i] + y1 * ey[i]) / den
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        px = x1 + t * ex[i]
        py = y1 + t * ey[i]
        if not px * px + py * py < r2:
            continue
        kept[k] = i
        xs[n_c + 2 * k] = x1
        ys[n_c + 2 * k] = y1
        xs[n_c + 2 * k + 1] = x1 + ex[i]
        ys[n_c + 2 * k + 1] = y1 + ey[i]
        k += 1
    return k


@njit(**_JIT)
def _first_beam(lo: float, span: float, half_fan: float, step: float,
                count: int) -> tuple[int, int]:
    """ray_reference.beam_range for one interval."""
    lo = (lo + np.pi) % TWO_PI - np.pi
    if lo + span - TWO_PI >= -half_fan:
        lo = lo - TWO_PI
    i0 = max(np.ceil((lo + half_fan) / step - 1e-9), 0.0)
    i1 = min(np.floor((lo + span + half_fan) / step + 1e-9), float(count - 1))
    return int(i0), int(i1)


@njit(**_JIT)
def scan_beams(e: np.ndarray, ex: np.ndarray, ey: np.ndarray, circles: np.ndarray,
               ox: float, oy: float, start: float, start_cos: float, start_sin: float,
               step: float,
               count: int, max_range: float, tc: np.ndarray, ts: np.ndarray,
               kept: np.ndarray, n_kept: int, ang: np.ndarray, dist: np.ndarray,
               half: np.ndarray, best: np.ndarray) -> None:
    """Draw the kept edges and the circles in range into the beams they span (see scan)."""
    half_fan = (count - 1) * step / 2.0
    cos_b = np.empty(count)
    sin_b = np.empty(count)
    for b in range(count):
        best[b] = np.inf
        cos_b[b] = tc[b] * start_cos - ts[b] * start_sin
        sin_b[b] = ts[b] * start_cos + tc[b] * start_sin
    centre = start + half_fan
    n_c = circles.shape[0]
    for k in range(n_kept):
        i = kept[k]
        qx = e[i, 0] - ox
        qy = e[i, 1] - oy
        sx = ex[i]
        sy = ey[i]
        a1 = ang[n_c + 2 * k] - centre
        a2 = ang[n_c + 2 * k + 1] - centre
        d = (a2 - a1 + np.pi) % TWO_PI - np.pi
        lo = a1 if d >= 0.0 else a1 + d
        i0, i1 = _first_beam(lo, abs(d), half_fan, step, count)
        num = qx * sy - qy * sx
        for b in range(i0, i1 + 1):
            tt = num / (cos_b[b] * sy - sin_b[b] * sx)
            if tt > 0.0 and tt < best[b]:
                best[b] = tt
    for j in range(n_c):
        cx = circles[j, 0] - ox
        cy = circles[j, 1] - oy
        r = circles[j, 2]
        if not (dist[j] - r < max_range and dist[j] > r):
            continue
        lo = ang[j] - centre - half[j]
        i0, i1 = _first_beam(lo, 2.0 * half[j], half_fan, step, count)
        c2 = cx * cx + cy * cy - r * r
        for b in range(i0, i1 + 1):
            bb = cos_b[b] * cx + sin_b[b] * cy
            disc = bb * bb - c2
            if disc >= 0.0:
                tt = bb - math.sqrt(max(disc, 0.0))
                if tt < best[b]:
                    best[b] = tt
    for b in range(count):
        if best[b] > max_range:
            best[b] = np.inf


@njit(**_JIT)
def cast_rays_kernel(e: np.ndarray, nx: np.ndarray, ny: np.ndarray, length: np.ndarray,
              circles: np.ndarray, ox: np.ndarray, oy: np.ndarray, ca: np.ndarray,
              sa: np.ndarray, lim: np.ndarray, cull: bool, mx: float, my: float,
              spread: float, best: np.ndarray) -> None:
    """RayGeometry.cast_rays: `lim` holds one max_range per ray, or one for all."""
    n = ox.shape[0]
    per_ray = lim.shape[0] > 1
    n_e = e.shape[0]
    sel = np.ones(n_e, dtype=np.bool_)
    if cull and n_e:
        x0 = y0 = np.inf
        x1 = y1 = -np.inf
        for i in range(n):
            m = lim[i] if per_ray else lim[0]
            ex_ = ox[i] + m * ca[i]
            ey_ = oy[i] + m * sa[i]
            x0 = min(x0, ox[i], ex_)
            x1 = max(x1, ox[i], ex_)
            y0 = min(y0, oy[i], ey_)
            y1 = max(y1, oy[i], ey_)
        for j in range(n_e):
            ok = (max(e[j, 0], e[j, 2]) >= x0 and min(e[j, 0], e[j, 2]) <= x1
                  and max(e[j, 1], e[j, 3]) >= y0 and min(e[j, 1], e[j, 3]) <= y1)
            if ok:
                sd = ((e[j, 0] - mx) * nx[j] + (e[j, 1] - my) * ny[j]) / length[j]
                ok = sd < 0.0 or abs(sd) <= spread + 1e-9
            sel[j] = ok
    n_c = circles.shape[0]
    for i in range(n):
        c = ca[i]
        s = sa[i]
        out = np.inf
        for j in range(n_e):
            if not sel[j]:
                continue
            qx = e[j, 0] - ox[i]
            qy = e[j, 1] - oy[i]
            sx = e[j, 2] - e[j, 0]
            sy = e[j, 3] - e[j, 1]
            inv = 1.0 / (c * sy - s * sx)
            tt = (qx * sy - qy * sx) * inv
            ss = (qx * s - qy * c) * inv
            if ss >= 0.0 and ss <= 1.0 and tt >= 0.0 and tt < out:
                out = tt
        for j in range(n_c):
            cx = circles[j, 0] - ox[i]
            cy = circles[j, 1] - oy[i]
            r = circles[j, 2]
            b = c * cx + s * cy
            disc = b * b - (cx * cx + cy * cy - r * r)
            if not disc >= 0.0:
                continue
            root = math.sqrt(disc)
            t = b - root
            if not t >= 0.0:
                t = b + root
            if t >= 0.0 and t < out:
                out = t
        m = lim[i] if per_ray else lim[0]
        best[i] = np.inf if out > m else out


@njit(**_JIT)
def pixel_columns(c0: int, c1: int, ua: float, span: float, wa: float, wb: float, cv: float,
                  f_top: float, f_bottom: float, height: int
                  ) -> tuple[int, float, float, int, int, int, int]:
    """ray_reference.pixel_columns, one column at a time (the sums are of integers and
    halves, exact in any order)."""
    area = 0
    sum_x = sum_y = 0.0
    left = right = top = bottom = 0
    for c in range(c0, c1 + 1):
        t = (c + 0.5 - ua) / span if span > 0 else 0.0
        w = wa + (wb - wa) * t
        r0 = max(np.ceil(cv - f_top * w - 0.5), 0.0)
        r1 = min(np.floor(cv - f_bottom * w - 0.5), float(height - 1))
        n = r1 - r0 + 1.0
        if n <= 0.0:
            continue
        if area == 0:
            left, top, bottom = c, int(r0), int(r1)
        right = c
        top = min(top, int(r0))
        bottom = max(bottom, int(r1))
        area += int(n)
        sum_x += c * n
        sum_y += (r0 + r1) / 2.0 * n
    return area, sum_x, sum_y, left, right, top, bottom


# ---- what RayGeometry calls ---------------------------------------------------------------


def scan(g: RayGeometry, ox: float, oy: float, start: float, step: float, count: int,
         max_range: float) -> np.ndarray:
    """RayGeometry.scan: the kernels, with the arctan2/hypot/arcsin/cos/sin values from numpy."""
    ox, oy, start, step, max_range = (float(v) for v in (ox, oy, start, step, max_range))
    n_c = len(g.c)
    size = n_c + 2 * len(g.e)
    ys, xs = np.empty(size), np.empty(size)
    kept = np.empty(len(g.e), dtype=np.int64)
    n = scan_prepare(g.e, g.ex, g.ey, g.nx, g.ny, g.c, ox, oy, max_range, ys, xs, kept)
    m = n_c + 2 * n
    ang = np.arctan2(ys[:m], xs[:m])
    if n_c:
        dist = np.hypot(xs[:n_c], ys[:n_c])
        r = g.c[:, 2]
        half = np.arcsin(r / np.maximum(dist, r))  # = arcsin(r / dist) where it is used
    else:
        dist = half = ang[:0]
    tc, ts = g.beam_table(step, count)
    best = np.empty(count)
    scan_beams(g.e, g.ex, g.ey, g.c, ox, oy, start, math.cos(start), math.sin(start), step,
               count, max_range, tc, ts, kept, n, ang, dist, half, best)
    return best


def cast_rays(g: RayGeometry, ox: np.ndarray, oy: np.ndarray, angles: np.ndarray,
              max_range: float | np.ndarray, cull: bool = True) -> np.ndarray:
    """RayGeometry.cast_rays: the kernel, with cos/sin and the cull's centre from numpy."""
    ox = np.asarray(ox, dtype=np.float64)
    oy = np.asarray(oy, dtype=np.float64)
    angles = np.asarray(angles, dtype=np.float64)
    lim = np.asarray(max_range, dtype=np.float64).reshape(-1)
    ca = np.cos(angles)
    sa = np.sin(angles)
    mx = my = spread = 0.0
    cull = bool(cull and len(g.e))
    if cull:  # the reference's centre and spread, by the same numpy reductions
        mx, my = float(ox.mean()), float(oy.mean())
        spread = float(np.hypot(ox - mx, oy - my).max())
    best = np.empty(angles.shape)
    cast_rays_kernel(g.e, g.nx, g.ny, g.length, g.c, ox, oy, ca, sa, lim, cull, mx, my, spread,
                     best)
    return best


@njit(**_JIT)
def face_columns_kernel(faces: np.ndarray, cx: float, cy: float, fx: float, fy: float,
                        ca: np.ndarray, sa: np.ndarray, solid: np.ndarray, range_max: float,
                        eps: float, face: np.ndarray, dist: np.ndarray) -> None:
    """ray_reference.face_columns, one face and column at a time."""
    w = ca.shape[0]
    for k in range(w):
        face[k] = -1
        dist[k] = np.inf
    for j in range(faces.shape[0]):
        x1 = faces[j, 0] - cx
        y1 = faces[j, 1] - cy
        x2 = faces[j, 2] - cx
        y2 = faces[j, 3] - cy
        if not x1 * faces[j, 4] + y1 * faces[j, 5] < 0.0:
            continue
        if not (x1 * fx + y1 * fy > 0.0 or x2 * fx + y2 * fy > 0.0):
            continue
        ex = faces[j, 2] - faces[j, 0]
        ey = faces[j, 3] - faces[j, 1]
        for k in range(w):
            c = ca[k]
            s = sa[k]
            denom = c * ey - s * ex
            t = (x1 * ey - y1 * ex) / denom
            u = (x1 * s - y1 * c) / denom
            if not (u >= 0.0 and u <= 1.0 and t > 0.0 and np.isfinite(t)):
                continue
            if t < dist[k]:
                dist[k] = t
                face[k] = j
    for k in range(w):
        if face[k] >= 0 and not (dist[k] <= solid[k] + eps and dist[k] <= range_max):
            face[k] = -1
            dist[k] = np.inf


def face_columns(faces: np.ndarray, cx: float, cy: float, fx: float, fy: float,
                 ca: np.ndarray, sa: np.ndarray, solid: np.ndarray, range_max: float,
                 eps: float) -> tuple[np.ndarray, np.ndarray]:
    """ray_reference.face_columns through the kernel."""
    face = np.empty(len(ca), dtype=np.int64)
    dist = np.empty(len(ca))
    face_columns_kernel(np.ascontiguousarray(faces, dtype=np.float64), float(cx), float(cy),
                        float(fx), float(fy), ca, sa, np.ascontiguousarray(solid), float(range_max),
                        float(eps), face, dist)
    return face, dist
