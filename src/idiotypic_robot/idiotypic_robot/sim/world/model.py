"""The world model: a world's parts as frozen dataclasses and the geometry derived from them.

A `World` is a frozen, hashable description in world coordinates (metres, degrees for angles as
written in the file). Derived geometry (walls cut at the doorways, the blocking rectangles, the
static polygons the physics and the laser use, the poses that finish a run) comes from the
functions below, so a mirrored world is simply the reflected description. Reading and writing
world files is sim/world/files.py (format in worlds/README.md); mirroring is sim/world/mirror.py
(`python -m idiotypic_robot.sim.world.make_mirror IN.yaml OUT.yaml` writes a mirror image).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import Protocol

import numpy as np

from idiotypic_robot.errors import InputError
from idiotypic_robot.sim import geometry as geo
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.sensors.raycast import RayGeometry

Point = tuple[float, float]
MARKER_GAP = 0.01  # m between a wall face and the marker mounted on it


# Stage 2.0.1's default raster cell (world.c STG_DEFAULT_RESOLUTION, 0.02 m): a world file
# without `resolution` gets it.
STAGE_RESOLUTION = 0.02

@dataclass(frozen=True, slots=True)
class Wall:
    start: Point
    end: Point
    thickness: float


@dataclass(frozen=True, slots=True)
class Box:
    center: Point
    length: float  # along yaw
    width: float
    yaw_deg: float


@dataclass(frozen=True, slots=True)
class Cylinder:
    center: Point
    radius: float


@dataclass(frozen=True, slots=True)
class Marker:
    position: Point  # floor position of the face centre
    height: float  # centre height above the floor
    size: float  # side of the square
    facing_deg: float  # direction the coloured face looks
    color: str
    color_value: int  # 0xRRGGBB


@dataclass(frozen=True, slots=True)
class Room:
    name: str
    polygon: tuple[Point, ...]


@dataclass(frozen=True, slots=True)
class Doorway:
    from_room: str
    to_room: str
    at: Point  # centre of the gap, on a wall's centre line
    width: float
    marker: Marker


@dataclass(frozen=True, slots=True)
class Goal:
    line: tuple[Point, Point]  # the final line: a thin solid board carrying the goal marker
    thickness: float
    marker: Marker


@dataclass(frozen=True, slots=True)
class Pose:
    x: float
    y: float
    yaw_deg: float


@dataclass(frozen=True, slots=True)
class World:
    name: str
    finish_area: float  # px; the run ends when the goal marker's blob is larger
    blocking_thickness: float
    walls: tuple[Wall, ...]
    boxes: tuple[Box, ...]
    cylinders: tuple[Cylinder, ...]
    rooms: tuple[Room, ...]
    doorways: tuple[Doorway, ...]
    start: Pose
    goal: Goal
    source: str = field(default="", compare=False)
    # m, side of the cells of Stage's occupancy raster (world file `resolution`)
    resolution: float = STAGE_RESOLUTION

    def room(self, name: str) -> Room:
        for room in self.rooms:
            if room.name == name:
                return room
        raise KeyError(name)

    @property
    def room_order(self) -> tuple[str, ...]:
        """Rooms in the order the robot passes them: start room, then each doorway's target."""
        return (self.doorways[0].from_room, *(d.to_room for d in self.doorways))

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """xmin, ymin, xmax, ymax of the walls (outer faces included)."""
        pts = [c for w in self.walls for c in geo.segment_rectangle(w.start, w.end, w.thickness)]
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        return min(xs), min(ys), max(xs), max(ys)


# ---- derived geometry ---------------------------------------------------------------------

def unit(a: Point, b: Point) -> Point:
    length = math.dist(a, b)
    return (b[0] - a[0]) / length, (b[1] - a[1]) / length


def on_wall(wall: Wall, p: Point) -> bool:
    return geo.point_segment_distance(p[0], p[1], wall.start, wall.end) < 1e-6


def wall_of(world: World, at: Point, key: str, source: str) -> Wall:
    for wall in world.walls:
        if on_wall(wall, at):
            return wall
    raise InputError(f"{source}: key '{key}': doorway centre {list(at)} is not on any wall's "
                     f"centre line")


def from_side(world: World, door: Doorway, n: Point, thickness: float, index: int) -> Point:
    """Which of the wall's two normals points into the doorway's from-room."""
    off = thickness / 2.0 + 0.05
    for sx, sy in (n, (-n[0], -n[1])):
        into_from = (door.at[0] + sx * off, door.at[1] + sy * off)
        into_to = (door.at[0] - sx * off, door.at[1] - sy * off)
        if (geo.point_in_polygon(*into_from, world.room(door.from_room).polygon)
                and geo.point_in_polygon(*into_to, world.room(door.to_room).polygon)):
            return (sx, sy)
    raise InputError(f"{world.source}: key 'doorways[{index}].at': doorway at {list(door.at)} "
                     f"does not join rooms {door.from_room!r} and {door.to_room!r}")



@dataclass(frozen=True, slots=True)
class DoorGeometry:
    gap: tuple[Point, Point]  # the opening on the wall's centre line
    normal: Point  # unit normal pointing into the doorway's from-room
    wall_thickness: float


@cache
def doorway_geometry(world: World) -> tuple[DoorGeometry, ...]:
    out = []
    for i, door in enumerate(world.doorways):
        wall = wall_of(world, door.at, f"doorways[{i}].at", world.source)
        ux, uy = unit(wall.start, wall.end)
        h = door.width / 2.0
        a = (door.at[0] - ux * h, door.at[1] - uy * h)
        b = (door.at[0] + ux * h, door.at[1] + uy * h)
        normal = from_side(world, door, (-uy, ux), wall.thickness, i)
        out.append(DoorGeometry((a, b), normal, wall.thickness))
    return tuple(out)


@cache
def wall_pieces(world: World) -> tuple[Wall, ...]:
    """The walls with every doorway's gap cut out."""
    doorway_geometry(world)  # raises on a doorway that joins the wrong rooms
    pieces = []
    for wall in world.walls:
        length = math.dist(wall.start, wall.end)
        ux, uy = unit(wall.start, wall.end)
        cuts = []
        for door in world.doorways:
            if on_wall(wall, door.at):
                s = (door.at[0] - wall.start[0]) * ux + (door.at[1] - wall.start[1]) * uy
                cuts.append((s - door.width / 2.0, s + door.width / 2.0))
        cuts.sort()
        pos = 0.0
        for c0, c1 in [*cuts, (length, length)]:
            if c0 - pos > 1e-9:
                pieces.append(Wall((wall.start[0] + ux * pos, wall.start[1] + uy * pos),
                                   (wall.start[0] + ux * c0, wall.start[1] + uy * c0),
                                   wall.thickness))
            pos = max(pos, c1)
    return tuple(pieces)


@cache
def static_polygons(world: World) -> tuple[tuple[geo.Point, ...], ...]:
    """Convex polygons of everything solid from the start: wall pieces, boxes, the goal board."""
    polys = [geo.segment_rectangle(w.start, w.end, w.thickness) for w in wall_pieces(world)]
    polys += [geo.box_corners(b.center, b.length, b.width, math.radians(b.yaw_deg))
              for b in world.boxes]
    polys.append(geo.segment_rectangle(*world.goal.line, world.goal.thickness))
    return tuple(polys)


def goal_face(world: World) -> Marker:
    """The goal line's coloured face as one wide marker: the whole line, on the side (and in the
    colour) of the goal marker. Stage's blob finder (camera_model stage) sees this face; the
    pinhole camera sees the goal marker square."""
    (ax, ay), (bx, by) = world.goal.line
    m = world.goal.marker
    return Marker(m.position, m.height, math.hypot(bx - ax, by - ay), m.facing_deg, m.color,
                  m.color_value)


def route_left(world: World, x: float, y: float, passed: int) -> float:
    """Length (m) of the route still ahead of a robot at (x, y) that has passed `passed`
    doorways: straight legs through the centre of each doorway not yet passed, then to the
    nearest point of the goal line. A progress measure (it ignores obstacles)."""
    legs: list[Point] = [(x, y), *(d.at for d in world.doorways[passed:])]
    total = sum(math.dist(a, b) for a, b in itertools.pairwise(legs))
    (ax, ay), (bx, by) = world.goal.line
    ex, ey = legs[-1]
    return total + float(geo.point_segment_distance(ex, ey, (ax, ay), (bx, by)))


def route_length(world: World) -> float:
    """route_left from the start pose: the whole route (m)."""
    return route_left(world, world.start.x, world.start.y, 0)


def blocking_polygon(world: World, index: int) -> tuple[geo.Point, ...]:
    """Rectangle closing doorway `index` once the robot has passed it."""
    a, b = doorway_geometry(world)[index].gap
    return geo.segment_rectangle(a, b, world.blocking_thickness)


def fully_passed(world: World, index: int, x: float, y: float, robot_radius: float) -> bool:
    """The robot centred at (x, y) is in the doorway's to-room and clear of its blocking line."""
    door = world.doorways[index]
    if not geo.point_in_polygon(x, y, world.room(door.to_room).polygon):
        return False
    a, b = doorway_geometry(world)[index].gap
    return geo.point_segment_distance(x, y, a, b) > robot_radius + world.blocking_thickness / 2.0


class Obstacles(Protocol):
    """What the world's obstacles are drawn into (RayGeometry, contacts.raster.Raster)."""

    def add_polygon(self, poly: Sequence[Point]) -> None: ...

    def add_circle(self, center: Point, radius: float) -> None: ...


def add_obstacles(target: Obstacles, world: World, closed: int = 0) -> None:
    """Every solid thing of `world` into `target`: walls, boxes and the goal board as
    polygons, cylinders as circles, and the lines of the first `closed` doorways."""
    for poly in static_polygons(world):
        target.add_polygon(poly)
    for cyl in world.cylinders:
        target.add_circle(cyl.center, cyl.radius)
    for i in range(closed):
        target.add_polygon(blocking_polygon(world, i))


def build_ray_geometry(world: World, closed: int = 0) -> RayGeometry:
    """Laser/camera geometry with the first `closed` doorways blocked."""
    g = RayGeometry()
    add_obstacles(g, world, closed)
    return g


def clearance(world: World, xs: np.ndarray, ys: np.ndarray, closed: int = 0) -> np.ndarray:
    """Distance from each point to the nearest solid thing (0 inside a solid)."""
    xs = np.asarray(xs, dtype=float)
    ys = np.asarray(ys, dtype=float)
    best = np.full(xs.shape, np.inf)
    polys = list(static_polygons(world)) + [blocking_polygon(world, i) for i in range(closed)]
    for poly in polys:
        n = len(poly)
        for i in range(n):
            best = np.minimum(best, geo.point_segment_distance(xs, ys, poly[i], poly[(i + 1) % n]))
        best[geo.points_in_polygon(xs, ys, poly)] = 0.0
    for cyl in world.cylinders:
        d = np.hypot(xs - cyl.center[0], ys - cyl.center[1]) - cyl.radius
        best = np.minimum(best, np.maximum(d, 0.0))
    return best


def goal_finish_points(world: World, params: SimParams, step: float | None = None,
                       origin: Point = (0.0, 0.0), first: bool = False
                       ) -> list[tuple[float, float, float]]:
    """Poses (x, y, yaw) on the grid origin + k*step in the last room, clear of everything by the
    robot radius, facing the goal (the marker for the pinhole camera, square on to the line for
    Stage's blob finder), from which its blob exceeds finish_area (all doorways closed).
    `first`: stop at the first such pose (enough to prove there is one)."""
    from idiotypic_robot.sim.sensors.camera import max_finish_distance, project_marker

    step = step if step is not None else 2.0 * params.plan_resolution
    if params.camera_model == "stage":
        return _stage_finish_points(world, params, step, origin, first)
    m = world.goal.marker
    reach = max_finish_distance(m, params, world.finish_area)
    mx, my = m.position
    kx = np.arange(math.floor((mx - reach - origin[0]) / step),
                   math.ceil((mx + reach - origin[0]) / step) + 1)
    ky = np.arange(math.floor((my - reach - origin[1]) / step),
                   math.ceil((my + reach - origin[1]) / step) + 1)
    gx, gy = np.meshgrid(origin[0] + kx * step, origin[1] + ky * step)
    gx, gy = gx.ravel(), gy.ravel()
    phi = math.radians(m.facing_deg)
    front = ((gx - mx) * math.cos(phi) + (gy - my) * math.sin(phi) > 0) & (
        np.hypot(gx - mx, gy - my) <= reach)
    gx, gy, rays = _free_in_last_room(world, params, gx[front], gy[front])
    out = []
    for x, y in zip(gx.tolist(), gy.tolist(), strict=True):
        yaw = math.atan2(my - y, mx - x)
        cx, cy = x + params.camera_x * math.cos(yaw), y + params.camera_x * math.sin(yaw)
        blob = project_marker(m, cx, cy, yaw, params, rays)
        if blob is not None and blob.area > world.finish_area:
            out.append((x, y, yaw))
            if first:
                break
    return out


def _free_in_last_room(world: World, params: SimParams, gx: np.ndarray, gy: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, RayGeometry]:
    """The candidate finish points inside the last room and clear of everything by the robot
    radius (every doorway closed), and the ray geometry with every doorway closed."""
    inside = geo.points_in_polygon(gx, gy, world.room(world.room_order[-1]).polygon)
    gx, gy = gx[inside], gy[inside]
    closed = len(world.doorways)
    ok = clearance(world, gx, gy, closed) > params.robot_radius
    return gx[ok], gy[ok], build_ray_geometry(world, closed)


def _stage_finish_points(world: World, params: SimParams, step: float, origin: Point,
                         first: bool) -> list[tuple[float, float, float]]:
    """goal_finish_points for camera_model stage: poses facing the goal line square on, within
    the range at which a blob can exceed finish_area, whose blob of the line does."""
    from idiotypic_robot.sim.sensors import blobfinder

    face = goal_face(world)
    faces = blobfinder.face_segments([face])
    x1, y1, x2, y2, nx, ny = faces[0]
    reach = blobfinder.max_finish_range(params, world.finish_area)
    xs = (x1, x2, x1 + nx * reach, x2 + nx * reach)
    ys = (y1, y2, y1 + ny * reach, y2 + ny * reach)
    kx = np.arange(math.floor((min(xs) - origin[0]) / step), math.ceil((max(xs) - origin[0])
                                                                        / step) + 1)
    ky = np.arange(math.floor((min(ys) - origin[1]) / step), math.ceil((max(ys) - origin[1])
                                                                        / step) + 1)
    gx, gy = np.meshgrid(origin[0] + kx * step, origin[1] + ky * step)
    gx, gy = gx.ravel(), gy.ravel()
    depth = (gx - x1) * nx + (gy - y1) * ny
    along = ((gx - x1) * (x2 - x1) + (gy - y1) * (y2 - y1)) / face.size ** 2
    keep = (depth > 0.0) & (depth <= reach) & (along >= 0.0) & (along <= 1.0)
    gx, gy, rays = _free_in_last_room(world, params, gx[keep], gy[keep])
    yaw = math.atan2(-ny, -nx)
    c, s = math.cos(yaw), math.sin(yaw)
    colors = (face.color_value,)
    out = []
    for x, y in zip(gx.tolist(), gy.tolist(), strict=True):
        cam = (x + params.camera_x * c, y + params.camera_x * s, yaw)
        hit, dist = blobfinder.column_hits(cam, params, rays, faces)
        blobs = blobfinder.blobs_from_columns(hit, dist, colors, params)
        if any(b.area > world.finish_area for b, _ in blobs):
            out.append((x, y, yaw))
            if first:
                break
    return out


