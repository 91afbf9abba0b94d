"""Mirror a world: the reflected description, from which all derived geometry follows."""

from __future__ import annotations

import math
from dataclasses import replace

from idiotypic_robot.sim.world.model import Marker, Point, Pose, Room, Wall, World


def _wrap_deg(a: float) -> float:
    a = math.fmod(a, 360.0)
    if a <= -180.0:
        a += 360.0
    elif a > 180.0:
        a -= 360.0
    return a


def mirror_world(world: World, name: str = "mirror") -> World:
    """Reflect the world in the vertical line through the middle of its walls' extent."""
    xmin, _, xmax, _ = world.bounds
    axis = xmin + xmax

    def pt(p: Point) -> Point:
        return (axis - p[0], p[1])

    def mk(m: Marker) -> Marker:
        return replace(m, position=pt(m.position), facing_deg=_wrap_deg(180.0 - m.facing_deg))

    return replace(
        world,
        name=name,
        walls=tuple(Wall(pt(w.start), pt(w.end), w.thickness) for w in world.walls),
        boxes=tuple(replace(b, center=pt(b.center), yaw_deg=_wrap_deg(-b.yaw_deg))
                    for b in world.boxes),
        cylinders=tuple(replace(c, center=pt(c.center)) for c in world.cylinders),
        rooms=tuple(Room(r.name, tuple(pt(q) for q in r.polygon)) for r in world.rooms),
        doorways=tuple(replace(d, at=pt(d.at), marker=mk(d.marker)) for d in world.doorways),
        start=Pose(axis - world.start.x, world.start.y, _wrap_deg(180.0 - world.start.yaw_deg)),
        goal=replace(world.goal, line=(pt(world.goal.line[0]), pt(world.goal.line[1])),
                     marker=mk(world.goal.marker)),
        source="",
    )
