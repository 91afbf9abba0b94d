"""`idiotypic render WORLD [--run RUN.json] --out F.png`: a picture of a world and a run in it.

Draws walls, obstacles, rooms, doorways (their blocking lines dashed), markers, the start pose
and the goal; with a run (the JSON `idiotypic run --json` prints) also the trajectory coloured by
the type of the antibody in control, and the stalls (selections whose dominant antigen is 5 or 6).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from pathlib import Path
from typing import Any

from idiotypic_robot.core.antigens import STALL_ANTIGENS
from idiotypic_robot.errors import InputError
from idiotypic_robot.outputs import save_figure

TYPE_COLOURS = {"forward": "tab:blue", "wander": "tab:green", "spin": "tab:orange",
                "reverse": "tab:red", "track": "tab:purple"}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("render", help="draw a world (and a run's trajectory) to PNG")
    parser.add_argument("world", help="world file, e.g. worlds/maze.yaml")
    parser.add_argument("--run", help="run JSON from `idiotypic run --json`")
    parser.add_argument("--out", required=True, help="PNG file to write")
    parser.add_argument("--antibodies", help="antibody table (default config/antibodies.yaml)")
    parser.add_argument("--dpi", type=int, default=120, help="resolution (default 120)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from idiotypic_robot.sim.world_file import load_world

    world = load_world(args.world)
    run_doc = read_run(args.run) if args.run else None
    types = antibody_types(args.antibodies) if run_doc else {}
    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise InputError(f"--out: expected a .png file name, got {args.out!r}")
    if not out.parent.exists():
        raise InputError(f"--out: folder {str(out.parent)!r} does not exist")
    render(world, out, run_doc, types, args.dpi)
    print(out)
    return 0


def antibody_types(path: str | None) -> dict[int, str]:
    from idiotypic_robot.core.tables import read_antibodies

    return {a.id: a.type for a in read_antibodies(path).antibodies}


def read_run(path: str) -> dict[str, Any]:
    """Load and check the parts of a run JSON the picture uses."""
    from idiotypic_robot.params.files import read_text

    text = read_text(Path(path), what="run JSON file")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON: {exc.msg} (line {exc.lineno})") from None
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a JSON object, got {type(doc).__name__}")
    traj = doc.get("trajectory")
    if not isinstance(traj, list):
        raise InputError(f"{path}: key 'trajectory' missing or not a list")
    for i, row in enumerate(traj):
        if (not isinstance(row, list) or len(row) != 5
                or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in row)):
            raise InputError(f"{path}: key 'trajectory[{i}]' must be [t, x, y, yaw, antibody], "
                             f"got {row!r}")
    sels = doc.get("selections", [])
    if not isinstance(sels, list):
        raise InputError(f"{path}: key 'selections' must be a list, got {sels!r}")
    for i, sel in enumerate(sels):
        if not isinstance(sel, dict) or not isinstance(sel.get("dominant"), int):
            raise InputError(f"{path}: key 'selections[{i}].dominant' missing or not an integer")
        if sel["dominant"] in STALL_ANTIGENS and not isinstance(sel.get("t"), int | float):
            raise InputError(f"{path}: key 'selections[{i}].t' missing or not a number")
    return doc


def render(world, out: Path, run_doc: dict[str, Any] | None = None,
           types: dict[int, str] | None = None, dpi: int = 120) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    from idiotypic_robot.sim import world as wmod
    from idiotypic_robot.sim.geometry import box_corners, segment_rectangle
    from idiotypic_robot.sim.params import SimParams

    xmin, ymin, xmax, ymax = world.bounds
    fig, ax = plt.subplots(figsize=(2 + (xmax - xmin) * 0.55, 1.4 + (ymax - ymin) * 0.55))
    for room in world.rooms:
        xs = [p[0] for p in room.polygon]
        ys = [p[1] for p in room.polygon]
        ax.text(sum(xs) / len(xs), max(ys) - 0.45, room.name, ha="center", va="center",
                fontsize=16, color="0.6", weight="bold")
    for wall in wmod.wall_pieces(world):
        ax.add_patch(Polygon(segment_rectangle(wall.start, wall.end, wall.thickness),
                             closed=True, color="0.15"))
    for box in world.boxes:
        ax.add_patch(Polygon(box_corners(box.center, box.length, box.width,
                                         math.radians(box.yaw_deg)), closed=True, fc="0.55",
                             ec="0.3"))
    for cyl in world.cylinders:
        ax.add_patch(Circle(cyl.center, cyl.radius, fc="0.55", ec="0.3"))
    for i, (door, geom) in enumerate(zip(world.doorways, wmod.doorway_geometry(world),
                                         strict=True)):
        (ax_, ay), (bx, by) = geom.gap
        ax.plot([ax_, bx], [ay, by], ls="--", color="0.35", lw=1.2)
        _marker(ax, door.marker)
        ax.annotate(f"{i + 1}: {door.from_room}->{door.to_room}", door.at, fontsize=7,
                    xytext=(4, 4), textcoords="offset points", color="0.3")
    goal = world.goal
    ax.add_patch(Polygon(segment_rectangle(*goal.line, goal.thickness), closed=True,
                         color="black"))
    _marker(ax, goal.marker)
    gx, gy = goal.marker.position
    ax.plot(gx, gy, marker="*", ms=16, color="gold", mec="black", zorder=5, label="goal marker")
    s = world.start
    yaw = math.radians(s.yaw_deg)
    params = SimParams.from_yaml()
    ax.add_patch(Polygon(box_corners((s.x, s.y), params.robot_length, params.robot_width, yaw),
                         closed=True, fc="none", ec="black", lw=1.5))
    ax.annotate("", (s.x + 0.6 * math.cos(yaw), s.y + 0.6 * math.sin(yaw)), (s.x, s.y),
                arrowprops={"arrowstyle": "->", "color": "black", "lw": 1.5})
    ax.plot([], [], color="black", label="start pose")
    title = f"{world.name}"
    if run_doc is not None:
        title += _draw_run(ax, run_doc, types or {})
    ax.set_title(title)
    ax.set_aspect("equal")
    ax.set_xlim(xmin - 0.3, xmax + 0.3)
    ax.set_ylim(ymin - 0.3, ymax + 0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    save_figure(fig, out, dpi=dpi)
    plt.close(fig)


def _marker(ax, m) -> None:
    """A marker drawn as a short thick cyan bar across its face, with a tick showing its facing."""
    phi = math.radians(m.facing_deg)
    tx, ty = -math.sin(phi), math.cos(phi)
    x, y = m.position
    h = m.size / 2
    ax.plot([x - tx * h, x + tx * h], [y - ty * h, y + ty * h], color="#00FFFF", lw=5,
            solid_capstyle="butt", zorder=4)
    ax.plot([x - tx * h, x + tx * h], [y - ty * h, y + ty * h], color="teal", lw=0.6, zorder=4)
    ax.plot([x, x + 0.25 * math.cos(phi)], [y, y + 0.25 * math.sin(phi)], color="teal", lw=1,
            zorder=4)


def _draw_run(ax, doc: dict[str, Any], types: dict[int, str]) -> str:
    from matplotlib.collections import LineCollection

    traj = doc["trajectory"]
    if len(traj) >= 2:
        segs, cols = [], []
        for a, b in itertools.pairwise(traj):
            segs.append([(a[1], a[2]), (b[1], b[2])])
            cols.append(TYPE_COLOURS.get(types.get(int(a[4]), ""), "0.5"))
        ax.add_collection(LineCollection(segs, colors=cols, linewidths=1.6, zorder=3))
    used = {types.get(int(r[4]), "") for r in traj}
    for kind, colour in TYPE_COLOURS.items():
        if kind in used:
            ax.plot([], [], color=colour, lw=2, label=f"{kind} antibody")
    stalls = [s for s in doc.get("selections", []) if s["dominant"] in STALL_ANTIGENS]
    if stalls and traj:
        times = [r[0] for r in traj]
        pts = [traj[_nearest(times, float(s["t"]))] for s in stalls]
        ax.scatter([p[1] for p in pts], [p[2] for p in pts], marker="x", s=40, color="crimson",
                   zorder=6, label=f"stall ({len(stalls)})")
    parts = []
    if "finished" in doc:
        parts.append("finished" if doc["finished"] else "not finished")
    if isinstance(doc.get("t"), int | float):
        parts.append(f"t = {doc['t']:.1f} s")
    parts.append(f"stalls = {len(stalls)}")
    if isinstance(doc.get("score"), int | float):
        parts.append(f"S = {doc['score']:.1f}")
    return " - " + ", ".join(parts)


def _nearest(times: list[float], t: float) -> int:
    import bisect

    i = bisect.bisect_left(times, t)
    if i <= 0:
        return 0
    if i >= len(times):
        return len(times) - 1
    return i if times[i] - t < t - times[i - 1] else i - 1
