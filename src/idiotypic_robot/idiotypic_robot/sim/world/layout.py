"""The random parts of a generated world: the rooms' route, the walls, doorways and obstacles.

Plain functions over a seeded `Draw` (Python's Mersenne Twister through `random()` only, whose
sequence for a given seed Python guarantees across versions), so the same seed and options give
the same world everywhere. sim/world/generator.py assembles them into a world file and proves it.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from idiotypic_robot.sim import geometry as geo

Cell = tuple[int, int]  # (column, row)
Point = tuple[float, float]
STEPS: tuple[Cell, ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))


class Draw:
    """Seeded draws built on `random.Random.random()` alone (stable across Python versions)."""

    def __init__(self, seed: int) -> None:
        self._rng = random.Random(seed)

    def uniform(self, lo: float, hi: float) -> float:
        return lo + (hi - lo) * self._rng.random()

    def integer(self, lo: int, hi: int) -> int:
        """lo..hi inclusive."""
        return min(hi, lo + int(self._rng.random() * (hi - lo + 1)))

    def chance(self, p: float) -> bool:
        return self._rng.random() < p

    def shuffled(self, items: Sequence[Any]) -> list[Any]:
        out = list(items)
        for i in range(len(out) - 1, 0, -1):
            j = self.integer(0, i)
            out[i], out[j] = out[j], out[i]
        return out


def route(draw: Draw, rooms: int, columns: int, rows: int) -> list[Cell]:
    """A self-avoiding path of `rooms` cells on the grid (consecutive cells share an edge),
    shifted so its lowest column and row are 0. Depth-first with backtracking from a random
    start cell (the next one if none fits from there: a snake covers the grid from a corner)."""
    cells = [(c, r) for r in range(rows) for c in range(columns)]
    for start in draw.shuffled(cells):
        path = _walk(draw, start, rooms, columns, rows)
        if path is not None:
            c0, r0 = min(c for c, _ in path), min(r for _, r in path)
            return [(c - c0, r - r0) for c, r in path]
    raise ValueError(f"no self-avoiding route of {rooms} rooms on a {columns} x {rows} grid")


def _walk(draw: Draw, start: Cell, rooms: int, columns: int, rows: int) -> list[Cell] | None:
    path, used = [start], {start}
    options: list[list[Cell]] = [_next_cells(draw, start, used, columns, rows)]
    while len(path) < rooms:
        if not options[-1]:
            used.discard(path.pop())
            options.pop()
            if not path:
                return None
            continue
        cell = options[-1].pop()
        path.append(cell)
        used.add(cell)
        options.append(_next_cells(draw, cell, used, columns, rows))
    return path


def _next_cells(draw: Draw, cell: Cell, used: set[Cell], columns: int, rows: int) -> list[Cell]:
    nxt = [(cell[0] + dc, cell[1] + dr) for dc, dr in STEPS]
    return draw.shuffled([c for c in nxt if 0 <= c[0] < columns and 0 <= c[1] < rows
                          and c not in used])


def walls(cells: Sequence[Cell], size: float, outer: float, partition: float
          ) -> list[tuple[Point, Point, float]]:
    """(from, to, thickness) of every room edge, collinear neighbours of one thickness merged:
    edges between two rooms are partitions, the others outer walls."""
    occupied = set(cells)
    edges: dict[tuple[str, int, int], float] = {}  # ('h', row line, column) / ('v', col line, row)
    for c, r in cells:
        for key, other in ((("h", r, c), (c, r - 1)), (("h", r + 1, c), (c, r + 1)),
                           (("v", c, r), (c - 1, r)), (("v", c + 1, r), (c + 1, r))):
            edges[key] = partition if other in occupied else outer
    out = []
    for kind in ("h", "v"):
        for line in sorted({k[1] for k in edges if k[0] == kind}):
            along = sorted(k[2] for k in edges if k[0] == kind and k[1] == line)
            run: list[int] = []
            for pos in [*along, None]:
                thick = edges.get((kind, line, pos)) if pos is not None else None
                if run and (pos != run[-1] + 1 or thick != edges[(kind, line, run[-1])]):
                    a, b = run[0] * size, (run[-1] + 1) * size
                    t = edges[(kind, line, run[-1])]
                    ends = (((a, line * size), (b, line * size)) if kind == "h"
                            else ((line * size, a), (line * size, b)))
                    out.append((*ends, t))
                    run = []
                if pos is not None:
                    run.append(pos)
    return out


def doorway_point(draw: Draw, a: Cell, b: Cell, size: float, width: float, margin: float,
                  decimals: int) -> tuple[Point, bool]:
    """A random gap centre on the edge cells a and b share, the gap `margin` from its ends
    (the coordinate along the wall rounded), and whether that wall is vertical."""
    lo = margin + width / 2.0
    u = draw.uniform(lo, size - lo)
    if a[0] != b[0]:  # side by side: vertical edge
        return (max(a[0], b[0]) * size, round(a[1] * size + u, decimals)), True
    return (round(a[0] * size + u, decimals), max(a[1], b[1]) * size), False


@dataclass(frozen=True)
class Keepout:
    """Where a room's obstacles must not go: discs (centre, radius) and capsules (a, b, radius)."""

    discs: tuple[tuple[Point, float], ...]
    capsules: tuple[tuple[Point, Point, float], ...]


def obstacle(draw: Draw, cfg: dict[str, Any], x0: float, y0: float, size: float, inset: float
             ) -> dict[str, Any]:
    """One random box or cylinder inside the room square [x0, x0+size] x [y0, y0+size], at
    least `inset` from its wall centre lines (rounded as the file writes it)."""
    dec = cfg["decimals"]
    if draw.chance(cfg["box_probability"]):
        length = round(draw.uniform(*cfg["box_length"]), dec)
        width = round(draw.uniform(*cfg["box_width"]), dec)
        yaw = round(draw.uniform(0.0, 180.0), 1)
        c, s = abs(math.cos(math.radians(yaw))), abs(math.sin(math.radians(yaw)))
        hx, hy = (length * c + width * s) / 2.0, (length * s + width * c) / 2.0
        cx = round(draw.uniform(x0 + inset + hx, x0 + size - inset - hx), dec)
        cy = round(draw.uniform(y0 + inset + hy, y0 + size - inset - hy), dec)
        return {"type": "box", "center": [cx, cy], "size": [length, width], "yaw_deg": yaw}
    radius = round(draw.uniform(*cfg["cylinder_radius"]), dec)
    cx = round(draw.uniform(x0 + inset + radius, x0 + size - inset - radius), dec)
    cy = round(draw.uniform(y0 + inset + radius, y0 + size - inset - radius), dec)
    return {"type": "cylinder", "center": [cx, cy], "radius": radius}


def _polygon(ob: dict[str, Any], grow: float = 0.0) -> tuple[Point, ...]:
    return geo.box_corners(tuple(ob["center"]), ob["size"][0] + 2 * grow,
                           ob["size"][1] + 2 * grow, math.radians(ob["yaw_deg"]))


def _near_disc(ob: dict[str, Any], p: Point, radius: float) -> bool:
    if ob["type"] == "cylinder":
        return math.dist(ob["center"], p) < ob["radius"] + radius
    return geo.circle_polygon_overlap(p, radius, _polygon(ob))


def _near_capsule(ob: dict[str, Any], a: Point, b: Point, radius: float) -> bool:
    if ob["type"] == "cylinder":
        c = ob["center"]
        return float(geo.point_segment_distance(c[0], c[1], a, b)) < ob["radius"] + radius
    poly = _polygon(ob)
    if _near_disc(ob, a, radius) or _near_disc(ob, b, radius):
        return True
    return geo.convex_overlap(poly, geo.segment_rectangle(a, b, 2.0 * radius))


def _overlap(p: dict[str, Any], q: dict[str, Any], gap: float) -> bool:
    if p["type"] == "cylinder":
        return _near_disc(q, tuple(p["center"]), p["radius"] + gap)
    if q["type"] == "cylinder":
        return _near_disc(p, tuple(q["center"]), q["radius"] + gap)
    return geo.convex_overlap(_polygon(p, gap), _polygon(q))


def room_obstacles(draw: Draw, cfg: dict[str, Any], count: int, cell: Cell, size: float,
                   inset: float, keep: Keepout) -> list[dict[str, Any]] | None:
    """`count` obstacles for one room clear of `keep` and of each other, or None when one of
    them found no place in `placement_tries` draws."""
    x0, y0 = cell[0] * size, cell[1] * size
    out: list[dict[str, Any]] = []
    for _ in range(count):
        for _try in range(cfg["placement_tries"]):
            ob = obstacle(draw, cfg, x0, y0, size, inset)
            if any(_near_disc(ob, p, r) for p, r in keep.discs):
                continue
            if any(_near_capsule(ob, a, b, r) for a, b, r in keep.capsules):
                continue
            if any(_overlap(ob, other, cfg["obstacle_gap"]) for other in out):
                continue
            out.append(ob)
            break
        else:
            return None
    return out
