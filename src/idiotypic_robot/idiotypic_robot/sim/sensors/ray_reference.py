"""The numpy reference of the sensor kernels: `RayGeometry.scan` and `RayGeometry.cast_rays`
(sim/sensors/raycast.py) and the camera's pixel counting (`pixel_columns`, sim/sensors/camera.py).

Vectorised over (rays x edges), (edge x beams it spans) or image columns; the numba kernels
of sim/sensors/ray_kernels.py reproduce these results bit for bit (test/test_sim_kernels.py). Used
when $IDIOTYPIC_RAY_KERNELS=numpy or numba is not installed.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from idiotypic_robot.sim.sensors.raycast import RayGeometry


def beam_range(lo: np.ndarray, span: np.ndarray, half_fan: float, step: float, count: int
               ) -> tuple[np.ndarray, np.ndarray]:
    """First and last beam index inside each angular interval [lo, lo+span] (angles relative to
    the fan's centre, span < pi, fan within +-pi/2)."""
    lo = (lo + np.pi) % (2.0 * np.pi) - np.pi
    # An interval running past +pi wraps round to -pi; at most one of its two pieces can reach a
    # fan of half-width <= pi/2, and it is the wrapped one exactly when that one reaches it.
    lo = np.where(lo + span - 2.0 * np.pi >= -half_fan, lo - 2.0 * np.pi, lo)
    i0 = np.maximum(np.ceil((lo + half_fan) / step - 1e-9), 0).astype(np.int64)
    i1 = np.minimum(np.floor((lo + span + half_fan) / step + 1e-9), count - 1).astype(np.int64)
    return i0, i1


def scan(g: RayGeometry, ox: float, oy: float, start: float, step: float, count: int,
         max_range: float) -> np.ndarray:
    """RayGeometry.scan: the edges in range and facing the origin drawn into the beams their
    angular extent covers ((edge, beam) pairs in one array), then the circles likewise."""
    e = g.e
    best = np.full(count, np.inf)
    half_fan = (count - 1) * step / 2.0
    centre = start + half_fan
    tc, ts = g.beam_table(step, count)
    c0, s0 = math.cos(start), math.sin(start)
    cos_b = tc * c0 - ts * s0  # cos(start + i*step) by the angle-addition formula
    sin_b = ts * c0 + tc * s0
    x1, y1 = e[:, 0] - ox, e[:, 1] - oy
    ex, ey = g.ex, g.ey
    keep = (x1 * g.nx + y1 * g.ny) < 0.0
    den = ex * ex + ey * ey
    t = np.clip(-(x1 * ex + y1 * ey) / den, 0.0, 1.0)
    keep &= (x1 + t * ex) ** 2 + (y1 + t * ey) ** 2 < max_range * max_range
    if keep.any():
        qx, qy, sx, sy = x1[keep], y1[keep], ex[keep], ey[keep]
        a1 = np.arctan2(qy, qx) - centre
        a2 = np.arctan2(qy + sy, qx + sx) - centre
        d = (a2 - a1 + np.pi) % (2.0 * np.pi) - np.pi
        lo = np.where(d >= 0.0, a1, a1 + d)
        i0, i1 = beam_range(lo, np.abs(d), half_fan, step, count)
        n = np.maximum(i1 - i0 + 1, 0)
        total = int(n.sum())
        if total:
            which = np.repeat(np.arange(len(n)), n)
            first = np.cumsum(n) - n
            beam = np.arange(total) - np.repeat(first - i0, n)
            ca, sa = cos_b[beam], sin_b[beam]
            wx, wy = sx[which], sy[which]
            with np.errstate(divide="ignore", invalid="ignore"):
                tt = (qx[which] * wy - qy[which] * wx) / (ca * wy - sa * wx)
            tt = np.where(tt > 0.0, tt, np.inf)
            np.minimum.at(best, beam, tt)
    if len(g.c):
        cx = g.c[:, 0] - ox
        cy = g.c[:, 1] - oy
        r = g.c[:, 2]
        dist = np.hypot(cx, cy)
        near = (dist - r < max_range) & (dist > r)
        if near.any():
            cx, cy, r, dist = cx[near], cy[near], r[near], dist[near]
            half = np.arcsin(r / dist)
            lo = np.arctan2(cy, cx) - centre - half
            i0, i1 = beam_range(lo, 2.0 * half, half_fan, step, count)
            n = np.maximum(i1 - i0 + 1, 0)
            total = int(n.sum())
            if total:
                which = np.repeat(np.arange(len(n)), n)
                beam = np.arange(total) - np.repeat(np.cumsum(n) - n - i0, n)
                px, py = cx[which], cy[which]
                b = cos_b[beam] * px + sin_b[beam] * py
                disc = b * b - (px * px + py * py - r[which] ** 2)
                tt = np.where(disc >= 0.0, b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
                np.minimum.at(best, beam, tt)
    best[best > max_range] = np.inf
    return best


def cast_rays(g: RayGeometry, ox: np.ndarray, oy: np.ndarray, angles: np.ndarray,
              max_range: float | np.ndarray, cull: bool = True) -> np.ndarray:
    """RayGeometry.cast_rays: every ray against every edge left after the cull (rays x edges
    arrays), then against every circle."""
    ca1 = np.cos(angles)
    sa1 = np.sin(angles)
    ca = ca1[:, None]
    sa = sa1[:, None]
    best = np.full(angles.shape, np.inf)
    e = g.e
    if cull and len(e):
        ex_, ey_ = ox + max_range * ca1, oy + max_range * sa1
        x0 = min(float(ox.min()), float(ex_.min()))
        x1 = max(float(ox.max()), float(ex_.max()))
        y0 = min(float(oy.min()), float(ey_.min()))
        y1 = max(float(oy.max()), float(ey_.max()))
        sel = ((np.maximum(e[:, 0], e[:, 2]) >= x0) & (np.minimum(e[:, 0], e[:, 2]) <= x1)
               & (np.maximum(e[:, 1], e[:, 3]) >= y0) & (np.minimum(e[:, 1], e[:, 3]) <= y1))
        # An edge can be a first hit only for an origin on its outer side (or inside the
        # polygon, where the exit edge is behind it). If the origins' centre c is on the
        # inner side, an origin on the outer side means the edge's line passes within
        # `spread` of c: keep such edges too, so the cull stays exact.
        mx, my = float(ox.mean()), float(oy.mean())
        spread = float(np.hypot(ox - mx, oy - my).max())
        sd = ((e[:, 0] - mx) * g.nx + (e[:, 1] - my) * g.ny) / g.length
        sel &= (sd < 0.0) | (np.abs(sd) <= spread + 1e-9)
        e = e[sel]
    if len(e):
        qx = e[None, :, 0] - ox[:, None]
        qy = e[None, :, 1] - oy[:, None]
        sx = (e[:, 2] - e[:, 0])[None, :]
        sy = (e[:, 3] - e[:, 1])[None, :]
        denom = ca * sy - sa * sx
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / denom
            tt = (qx * sy - qy * sx) * inv
            ss = (qx * sa - qy * ca) * inv
        ok = (ss >= 0.0) & (ss <= 1.0) & (tt >= 0.0)
        best = np.where(ok, tt, np.inf).min(axis=1)
    if len(g.c):
        cx = g.c[None, :, 0] - ox[:, None]
        cy = g.c[None, :, 1] - oy[:, None]
        r = g.c[None, :, 2]
        b = ca * cx + sa * cy
        disc = b * b - (cx * cx + cy * cy - r * r)
        with np.errstate(invalid="ignore"):
            root = np.sqrt(disc)
        t = b - root
        t = np.where(t >= 0.0, t, b + root)
        ok = (disc >= 0.0) & (t >= 0.0)
        best = np.minimum(best, np.where(ok, t, np.inf).min(axis=1))
    best[best > max_range] = np.inf
    return best


def pixel_columns(c0: int, c1: int, ua: float, span: float, wa: float, wb: float, cv: float,
                  f_top: float, f_bottom: float, height: int
                  ) -> tuple[int, float, float, int, int, int, int]:
    """Pixel rows of image columns c0..c1 inside a marker face projected between columns ua
    and ua + span (inverse depths wa, wb there; f_top, f_bottom: focal length x the face's top
    and bottom heights above the camera): (area, sum of column x count, sum of row centre x
    count, left, right, top, bottom), the bounds over the columns with pixels (area 0: none)."""
    cols = np.arange(c0, c1 + 1)
    centres = cols + 0.5
    w = wa + (wb - wa) * ((centres - ua) / span if span > 0 else 0.0)
    r0 = np.maximum(np.ceil(cv - f_top * w - 0.5), 0)
    r1 = np.minimum(np.floor(cv - f_bottom * w - 0.5), height - 1)
    counts = np.broadcast_to(np.maximum(r1 - r0 + 1, 0), cols.shape)
    r0, r1 = np.broadcast_to(r0, cols.shape), np.broadcast_to(r1, cols.shape)
    area = int(counts.sum())
    if area == 0:
        return 0, 0.0, 0.0, 0, 0, 0, 0
    has = counts > 0
    cols_h, r0h, r1h, nh = cols[has], r0[has], r1[has], counts[has]
    return (area, float((cols_h * nh).sum()), float((((r0h + r1h) / 2.0) * nh).sum()),
            int(cols_h[0]), int(cols_h[-1]), int(r0h.min()), int(r1h.max()))


def face_columns(faces: np.ndarray, cx: float, cy: float, fx: float, fy: float,
                 ca: np.ndarray, sa: np.ndarray, solid: np.ndarray, range_max: float,
                 eps: float) -> tuple[np.ndarray, np.ndarray]:
    """The coloured face each blob-finder column sees (-1: none) and its distance.

    `faces` rows (x1, y1, x2, y2, nx, ny): end points and front normal; a face is seen from
    its front, not wholly behind the camera (heading fx, fy), where a column's ray meets it no
    farther than the solid hit `solid` + eps and `range_max`; the nearest (first on ties)
    wins. Column rays: unit vectors (ca, sa).
    """
    w = len(ca)
    face = np.full(w, -1)
    dist = np.full(w, np.inf)
    x1, y1 = faces[:, 0] - cx, faces[:, 1] - cy
    x2, y2 = faces[:, 2] - cx, faces[:, 3] - cy
    live = np.flatnonzero((x1 * faces[:, 4] + y1 * faces[:, 5] < 0.0)
                          & ((x1 * fx + y1 * fy > 0.0) | (x2 * fx + y2 * fy > 0.0)))
    if not len(live):
        return face, dist
    x1, y1 = x1[live], y1[live]
    ex = faces[live, 2] - faces[live, 0]
    ey = faces[live, 3] - faces[live, 1]
    c, s = ca[:, None], sa[:, None]
    denom = c * ey - s * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (x1 * ey - y1 * ex) / denom
        u = (x1 * s - y1 * c) / denom
    ok = (u >= 0.0) & (u <= 1.0) & (t > 0.0) & np.isfinite(t)
    t = np.where(ok, t, np.inf)
    best = np.argmin(t, axis=1)
    near = t[np.arange(w), best]
    seen = (near <= solid + eps) & (near <= range_max)
    face[seen] = live[best[seen]]
    dist[seen] = near[seen]
    return face, dist
