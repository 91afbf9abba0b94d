"""The robot base as Stage 2.0.1's position model moves it, against the exact polygons
(sim.yaml `contact_model: stage-2.0.1-exact`; stage-2.0.1 is the same on Stage's raster,
stage201_raster.py).

Read from Stage 2.0.1 (src/model.c, src/model_position.c): in velocity mode the command is
the velocity, unclamped and with no acceleration limit. Each update is one explicit Euler step
of the update interval in the robot frame, with the heading from before the step:
x += v cos(a) dt, y += v sin(a) dt, a += w dt. Only the new pose is tested against the world.
If the body would overlap anything, the move is undone and redone in sub-steps of a fifth of
the interval until one collides; the last free sub-step's pose is kept, the velocity is zeroed
and the stall flag is set. A free move clears the flag; with a zero command nothing moves and
the flag keeps its value.

The body is the footprint polygon of sim.yaml (pioneer2dx: Stage's 8-point outline scaled to
0.44 x 0.33 m and shifted 0.04 m back from the rotation centre). One update per control tick
(sim.yaml substeps: 1 gives Stage's 100 ms interval).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from idiotypic_robot.sim.contacts.stage import PlanarBase, world_obstacles
from idiotypic_robot.sim.geometry import Point, point_in_polygon
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.world.model import World

CREEP_STEPS = 5  # Stage redoes a colliding move in sub-steps of interval / 5
CELL = 0.5  # m, cells of the candidate cache
CELL_REACH = 1.0  # m, reach the cache's candidate lists cover (a tick's reach is ~0.5 m)


class Stage201Contacts(PlanarBase):
    """Pose, velocity and stall flag of Stage 2.0.1's position model."""

    limits = False  # commands run as given: the simulator neither clamps nor ramps them

    def __init__(self, world: World, params: SimParams) -> None:
        self.params = params
        self._foot = params.footprint
        self._radius = params.robot_radius
        self._obstacles = world_obstacles(world, params)
        self._start(world)
        self._stall = False
        self.refused = False  # the last tick's move was refused (a step redone by creeping)
        self._boxes: dict[int, tuple[float, float, float, float]] = {}
        self._axes = _axes(self._foot)
        self._cells: dict[tuple[int, int], list] = {}  # (item, its box or None: a circle)

    def add_polygon(self, poly: Sequence[Point]) -> None:
        self._obstacles.add_polygon(poly)
        self._cells.clear()

    def _near(self, x: float, y: float, reach: float) -> list:
        """The obstacles whose boxes come within `reach` of (x, y), each with its bounding box
        (None for a circle): at most CELL_REACH from a cached list per CELL square (a superset:
        every one is tested exactly), else the grid. A point of the square is at most CELL / 2
        from its centre along each axis, so the centre's list within CELL_REACH holds every
        box within CELL_REACH - CELL / 2 of it."""
        if reach > CELL_REACH - CELL / 2.0:
            return self._entries(self._obstacles.near(x, y, reach))
        i, j = math.floor(x / CELL), math.floor(y / CELL)
        found = self._cells.get((i, j))
        if found is None:
            cx, cy = (i + 0.5) * CELL, (j + 0.5) * CELL
            found = self._cells[(i, j)] = self._entries(self._obstacles.near(cx, cy, CELL_REACH))
        return found

    def _entries(self, items: list) -> list:
        return [(item, None if isinstance(item, tuple) else self._bounds(item)) for item in items]

    def step(self, v: float, w: float, dv: float = 0.0, dw: float = 0.0) -> bool:
        """One control tick at velocity (v, w) (dv, dw unused: no ramp); the stall flag."""
        p = self.params
        dt = p.substep_dt
        self.refused = False
        for _ in range(p.substeps):
            if v == 0.0 and w == 0.0:
                self._v = self._w = 0.0
                continue  # Stage moves nothing and leaves the stall flag as it was
            x, y, a = _euler(self._x, self._y, self._a, v, w, dt)
            reach = abs(v) * dt + self._radius * (1.0 + abs(w) * dt)
            if not self._collides(x, y, a, reach):
                self._x, self._y, self._a = x, y, a
                self._v, self._w, self._stall = v, w, False
                continue
            x, y, a = self._x, self._y, self._a
            for _ in range(CREEP_STEPS):
                nx, ny, na = _euler(x, y, a, v, w, dt / CREEP_STEPS)
                if self._collides(nx, ny, na, reach):
                    break
                x, y, a = nx, ny, na
            self._x, self._y, self._a = x, y, a
            self._v = self._w = 0.0
            self._stall = self.refused = True
        return self._stall

    def _collides(self, x: float, y: float, a: float, reach: float) -> bool:
        """Whether the body at (x, y, a) overlaps any obstacle (touching is no overlap)."""
        near = self._near(x, y, reach)
        if not near:
            return False
        c, s = math.cos(a), math.sin(a)
        body: tuple[Point, ...] | None = None
        r = self._radius
        for item, box in near:
            if box is None:  # a circle
                cx, cy, cr = item
                if math.hypot(cx - x, cy - y) >= cr + r:
                    continue
                body = body or self._body(x, y, c, s)
                if _disc_overlaps(cx, cy, cr, body):
                    return True
                continue
            x0, y0, x1, y1 = box  # the distance from the centre to the box
            if math.hypot(max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1)) >= r:
                continue
            body = body or self._body(x, y, c, s)
            if self._overlaps(body, item, x, y, c, s):
                return True
        return False

    def _overlaps(self, body: tuple[Point, ...], item: object, x: float, y: float, c: float,
                  s: float) -> bool:
        """Separating-axis test of the body at (x, y, cos c, sin s) and a convex obstacle
        (touching is no overlap): the obstacle's axes with their stored extents, then the
        body's own axes with its extents along them, which turning does not change."""
        for nx, ny, qmin, qmax in item.axes:  # type: ignore[attr-defined]
            lo, hi = _extent(body, nx, ny)
            if hi <= qmin or qmax <= lo:
                return False
        corners = item.corners  # type: ignore[attr-defined]
        for ux, uy, bmin, bmax in self._axes:
            ax, ay = c * ux - s * uy, s * ux + c * uy
            centre = ax * x + ay * y
            lo, hi = _extent(corners, ax, ay)
            if centre + bmax <= lo or hi <= centre + bmin:
                return False
        return True

    def _bounds(self, item: object) -> tuple[float, float, float, float]:
        box = self._boxes.get(id(item))
        if box is None:
            box = self._boxes[id(item)] = item.bounds()  # type: ignore[attr-defined]
        return box

    def _body(self, x: float, y: float, c: float, s: float) -> tuple[Point, ...]:
        return tuple((x + c * px - s * py, y + s * px + c * py) for px, py in self._foot)


def _extent(points: Sequence[Point], ax: float, ay: float) -> tuple[float, float]:
    """Smallest and largest projection of the points on the axis (ax, ay)."""
    lo = hi = points[0][0] * ax + points[0][1] * ay
    for px, py in points[1:]:
        d = px * ax + py * ay
        if d < lo:
            lo = d
        elif d > hi:
            hi = d
    return lo, hi


def _axes(poly: Sequence[Point]) -> tuple[tuple[float, float, float, float], ...]:
    """The polygon's distinct edge normals (unit) with its extent along each."""
    out: list[tuple[float, float, float, float]] = []
    n = len(poly)
    for i in range(n):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % n]
        length = math.hypot(x2 - x1, y2 - y1)
        if length == 0.0:
            continue
        ux, uy = (y2 - y1) / length, (x1 - x2) / length
        if any(abs(ux * ay - uy * ax) < 1e-12 for ax, ay, _, _ in out):
            continue
        proj = [ux * px + uy * py for px, py in poly]
        out.append((ux, uy, min(proj), max(proj)))
    return tuple(out)


def _euler(x: float, y: float, a: float, v: float, w: float, dt: float
           ) -> tuple[float, float, float]:
    return x + v * math.cos(a) * dt, y + v * math.sin(a) * dt, a + w * dt


def _disc_overlaps(cx: float, cy: float, r: float, poly: Sequence[Point]) -> bool:
    """A disc and a convex polygon overlap (scalar arithmetic: called in the motion loop)."""
    if point_in_polygon(cx, cy, poly):
        return True
    n = len(poly)
    for i in range(n):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % n]
        dx, dy = x2 - x1, y2 - y1
        t = min(1.0, max(0.0, ((cx - x1) * dx + (cy - y1) * dy) / (dx * dx + dy * dy)))
        if math.hypot(cx - x1 - t * dx, cy - y1 - t * dy) < r:
            return True
    return False
