"""Solvability: a collision-free route for the robot through every doorway in order to the goal.

The robot is treated as a disc of its circumscribed radius (so it can turn anywhere on the route,
which makes the proof conservative). Obstacles are inflated by that radius on a grid; a
breadth-first search runs once per doorway, with the blocking lines of the doorways already passed
closed, to the nearest cell where the simulator would count the doorway as passed, and finally to
a cell from which the goal marker's blob exceeds the finish area.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from idiotypic_robot.sim import geometry as geo
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.world.model import (
    World,
    blocking_polygon,
    fully_passed,
    goal_finish_points,
    static_polygons,
)


@dataclass(frozen=True)
class Route:
    points: tuple[tuple[float, float], ...]  # cell centres from the start to the finish pose
    legs: tuple[int, ...]  # index into points where each doorway was passed
    finish_yaw: float


class _Grid:
    def __init__(self, world: World, res: float) -> None:
        xmin, ymin, xmax, ymax = world.bounds
        self.x0, self.y0, self.res = xmin, ymin, res
        self.nx = math.ceil((xmax - xmin) / res) + 1
        self.ny = math.ceil((ymax - ymin) / res) + 1
        self.xs = xmin + res * np.arange(self.nx)
        self.ys = ymin + res * np.arange(self.ny)

    def cell(self, x: float, y: float) -> tuple[int, int]:
        return (round((y - self.y0) / self.res), round((x - self.x0) / self.res))

    def centre(self, iy: int, ix: int) -> tuple[float, float]:
        return (float(self.xs[ix]), float(self.ys[iy]))

    def inflate(self, free: np.ndarray, poly, radius: float) -> None:
        """Mark cells within `radius` of a convex polygon as blocked."""
        px = [q[0] for q in poly]
        py = [q[1] for q in poly]
        i0 = max(0, int((min(px) - radius - self.x0) / self.res) - 1)
        i1 = min(self.nx, int((max(px) + radius - self.x0) / self.res) + 2)
        j0 = max(0, int((min(py) - radius - self.y0) / self.res) - 1)
        j1 = min(self.ny, int((max(py) + radius - self.y0) / self.res) + 2)
        if i0 >= i1 or j0 >= j1:
            return
        gx, gy = np.meshgrid(self.xs[i0:i1], self.ys[j0:j1])
        near = geo.points_in_polygon(gx, gy, poly)
        n = len(poly)
        for k in range(n):
            near |= geo.point_segment_distance(gx, gy, poly[k], poly[(k + 1) % n]) <= radius
        free[j0:j1, i0:i1] &= ~near

    def inflate_circle(self, free: np.ndarray, centre, radius: float) -> None:
        i0 = max(0, int((centre[0] - radius - self.x0) / self.res) - 1)
        i1 = min(self.nx, int((centre[0] + radius - self.x0) / self.res) + 2)
        j0 = max(0, int((centre[1] - radius - self.y0) / self.res) - 1)
        j1 = min(self.ny, int((centre[1] + radius - self.y0) / self.res) + 2)
        gx, gy = np.meshgrid(self.xs[i0:i1], self.ys[j0:j1])
        free[j0:j1, i0:i1] &= np.hypot(gx - centre[0], gy - centre[1]) > radius


def _bfs(free: np.ndarray, start: tuple[int, int], goal: np.ndarray
         ) -> list[tuple[int, int]] | None:
    """Shortest 8-connected path on `free` from start to any cell where goal is True."""
    ny, nx = free.shape
    if not free[start]:
        return None
    parent = {start: start}
    queue = deque([start])
    steps = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))
    while queue:
        cur = queue.popleft()
        if goal[cur]:
            path = [cur]
            while parent[path[-1]] != path[-1]:
                path.append(parent[path[-1]])
            return path[::-1]
        cy, cx = cur
        for dy, dx in steps:
            y, x = cy + dy, cx + dx
            if 0 <= y < ny and 0 <= x < nx and free[y, x] and (y, x) not in parent:
                # Diagonal moves must not cut a blocked corner.
                if dy and dx and not (free[cy + dy, cx] and free[cy, cx + dx]):
                    continue
                parent[(y, x)] = cur
                queue.append((y, x))
    return None


def plan_route(world: World, params: SimParams, resolution: float | None = None) -> Route | None:
    """A route for the robot disc from the start through each doorway in order to a finish pose,
    or None when the world cannot be solved."""
    route = _plan(world, params, resolution)
    return route if isinstance(route, Route) else None


def unsolved_leg(world: World, params: SimParams, resolution: float | None = None) -> int | None:
    """None if the world is solvable; else the first leg with no route: i < len(doorways) for
    doorway i, len(doorways) for the last room to a pose that sees the goal marker."""
    route = _plan(world, params, resolution)
    return None if isinstance(route, Route) else route


def _plan(world: World, params: SimParams, resolution: float | None) -> Route | int:
    """The route, or the index of the first leg that has none (see unsolved_leg)."""
    res = resolution if resolution is not None else params.plan_resolution
    grid = _Grid(world, res)
    radius = params.robot_radius
    free = np.ones((grid.ny, grid.nx), dtype=bool)
    for poly in static_polygons(world):
        grid.inflate(free, poly, radius)
    for cyl in world.cylinders:
        grid.inflate_circle(free, cyl.center, cyl.radius + radius)
    gx, gy = np.meshgrid(grid.xs, grid.ys)
    pos = grid.cell(world.start.x, world.start.y)
    points: list[tuple[float, float]] = []
    legs: list[int] = []
    for i, door in enumerate(world.doorways):
        room = world.room(door.to_room).polygon
        inside = geo.points_in_polygon(gx, gy, room)
        a, b = _gap(world, i)
        clear = geo.point_segment_distance(gx, gy, a, b) > radius + world.blocking_thickness / 2
        path = _bfs(free, pos, inside & clear & free)
        if path is None:
            return i
        points += [grid.centre(*c) for c in path[:-1]]
        pos = path[-1]
        if not fully_passed(world, i, *grid.centre(*pos), radius):
            return i
        legs.append(len(points))
        grid.inflate(free, blocking_polygon(world, i), radius)
    finish = goal_finish_points(world, params, step=res, origin=(grid.x0, grid.y0))
    target = np.zeros_like(free)
    yaw_of = {}
    for x, y, yaw in finish:
        c = grid.cell(x, y)
        if 0 <= c[0] < grid.ny and 0 <= c[1] < grid.nx:
            target[c] = True
            yaw_of[c] = yaw
    path = _bfs(free, pos, target & free)
    if path is None:
        return len(world.doorways)
    points += [grid.centre(*c) for c in path]
    return Route(tuple(points), tuple(legs), yaw_of[path[-1]])


def _gap(world: World, i: int):
    from idiotypic_robot.sim.world.model import doorway_geometry

    return doorway_geometry(world)[i].gap
