"""World files: load and validate them (format in worlds/README.md), and write them.

`load_world` reads a file and proves it solvable (sim/world/solvability.py); `parse_world`
validates a parsed document key by key, every problem an InputError naming file, key and value;
`write_world` writes the fully explicit document that re-loads to an equal World.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import yaml

from idiotypic_robot.core.files import limits
from idiotypic_robot.errors import InputError
from idiotypic_robot.params.files import decode_text, parse_yaml
from idiotypic_robot.sim import derived
from idiotypic_robot.sim import geometry as geo
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.world import solvability
from idiotypic_robot.sim.world.model import (
    MARKER_GAP,
    STAGE_RESOLUTION,
    Box,
    Cylinder,
    Doorway,
    Goal,
    Marker,
    Point,
    Pose,
    Room,
    Wall,
    World,
    from_side,
    goal_finish_points,
    static_polygons,
    unit,
    wall_of,
    wall_pieces,
)
from idiotypic_robot.sim.world.scale import scaled_document

TOP_KEYS = {"name", "finish_area", "doorway_width", "blocking_thickness", "marker_defaults",
            "walls", "obstacles", "rooms", "doorways", "start", "goal", "scale", "obstacle_scale",
            "resolution"}
OPTIONAL_TOP = {"obstacles", "scale", "obstacle_scale", "resolution"}


_LOADED: dict[tuple[str, str], World] = {}  # (path, proof key) -> World, this process
_LOADED_MAX = 32
WORLD_KIND, WORLD_VERSION = "world", 1  # the validated World in sim/derived.py's cache


def load_world(path: str | Path, params: SimParams | None = None) -> World:
    """Read and validate a world file, and prove it solvable (sim/world/solvability.py). Both are
    cached per file content (sim/derived.py). Every problem is an InputError naming file, key
    and value."""
    path = Path(path)
    params = params if params is not None else SimParams.from_yaml()
    limit = limits()["world_file_bytes"]
    try:
        size = path.stat().st_size
        if size > limit:
            raise InputError(f"{path}: world file of {size} bytes is above the limit of {limit} "
                             "bytes (config/limits.yaml)")
        data = path.read_bytes()
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, expected a world file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read world file: {exc.strerror}") from None
    key = (str(path), solvability.proof_key(data, params))
    if key in _LOADED:
        return _LOADED[key]
    world = _validated(data, str(path), params)
    leg = solvability.unsolved_leg_cached(world, data, params)
    if leg is not None:
        raise _unsolvable(world, leg, params)
    if len(_LOADED) >= _LOADED_MAX:
        _LOADED.pop(next(iter(_LOADED)))
    _LOADED[key] = world
    return world


def _validated(data: bytes, source: str, params: SimParams) -> World:
    """`parse_world` of the file's text; the World stored for the same bytes, parameters and
    code when they were validated before (equal, `source` aside, which is set to this file)."""
    def parse() -> World:
        return parse_world(parse_yaml(decode_text(data, source), source), source, params)

    key = derived.content_key(WORLD_KIND, WORLD_VERSION, data, params)
    world = derived.derived(WORLD_KIND, key, parse)
    return world if world.source == source else replace(world, source=source)


def _unsolvable(world: World, leg: int, params: SimParams) -> InputError:
    disc = f"the robot's {2 * params.robot_radius:.3f} m turning disc"
    if leg < len(world.doorways):
        d = world.doorways[leg]
        return InputError(
            f"{world.source}: key 'doorways[{leg}]': the world cannot be solved: no "
            f"collision-free route for {disc} through doorway {leg} ({d.from_room} -> "
            f"{d.to_room} at {list(d.at)}, {d.width} m wide)")
    return InputError(
        f"{world.source}: key 'goal': the world cannot be solved: no collision-free route for "
        f"{disc} from doorway {len(world.doorways) - 1} to a pose that sees the goal marker "
        f"above {world.finish_area} px")


def parse_world(doc: Any, source: str = "<world>", params: SimParams | None = None) -> World:
    """Validate a world document (the YAML already parsed) and build the World."""
    params = params if params is not None else SimParams.from_yaml()
    p = _Parser(source, params)
    world = p.world(doc)
    _validate(world, params, p)
    return world


class _Parser:
    def __init__(self, source: str, params: SimParams) -> None:
        self.source = source
        self.params = params

    def fail(self, key: str, msg: str) -> InputError:
        return InputError(f"{self.source}: key '{key}': {msg}")

    def mapping(self, value: Any, key: str, required: set[str], optional: set[str] = frozenset()
                ) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, f"must be a mapping, got {value!r}")
        for k in value:
            if k not in required and k not in optional:
                raise self.fail(f"{key}.{k}" if key else str(k), "unknown key")
        for k in sorted(required):
            if k not in value:
                raise self.fail(f"{key}.{k}" if key else k, "missing")
        return value

    def number(self, value: Any, key: str, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
                value):
            raise self.fail(key, f"must be a number, got {value!r}")
        if positive and value <= 0:
            raise self.fail(key, f"must be > 0, got {value!r}")
        return float(value)

    def point(self, value: Any, key: str) -> Point:
        if not isinstance(value, list | tuple) or len(value) != 2:
            raise self.fail(key, f"must be a point [x, y], got {value!r}")
        return (self.number(value[0], f"{key}[0]"), self.number(value[1], f"{key}[1]"))

    def items(self, value: Any, key: str, allow_empty: bool = False) -> list[Any]:
        if not isinstance(value, list) or (not value and not allow_empty):
            raise self.fail(key, f"must be a non-empty list, got {value!r}")
        return value

    def world(self, doc: Any) -> World:
        d = self.mapping(doc, "", TOP_KEYS - OPTIONAL_TOP, OPTIONAL_TOP)
        scale = self.number(d.get("scale", 1.0), "scale", positive=True)
        ob_scale = self.number(d.get("obstacle_scale", 1.0), "obstacle_scale", positive=True)
        if scale != 1.0 or ob_scale != 1.0:
            d = scaled_document(d, scale, ob_scale)
        name = d["name"]
        if not isinstance(name, str) or not name:
            raise self.fail("name", f"must be a non-empty string, got {name!r}")
        finish = self.number(d["finish_area"], "finish_area", positive=True)
        door_width = self.number(d["doorway_width"], "doorway_width", positive=True)
        block = self.number(d["blocking_thickness"], "blocking_thickness", positive=True)
        mdef = self.mapping(d["marker_defaults"], "marker_defaults", {"size", "height", "color"})
        walls = tuple(self.wall(w, f"walls[{i}]")
                      for i, w in enumerate(self.items(d["walls"], "walls")))
        boxes: list[Box] = []
        cylinders: list[Cylinder] = []
        for i, ob in enumerate(self.items(d.get("obstacles", []), "obstacles", allow_empty=True)):
            shape = self.obstacle(ob, f"obstacles[{i}]")
            (boxes if isinstance(shape, Box) else cylinders).append(shape)
        rooms = tuple(self.room(r, f"rooms[{i}]")
                      for i, r in enumerate(self.items(d["rooms"], "rooms")))
        names = [r.name for r in rooms]
        for i, n in enumerate(names):
            if n in names[:i]:
                raise self.fail(f"rooms[{i}].name", f"duplicate room name {n!r}")
        raw_doors = self.items(d["doorways"], "doorways")
        start = self.pose(d["start"], "start")
        # Walls must be known before doorway markers can be placed.
        proto = World(name, finish, block, walls, tuple(boxes), tuple(cylinders), rooms, (),
                      start, Goal(((0.0, 0.0), (1.0, 0.0)), 0.01, _NO_MARKER), self.source)
        doors = []
        for i, raw in enumerate(raw_doors):
            doors.append(self.doorway(raw, i, proto, mdef, door_width, names))
            proto = replace(proto, doorways=tuple(doors))
        goal = self.goal(d["goal"], "goal", proto, mdef)
        resolution = self.number(d.get("resolution", STAGE_RESOLUTION), "resolution",
                                 positive=True)
        return replace(proto, goal=goal, resolution=resolution)

    def wall(self, value: Any, key: str) -> Wall:
        w = self.mapping(value, key, {"from", "to", "thickness"})
        a, b = self.point(w["from"], f"{key}.from"), self.point(w["to"], f"{key}.to")
        if math.dist(a, b) < 1e-9:
            raise self.fail(f"{key}.to", f"wall has zero length, got {list(b)}")
        return Wall(a, b, self.number(w["thickness"], f"{key}.thickness", positive=True))

    def obstacle(self, value: Any, key: str) -> Box | Cylinder:
        if not isinstance(value, dict) or "type" not in value:
            raise self.fail(f"{key}.type", f"missing (box or cylinder) in {value!r}")
        kind = value["type"]
        if kind == "box":
            b = self.mapping(value, key, {"type", "center", "size", "yaw_deg"})
            size = b["size"]
            if not isinstance(size, list) or len(size) != 2:
                raise self.fail(f"{key}.size", f"must be [length, width], got {size!r}")
            return Box(self.point(b["center"], f"{key}.center"),
                       self.number(size[0], f"{key}.size[0]", positive=True),
                       self.number(size[1], f"{key}.size[1]", positive=True),
                       self.number(b["yaw_deg"], f"{key}.yaw_deg"))
        if kind == "cylinder":
            c = self.mapping(value, key, {"type", "center", "radius"})
            return Cylinder(self.point(c["center"], f"{key}.center"),
                            self.number(c["radius"], f"{key}.radius", positive=True))
        raise self.fail(f"{key}.type", f"must be box or cylinder, got {kind!r}")

    def room(self, value: Any, key: str) -> Room:
        r = self.mapping(value, key, {"name", "polygon"})
        name = r["name"]
        if not isinstance(name, str) or not name:
            raise self.fail(f"{key}.name", f"must be a non-empty string, got {name!r}")
        pts = self.items(r["polygon"], f"{key}.polygon")
        poly = tuple(self.point(p, f"{key}.polygon[{i}]") for i, p in enumerate(pts))
        if len(poly) < 3 or abs(geo.polygon_area(poly)) < 1e-9:
            raise self.fail(f"{key}.polygon", f"needs at least 3 points enclosing an area, "
                                              f"got {pts!r}")
        return Room(name, poly)

    def pose(self, value: Any, key: str) -> Pose:
        s = self.mapping(value, key, {"x", "y", "yaw_deg"})
        return Pose(self.number(s["x"], f"{key}.x"), self.number(s["y"], f"{key}.y"),
                    self.number(s["yaw_deg"], f"{key}.yaw_deg"))

    def marker(self, value: Any, key: str, mdef: dict[str, Any], where: Point,
               facing: float) -> Marker:
        m = self.mapping(value if value is not None else {}, key, set(),
                         {"size", "height", "color", "position", "facing_deg"})
        merged = {**mdef, **m}
        color = merged["color"]
        ckey = f"{key}.color" if "color" in m else "marker_defaults.color"
        cval = self.params.color_value(color) if isinstance(color, str) else None
        if cval is None:
            known = ", ".join(n for n, _ in self.params.colors)
            raise self.fail(ckey, f"unknown colour {color!r} (known: {known})")
        pos = self.point(m["position"], f"{key}.position") if "position" in m else where
        face = self.number(m["facing_deg"], f"{key}.facing_deg") if "facing_deg" in m else facing
        size_key = f"{key}.size" if "size" in m else "marker_defaults.size"
        height_key = f"{key}.height" if "height" in m else "marker_defaults.height"
        return Marker(pos, self.number(merged["height"], height_key, positive=True),
                      self.number(merged["size"], size_key, positive=True), face, color, cval)

    def doorway(self, value: Any, index: int, proto: World, mdef: dict[str, Any],
                default_width: float, names: list[str]) -> Doorway:
        key = f"doorways[{index}]"
        d = self.mapping(value, key, {"from", "to", "at", "marker"}, {"width"})
        for k in ("from", "to"):
            if d[k] not in names:
                raise self.fail(f"{key}.{k}", f"unknown room {d[k]!r} (rooms: {', '.join(names)})")
        at = self.point(d["at"], f"{key}.at")
        width = (self.number(d["width"], f"{key}.width", positive=True) if "width" in d
                 else default_width)
        if width < self.params.robot_width:
            raise self.fail(f"{key}.width" if "width" in d else "doorway_width",
                            f"{width} m is narrower than the robot "
                            f"({self.params.robot_width} m wide)")
        wall = wall_of(proto, at, f"{key}.at", self.source)
        ux, uy = unit(wall.start, wall.end)
        s = (at[0] - wall.start[0]) * ux + (at[1] - wall.start[1]) * uy
        if s - width / 2.0 < -1e-9 or s + width / 2.0 > math.dist(wall.start, wall.end) + 1e-9:
            raise self.fail(f"{key}.width", f"gap of {width} m at {list(at)} runs past the end "
                                            f"of its wall")
        tmp = Doorway(d["from"], d["to"], at, width, _NO_MARKER)
        nx, ny = from_side(proto, tmp, (-uy, ux), wall.thickness, index)
        off = wall.thickness / 2.0 + MARKER_GAP
        default_pos = (at[0] + nx * off, at[1] + ny * off)
        facing = math.degrees(math.atan2(ny, nx)) + 0.0
        marker = self.marker(d["marker"], f"{key}.marker", mdef, default_pos, facing)
        fx, fy = math.cos(math.radians(marker.facing_deg)), math.sin(math.radians(
            marker.facing_deg))
        if fx * nx + fy * ny <= 0.0:
            raise self.fail(f"{key}.marker.facing_deg", f"marker faces away from room "
                                                        f"{d['from']!r}, got {marker.facing_deg}")
        return replace(tmp, marker=marker)

    def goal(self, value: Any, key: str, proto: World, mdef: dict[str, Any]) -> Goal:
        g = self.mapping(value, key, {"line", "thickness", "marker"})
        pts = g["line"]
        if not isinstance(pts, list) or len(pts) != 2:
            raise self.fail(f"{key}.line", f"must be two points, got {pts!r}")
        a, b = self.point(pts[0], f"{key}.line[0]"), self.point(pts[1], f"{key}.line[1]")
        if math.dist(a, b) < 1e-9:
            raise self.fail(f"{key}.line", f"has zero length, got {pts!r}")
        thick = self.number(g["thickness"], f"{key}.thickness", positive=True)
        ux, uy = unit(a, b)
        nx, ny = -uy, ux
        mid = ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0)
        # Default face: towards the doorway the robot enters the last room by.
        if proto.doorways:
            door = proto.doorways[-1].at
            if (door[0] - mid[0]) * nx + (door[1] - mid[1]) * ny < 0:
                nx, ny = -nx, -ny
        off = thick / 2.0 + MARKER_GAP
        marker = self.marker(g["marker"], f"{key}.marker", mdef,
                             (mid[0] + nx * off, mid[1] + ny * off),
                             math.degrees(math.atan2(ny, nx)) + 0.0)
        return Goal((a, b), thick, marker)


_NO_MARKER = Marker((0.0, 0.0), 1.0, 1.0, 0.0, "none", 0)


# ---- validation of the whole -------------------------------------------------------------------

def _validate(world: World, params: SimParams, p: _Parser) -> None:
    doors = world.doorways
    for i in range(1, len(doors)):
        if doors[i].from_room != doors[i - 1].to_room:
            raise p.fail(f"doorways[{i}].from", f"must be {doors[i - 1].to_room!r} (the rooms "
                                                f"are passed in order), got {doors[i].from_room!r}")
    order = world.room_order
    if len(set(order)) != len(order):
        raise p.fail("doorways", f"visits a room twice: {' -> '.join(order)}")
    unused = [r.name for r in world.rooms if r.name not in order]
    if unused:
        raise p.fail("rooms", f"room {unused[0]!r} is not on the doorway path")
    wall_pieces(world)  # raises on inconsistent doorways
    s = world.start
    if not geo.point_in_polygon(s.x, s.y, world.room(order[0]).polygon):
        raise p.fail("start", f"({s.x}, {s.y}) is not inside room {order[0]!r}")
    c, sn = math.cos(math.radians(s.yaw_deg)), math.sin(math.radians(s.yaw_deg))
    foot = tuple((s.x + c * px - sn * py, s.y + sn * px + c * py) for px, py in params.footprint)
    for i, poly in enumerate(static_polygons(world)):
        if geo.convex_overlap(foot, poly):
            what = "the goal line" if i == len(static_polygons(world)) - 1 else "a wall/obstacle"
            raise p.fail("start", f"robot footprint at ({s.x}, {s.y}, {s.yaw_deg} deg) overlaps "
                                  f"{what}")
    for cyl in world.cylinders:
        if geo.circle_polygon_overlap(cyl.center, cyl.radius, foot):
            raise p.fail("start", f"robot footprint at ({s.x}, {s.y}) overlaps obstacle "
                                  f"cylinder at {list(cyl.center)}")
    last = world.room(order[-1]).polygon
    for j, pt in enumerate(world.goal.line):
        if not geo.point_in_polygon(pt[0], pt[1], last):
            raise p.fail(f"goal.line[{j}]", f"{list(pt)} is not inside room {order[-1]!r}")
    if not goal_finish_points(world, params, first=True):
        raise p.fail("goal.marker", f"the goal marker can never exceed {world.finish_area} px: "
                                    f"no free pose in room {order[-1]!r} sees it that large")


# ---- writing ----------------------------------------------------------------------------------

def world_to_dict(world: World) -> dict[str, Any]:
    """The world as a fully explicit world-file document (re-loads to an equal World)."""
    def mk(m: Marker) -> dict[str, Any]:
        return {"position": list(m.position), "facing_deg": m.facing_deg, "size": m.size,
                "height": m.height, "color": m.color}

    m0 = world.doorways[0].marker
    obstacles: list[dict[str, Any]] = [
        {"type": "box", "center": list(b.center), "size": [b.length, b.width],
         "yaw_deg": b.yaw_deg} for b in world.boxes]
    obstacles += [{"type": "cylinder", "center": list(c.center), "radius": c.radius}
                  for c in world.cylinders]
    return {
        "name": world.name,
        "finish_area": world.finish_area,
        "resolution": world.resolution,
        "doorway_width": world.doorways[0].width,
        "blocking_thickness": world.blocking_thickness,
        "marker_defaults": {"size": m0.size, "height": m0.height, "color": m0.color},
        "start": {"x": world.start.x, "y": world.start.y, "yaw_deg": world.start.yaw_deg},
        "walls": [{"from": list(w.start), "to": list(w.end), "thickness": w.thickness}
                  for w in world.walls],
        "obstacles": obstacles,
        "rooms": [{"name": r.name, "polygon": [list(q) for q in r.polygon]} for r in world.rooms],
        "doorways": [{"from": d.from_room, "to": d.to_room, "at": list(d.at), "width": d.width,
                      "marker": mk(d.marker)} for d in world.doorways],
        "goal": {"line": [list(q) for q in world.goal.line], "thickness": world.goal.thickness,
                 "marker": mk(world.goal.marker)},
    }


def write_world(world: World, path: str | Path, header: str = "") -> None:
    text = yaml.safe_dump(world_to_dict(world), sort_keys=False, default_flow_style=None,
                          width=100)
    Path(path).write_text(header + text)
