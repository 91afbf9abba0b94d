"""What a world file says, in numbers and a sketch: the generated part of worlds/README.md.

The docs never type a world's dimensions: `facts_table` and `layout` compute them from the
world files (and the simulator's params for the robot and the camera), and `idiotypic_robot.docs`
writes them into the READMEs; a test checks that regenerating gives the committed files.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.sensors.camera import max_finish_distance, project_marker
from idiotypic_robot.sim.world.model import Room, World

CELL = 8  # characters inside a room of the layout sketch
FINISH_STEP = 0.01  # m, resolution of the head-on finish distance


def _bbox(room: Room) -> tuple[float, float, float, float]:
    xs, ys = [p[0] for p in room.polygon], [p[1] for p in room.polygon]
    return min(xs), min(ys), max(xs), max(ys)


def room_at(world: World, x: float, y: float) -> str:
    """The room whose bounding box holds (x, y) ('' if none)."""
    for room in world.rooms:
        x0, y0, x1, y1 = _bbox(room)
        if x0 <= x <= x1 and y0 <= y <= y1:
            return room.name
    return ""


def finish_distance(world: World, params: SimParams) -> float:
    """Largest robot-centre distance, head-on and at the marker's height, from which the goal
    marker's blob exceeds the world's finish area (FINISH_STEP resolution, no occlusion); for
    Stage's blob finder, head-on to the middle of the goal line."""
    if params.camera_model == "stage":
        return _stage_finish_distance(world, params)
    m = world.goal.marker
    phi = math.radians(m.facing_deg)
    d = math.floor(max_finish_distance(m, params, world.finish_area) / FINISH_STEP) * FINISH_STEP
    while d > 0:
        x, y = m.position[0] + d * math.cos(phi), m.position[1] + d * math.sin(phi)
        yaw = phi + math.pi
        cx, cy = x + params.camera_x * math.cos(yaw), y + params.camera_x * math.sin(yaw)
        blob = project_marker(m, cx, cy, yaw, params, None)
        if blob is not None and blob.area > world.finish_area:
            return d
        d = round(d - FINISH_STEP, 6)
    return 0.0


def _stage_finish_distance(world: World, params: SimParams) -> float:
    from idiotypic_robot.sim.sensors import blobfinder
    from idiotypic_robot.sim.sensors.raycast import RayGeometry
    from idiotypic_robot.sim.world.model import goal_face

    face = goal_face(world)
    faces = blobfinder.face_segments([face])
    phi = math.radians(face.facing_deg)
    d = math.floor(blobfinder.max_finish_range(params, world.finish_area) / FINISH_STEP
                   ) * FINISH_STEP
    while d > 0:
        x, y = face.position[0] + d * math.cos(phi), face.position[1] + d * math.sin(phi)
        cam = (x - params.camera_x * math.cos(phi), y - params.camera_x * math.sin(phi),
               phi + math.pi)
        hit, dist = blobfinder.column_hits(cam, params, RayGeometry(), faces)
        if any(b.area > world.finish_area for b, _ in blobfinder.blobs_from_columns(
                hit, dist, (face.color_value,), params)):
            return d
        d = round(d - FINISH_STEP, 6)
    return 0.0


def _one(values: Sequence[float], unit: str = " m") -> str:
    distinct = sorted(set(values))
    return " / ".join(f"{v:g}" for v in distinct) + unit


def facts(world: World, params: SimParams) -> dict[str, str]:
    """The numbers a reader wants about `world`, as text, in reading order."""
    boxes = [_bbox(r) for r in world.rooms]
    widths = _one([b[2] - b[0] for b in boxes], "")
    heights = _one([b[3] - b[1] for b in boxes], " m")
    x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
    x1, y1 = max(b[2] for b in boxes), max(b[3] for b in boxes)
    per_room = [sum(room_at(world, *o.center) == r.name for o in (*world.boxes, *world.cylinders))
                for r in world.rooms]
    door_marker = world.doorways[0].marker
    goal = world.goal
    board = math.dist(*goal.line)
    start = world.start
    return {
        "rooms (wall centre lines)": f"{len(world.rooms)} ({', '.join(world.room_order)} in "
                                     f"order), each {widths} x {heights}",
        "building (wall centre lines)": f"{x1 - x0:g} x {y1 - y0:g} m",
        "doorways": f"{len(world.doorways)}, {_one([d.width for d in world.doorways])} wide",
        "doorway markers": f"{_one([d.marker.size for d in world.doorways])} "
                           f"{door_marker.color} squares, centre "
                           f"{_one([d.marker.height for d in world.doorways])} above the floor",
        "goal": f"a {board:g} m {goal.marker.color} line across room "
                f"{room_at(world, *goal.marker.position)} (pinhole camera: a "
                f"{goal.marker.size:g} m square on it, centre {goal.marker.height:g} m up)",
        "end of run": f"goal blob > {world.finish_area:g} px of the {params.camera_width} x "
                      f"{params.camera_height_px} image (head-on from "
                      f"{finish_distance(world, params):.2f} m)",
        "obstacles": f"{len(world.boxes)} boxes, {len(world.cylinders)} cylinders "
                     f"({min(per_room)}-{max(per_room)} per room)",
        "start": f"room {room_at(world, start.x, start.y)}, ({start.x:g}, {start.y:g}), "
                 f"yaw {start.yaw_deg:g} deg",
        "robot": f"{params.robot_length:g} x {params.robot_width:g} m ({params.contact_model}), "
                 f"circumscribed diameter {2 * params.robot_radius:.3f} m",
    }


def facts_table(worlds: Sequence[World], params: SimParams) -> str:
    """A markdown table: one row per fact, one column per world."""
    columns = [facts(w, params) for w in worlds]
    rows = ["| | " + " | ".join(f"`{w.name}`" for w in worlds) + " |",
            "|---|" + "---|" * len(worlds)]
    for key in columns[0]:
        rows.append(f"| {key} | " + " | ".join(c[key] for c in columns) + " |")
    return "\n".join(rows)


def layout(world: World) -> str:
    """An ASCII sketch of a world whose rooms form a grid: room names, start and goal, and an
    arrow on each doorway pointing the way the robot passes it; coordinates in m."""
    boxes = {r.name: _bbox(r) for r in world.rooms}
    xs = sorted({b[0] for b in boxes.values()} | {b[2] for b in boxes.values()})
    ys = sorted({b[1] for b in boxes.values()} | {b[3] for b in boxes.values()}, reverse=True)
    margin = max(len(f"y={y:g} ") for y in ys)
    col = {x: margin + i * (CELL + 1) for i, x in enumerate(xs)}  # character of each x
    lines: dict[tuple[float, int], list[str]] = {}  # (top y of the cell row, line 0..2)
    for top, bottom in itertools.pairwise(ys):
        for k in range(3):
            fill, sep = ("-", "+") if k == 0 else (" ", "|")
            row = [" "] * margin + [fill] * (col[xs[-1]] - margin) + [" "]
            for x in xs:
                row[col[x]] = sep
            if k == 0:
                label = f"y={top:g} "
                row[:len(label)] = label
            lines[(top, k)] = row
        for name, (bx0, by0, _, by1) in boxes.items():
            if (by0, by1) != (bottom, top):
                continue
            start = col[bx0] + 1
            texts = [name, "start" if name == world.room_order[0] else
                     "goal" if name == world.room_order[-1] else ""]
            for k, text in enumerate(texts, start=1):
                lines[(top, k)][start:start + CELL] = text.center(CELL)
    bottom_row = [" "] * margin + ["-"] * (col[xs[-1]] - margin) + [" "]
    for x in xs:
        bottom_row[col[x]] = "+"
    label = f"y={ys[-1]:g} "
    bottom_row[:len(label)] = label
    for door in world.doorways:
        ax, ay = door.at
        fx0, fy0, fx1, fy1 = boxes[door.from_room]
        tx0, ty0 = boxes[door.to_room][:2]
        if ax in col:  # on a vertical wall: > or < in the cell row, upper or lower line
            k = 1 if ay > (fy0 + fy1) / 2 else 2  # both rooms are in the row topped by fy1
            lines[(fy1, k)][col[ax]] = ">" if tx0 > fx0 else "<"
        else:  # on a horizontal wall: ^ or v on the border line, at the doorway's x
            y = max(fy0, ty0)
            row = lines.get((y, 0), bottom_row)
            row[col[fx0] + 1 + round((ax - fx0) / (fx1 - fx0) * (CELL - 1))] = \
                "^" if ty0 > fy0 else "v"
    text = ["".join(lines[(top, k)]).rstrip() for top in ys[:-1] for k in range(3)]
    text.append("".join(bottom_row).rstrip())
    axis = [" "] * (col[xs[-1]] + 8)
    for x in xs:
        label = f"x={x:g}"
        at = max(0, col[x] - len(label) // 2)
        axis[at:at + len(label)] = label
    text.append("".join(axis).rstrip())
    return "\n".join(text)
