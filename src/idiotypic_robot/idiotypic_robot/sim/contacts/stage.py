"""Stage-like contacts: a motion step that would make the footprint overlap anything solid is
not taken (sim.yaml `contact_model: stage`).

Stage's position model integrates the commanded velocity into a candidate pose and tests the
body there; on a hit the model does not move, its velocity is zeroed and its stall flag is set.
Here every substep is such a candidate. A refused substep leaves the pose where it was, stops
the wheels and ends the tick's motion; the next tick ramps from rest, so the robot can turn or
reverse away at once. There is no sliding.

Cost (plain Python, no query per substep): a uniform grid gives the obstacles within reach of
the footprint this tick. The separating-axis gap between the footprint and an obstacle is a
lower bound on their distance, and no point of the footprint moves farther than the centre's
path plus the circumscribed radius times the rotation, so every substep whose motion since
the last tested pose stays below the gap is free without a test (conservative advancement):
a tick along a wall costs one or two tests per nearby obstacle, a push into a wall one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from idiotypic_robot.sim.geometry import Point, polygon_area
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.world import model as wmod
from idiotypic_robot.sim.world.model import World

GRID_CELL = 1.0  # m, obstacle grid cell (larger than any tick's reach beyond the robot)
PARALLEL = 1e-12  # |cross product| of unit normals below which two edges share an axis


class _Polygon:
    """A convex polygon: corners and its distinct edge axes with its extent along each."""

    __slots__ = ("axes", "corners")

    def __init__(self, poly: Sequence[Point]) -> None:
        pts = tuple(poly) if polygon_area(poly) > 0 else tuple(reversed(poly))
        self.corners = pts
        axes: list[tuple[float, float, float, float]] = []
        for i, (x1, y1) in enumerate(pts):
            x2, y2 = pts[(i + 1) % len(pts)]
            length = math.hypot(x2 - x1, y2 - y1)
            if length == 0.0:
                continue
            nx, ny = (y2 - y1) / length, (x1 - x2) / length
            if any(abs(nx * ay - ny * ax) < PARALLEL for ax, ay, _, _ in axes):
                continue  # the opposite edge of a parallelogram: same axis
            proj = [nx * x + ny * y for x, y in pts]
            axes.append((nx, ny, min(proj), max(proj)))
        self.axes = tuple(axes)

    def bounds(self) -> tuple[float, float, float, float]:
        xs, ys = [x for x, _ in self.corners], [y for _, y in self.corners]
        return min(xs), min(ys), max(xs), max(ys)


class Obstacles:
    """Solid convex polygons and circles, with the footprint's gap to them."""

    def __init__(self, half_length: float, half_width: float) -> None:
        self.hl, self.hw = half_length, half_width
        self._items: list[_Polygon | tuple[float, float, float]] = []
        self._grid: dict[tuple[int, int], list[int]] = {}

    def add_polygon(self, poly: Sequence[Point]) -> None:
        item = _Polygon(poly)
        self._insert(item, item.bounds())

    def add_circle(self, center: Point, radius: float) -> None:
        x, y = center
        self._insert((x, y, radius), (x - radius, y - radius, x + radius, y + radius))

    def _insert(self, item: _Polygon | tuple[float, float, float],
                box: tuple[float, float, float, float]) -> None:
        index = len(self._items)
        self._items.append(item)
        x0, y0, x1, y1 = (math.floor(v / GRID_CELL) for v in box)
        for i in range(x0, x1 + 1):
            for j in range(y0, y1 + 1):
                self._grid.setdefault((i, j), []).append(index)

    def near(self, x: float, y: float, reach: float) -> list[_Polygon | tuple[float, ...]]:
        """Every obstacle whose bounding box comes within `reach` (a box, not a disc) of (x, y)."""
        found: set[int] = set()
        grid = self._grid
        cell = GRID_CELL
        for i in range(math.floor((x - reach) / cell), math.floor((x + reach) / cell) + 1):
            for j in range(math.floor((y - reach) / cell), math.floor((y + reach) / cell) + 1):
                ids = grid.get((i, j))
                if ids:
                    found.update(ids)
        return [self._items[k] for k in sorted(found)]

    def gap(self, item: _Polygon | tuple[float, ...], x: float, y: float, c: float,
            s: float) -> float:
        """A lower bound on the distance from the footprint at (x, y, heading cos c, sin s) to
        `item`; negative exactly when they overlap (touching is 0, not an overlap)."""
        hl, hw = self.hl, self.hw
        if isinstance(item, tuple):  # circle: exact distance to the box in the robot frame
            cx, cy, r = item
            dx, dy = cx - x, cy - y
            lx, ly = abs(dx * c + dy * s), abs(dy * c - dx * s)
            gx, gy = lx - hl, ly - hw
            if gx > 0.0 or gy > 0.0:
                return math.hypot(max(gx, 0.0), max(gy, 0.0)) - r
            return max(gx, gy) - r
        umin = vmin = math.inf
        umax = vmax = -math.inf
        for qx, qy in item.corners:  # the footprint's own two axes
            dx, dy = qx - x, qy - y
            pu, pv = dx * c + dy * s, dy * c - dx * s
            umin, umax = min(umin, pu), max(umax, pu)
            vmin, vmax = min(vmin, pv), max(vmax, pv)
        best = max(umin - hl, -hl - umax, vmin - hw, -hw - vmax)
        for nx, ny, qmin, qmax in item.axes:  # the polygon's axes
            centre = x * nx + y * ny
            reach = hl * abs(nx * c + ny * s) + hw * abs(ny * c - nx * s)
            best = max(best, qmin - centre - reach, centre - reach - qmax)
        return best


def world_obstacles(world: World, params: SimParams) -> Obstacles:
    """Everything solid of `world` from the start (walls, boxes, the goal line, cylinders)."""
    obstacles = Obstacles(params.robot_length / 2.0, params.robot_width / 2.0)
    for poly in wmod.static_polygons(world):
        obstacles.add_polygon(poly)
    for cyl in world.cylinders:
        obstacles.add_circle(cyl.center, cyl.radius)
    return obstacles


class PlanarBase:
    """Pose and velocity of a robot base that starts at rest at the world's start pose."""

    _x: float
    _y: float
    _a: float
    _v: float
    _w: float

    def _start(self, world: World) -> None:
        self._x, self._y = world.start.x, world.start.y
        self._a = math.radians(world.start.yaw_deg)
        self._v = self._w = 0.0

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, yaw) with yaw unwrapped."""
        return self._x, self._y, self._a

    @property
    def velocity(self) -> tuple[float, float]:
        """(forward m/s, yaw rate rad/s); zero after a refused or blocked step."""
        return self._v, self._w


class StageContacts(PlanarBase):
    """The robot base under Stage-like contacts: pose, wheel speeds and the stall flag."""

    def __init__(self, world: World, params: SimParams) -> None:
        self.params = params
        self._obstacles = world_obstacles(world, params)
        self._start(world)
        self._radius = params.robot_radius

    def add_polygon(self, poly: Sequence[Point]) -> None:
        self._obstacles.add_polygon(poly)

    def step(self, v: float, w: float, dv: float, dw: float) -> bool:
        """One control tick towards command (v, w), wheel changes limited to dv, dw per
        substep; True if a substep was refused (the stall flag)."""
        p = self.params
        dt = p.substep_dt
        x, y, a = self._x, self._y, self._a
        vk, wk = self._v, self._w
        poses: list[tuple[float, float, float]] = []
        sweep: list[float] = []  # bound on any footprint point's motion since the tick began
        moved = 0.0
        for _ in range(p.substeps):
            vk += min(max(v - vk, -dv), dv)
            wk += min(max(w - wk, -dw), dw)
            heading = a + wk * dt / 2.0
            x += vk * dt * math.cos(heading)
            y += vk * dt * math.sin(heading)
            a += wk * dt
            moved += (abs(vk) + self._radius * abs(wk)) * dt
            poses.append((x, y, a))
            sweep.append(moved)
        refused = self._first_refused(poses, sweep) if moved > 0.0 else None
        if refused is None:
            self._x, self._y, self._a = x, y, a
            self._v, self._w = vk, wk
            return False
        if refused > 0:
            self._x, self._y, self._a = poses[refused - 1]
        self._v = self._w = 0.0
        return True

    def _first_refused(self, poses: list[tuple[float, float, float]],
                       sweep: list[float]) -> int | None:
        """The first substep whose footprint would overlap an obstacle, or None."""
        obstacles = self._obstacles
        x0, y0, a0 = self._x, self._y, self._a
        c0, s0 = math.cos(a0), math.sin(a0)
        first = len(poses)  # the earliest refused substep over every obstacle so far
        for item in obstacles.near(x0, y0, self._radius + sweep[-1]):
            tested, gap = -1, obstacles.gap(item, x0, y0, c0, s0)  # the start pose is free
            k = 0
            while k < first:
                base = sweep[tested] if tested >= 0 else 0.0
                while k < first and sweep[k] - base < gap:
                    k += 1  # cannot have reached it yet
                if k == first:
                    break
                x, y, a = poses[k]
                gap = obstacles.gap(item, x, y, math.cos(a), math.sin(a))
                if gap < 0.0:
                    first = k
                    break
                tested = k
                k += 1
        return first if first < len(poses) else None
