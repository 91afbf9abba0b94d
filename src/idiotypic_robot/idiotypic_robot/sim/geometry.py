"""Plane geometry for the simulator: shapes as polygons, point and overlap tests.

Plain functions over points (x, y) and polygons (sequences of points), used by the world model
and its files (sim/world/), the contact models (sim/contacts/) and the ray casting of the
sensors (sim/sensors/rays.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

Point = tuple[float, float]


def segment_rectangle(a: Point, b: Point, thickness: float) -> tuple[Point, ...]:
    """Corners (counter-clockwise) of the rectangle a thick segment a-b covers (square ends)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    length = math.hypot(dx, dy)
    ux, uy = dx / length, dy / length
    nx, ny = -uy * thickness / 2.0, ux * thickness / 2.0
    return ((a[0] - nx, a[1] - ny), (b[0] - nx, b[1] - ny),
            (b[0] + nx, b[1] + ny), (a[0] + nx, a[1] + ny))


def box_corners(center: Point, length: float, width: float, yaw: float) -> tuple[Point, ...]:
    """Corners (counter-clockwise) of a box of `length` along `yaw` and `width` across it."""
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = length / 2.0, width / 2.0
    out = []
    for lx, ly in ((-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)):
        out.append((center[0] + c * lx - s * ly, center[1] + s * lx + c * ly))
    return tuple(out)


def polygon_area(poly: Sequence[Point]) -> float:
    """Signed area (positive when counter-clockwise)."""
    total = 0.0
    for i in range(len(poly)):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % len(poly)]
        total += x1 * y2 - x2 * y1
    return total / 2.0


def point_in_polygon(x: float, y: float, poly: Sequence[Point]) -> bool:
    """Even-odd rule; works for any simple polygon, either orientation."""
    if not poly:
        return False
    inside = False
    xj, yj = poly[-1]  # each edge from the previous vertex j to vertex i
    for xi, yi in poly:
        if (yi > y) != (yj > y) and x < (xj - xi) * (y - yi) / (yj - yi) + xi:
            inside = not inside
        xj, yj = xi, yi
    return inside


def points_in_polygon(xs: np.ndarray, ys: np.ndarray, poly: Sequence[Point]) -> np.ndarray:
    """Vectorised even-odd test for many points."""
    inside = np.zeros(xs.shape, dtype=bool)
    n = len(poly)
    j = n - 1
    for i in range(n):
        xi, yi = poly[i]
        xj, yj = poly[j]
        if yi != yj:
            crosses = (yi > ys) != (yj > ys)
            xint = (xj - xi) * (ys - yi) / (yj - yi) + xi
            inside ^= crosses & (xs < xint)
        j = i
    return inside


def point_segment_distance(px: np.ndarray | float, py: np.ndarray | float,
                           a: Point, b: Point) -> np.ndarray | float:
    """Distance from point(s) to segment a-b."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    den = dx * dx + dy * dy
    t = np.clip(((px - a[0]) * dx + (py - a[1]) * dy) / den, 0.0, 1.0)
    return np.hypot(px - (a[0] + t * dx), py - (a[1] + t * dy))


def convex_overlap(p: Sequence[Point], q: Sequence[Point]) -> bool:
    """Separating-axis test for two convex polygons (touching counts as no overlap)."""
    for poly in (p, q):
        n = len(poly)
        for i in range(n):
            x1, y1 = poly[i]
            x2, y2 = poly[(i + 1) % n]
            ax, ay = y1 - y2, x2 - x1
            pa = [ax * x + ay * y for x, y in p]
            qa = [ax * x + ay * y for x, y in q]
            if max(pa) <= min(qa) or max(qa) <= min(pa):
                return False
    return True


def circle_polygon_overlap(center: Point, radius: float, poly: Sequence[Point]) -> bool:
    """True when a disc and a convex polygon overlap."""
    if point_in_polygon(center[0], center[1], poly):
        return True
    n = len(poly)
    return any(
        point_segment_distance(center[0], center[1], poly[i], poly[(i + 1) % n]) < radius
        for i in range(n)
    )
