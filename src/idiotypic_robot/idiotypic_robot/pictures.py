"""The one plotting style of `idiotypic render` and `idiotypic bag report`.

- Every antibody has its own colour (ANTIBODY_COLOURS, by id; names from
  config/antibodies.yaml), the same in the map, the timeline and the concentrations, and ids
  from 10 on a dashed line where lines are drawn.
- Concentrations: one line and a title saying so when they are held constant (S1); else one
  panel for each antibody that won most often (at most TOP_CONCENTRATIONS) over the range of
  all of them.
- The map: walls, obstacles, rooms, doorways (their blocking lines dashed), markers, start
  pose and goal; a run's trajectory coloured by the antibody in control, its stalls as
  crosses.
- Legends sit outside the axes, and a picture is saved to the bounding box of everything
  drawn, so nothing is cut off whatever the world's shape.

matplotlib is imported only when a picture is drawn.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from idiotypic_robot.core.antigens import STALL_ANTIGENS

# 16 colours of high mutual contrast (after Kelly's colours of maximum contrast, without
# white, black and the greys the map uses), ordered so neighbouring ids differ most; by id.
ANTIBODY_COLOURS = (
    "#1F77B4", "#FF6800", "#007D34", "#C10020", "#803E75", "#F4C800", "#A6BDD7", "#F6768E",
    "#593315", "#93AA00", "#00538A", "#FF7A5C", "#53377A", "#CEA262", "#B32851", "#232C16",
)
DASHED_FROM = 10  # ids from here on are drawn dashed where a line is drawn (one more cue)
STALL_COLOUR, STALL_SHADE, DIFFERENCE_COLOUR = "black", "crimson", "black"
DPI = 120
MAP_SCALE = 0.55  # inches of figure per metre of world
TOP_CONCENTRATIONS = 6  # antibodies the concentrations picture draws, a panel each
FLAT = 1e-12  # concentrations that never move more than this are drawn as one line
LEGEND = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "fontsize": 8, "frameon": False,
          "borderaxespad": 0.0}


def colour(antibody: int) -> str:
    """The antibody's colour (grey for none: before the first selection)."""
    if 0 <= antibody < len(ANTIBODY_COLOURS):
        return ANTIBODY_COLOURS[antibody]
    return "0.6"


def line_style(antibody: int) -> str:
    return "--" if antibody >= DASHED_FROM else "-"


def pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, out: Path, dpi: int = DPI) -> None:
    """Write the figure cropped to everything drawn (legends outside the axes included),
    through a checked write (outputs.checked_output: a full disk is one line, no half file)."""
    from idiotypic_robot.outputs import checked_output

    try:
        with checked_output(out, "figure") as tmp:
            fig.savefig(tmp, dpi=dpi, bbox_inches="tight", pad_inches=0.15)
    finally:
        pyplot().close(fig)


def map_figure(bounds: Sequence[float]) -> tuple[Any, Any]:
    """A figure sized to a world's bounds (xmin, ymin, xmax, ymax), equal axes, in metres."""
    xmin, ymin, xmax, ymax = bounds
    fig, ax = pyplot().subplots(figsize=(max(4.0, (xmax - xmin) * MAP_SCALE),
                                         max(3.0, (ymax - ymin) * MAP_SCALE)))
    ax.set_aspect("equal")
    ax.set_xlim(xmin - 0.3, xmax + 0.3)
    ax.set_ylim(ymin - 0.3, ymax + 0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return fig, ax


def draw_world(ax: Any, world: Any) -> None:
    """Rooms, walls, obstacles, doorways, markers, goal and start pose of a world."""
    from matplotlib.patches import Circle, Polygon

    from idiotypic_robot.sim.geometry import box_corners, segment_rectangle
    from idiotypic_robot.sim.params import SimParams
    from idiotypic_robot.sim.world import model as wmod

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


def _marker(ax: Any, m: Any) -> None:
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


def draw_run(ax: Any, trajectory: Sequence[Sequence[float]], selections: Sequence[dict],
             names: Sequence[str]) -> int:
    """A trajectory ([t, x, y, yaw, antibody, ...] rows) coloured by the antibody in control,
    the antibodies it used in the legend, its stalls (selections whose dominant antigen is a
    stall antigen) as crosses; the number of stalls drawn."""
    from matplotlib.collections import LineCollection

    if len(trajectory) >= 2:
        pairs = list(itertools.pairwise(trajectory))
        ax.add_collection(LineCollection(
            [[(a[1], a[2]), (b[1], b[2])] for a, b in pairs],
            colors=[colour(int(a[4])) for a, _ in pairs], linewidths=1.6, zorder=3))
    for antibody in sorted({int(r[4]) for r in trajectory if int(r[4]) >= 0}):
        ax.plot([], [], color=colour(antibody), lw=2.5, label=antibody_label(antibody, names))
    stalls = [s for s in selections if s["dominant"] in STALL_ANTIGENS]
    if stalls and trajectory:
        times = [r[0] for r in trajectory]
        pts = [trajectory[nearest(times, float(s["t"]))] for s in stalls]
        ax.scatter([p[1] for p in pts], [p[2] for p in pts], marker="X", s=55,
                   color=STALL_COLOUR, edgecolors="white", linewidths=0.6, zorder=6,
                   label=f"stall ({len(stalls)})")
    return len(stalls)


def antibody_label(antibody: int, names: Sequence[str]) -> str:
    return f"{antibody} {names[antibody]}" if 0 <= antibody < len(names) else str(antibody)


def map_legend(ax: Any) -> None:
    ax.legend(**LEGEND)


def plot_timeline(out: Path, selections: Sequence[dict], period_s: float,
                  names: Sequence[str]) -> None:
    """The antibody selected at each arbitration, in its colour; stall periods shaded; the
    selections where the network overrode stage 1 (idiotypic difference) ringed."""
    from idiotypic_robot.headless.metrics import is_stall

    fig, ax = pyplot().subplots(figsize=(10, 4.5))
    first = True
    for s in selections:
        if is_stall(s):
            ax.axvspan(s["t"], s["t"] + period_s, color=STALL_SHADE, alpha=0.15, lw=0,
                       label="stall period" if first else None)
            first = False
    ts = [s["t"] for s in selections]
    winners = [s["winner"] for s in selections]
    ax.step(ts, winners, where="post", color="0.6", lw=0.6, zorder=1)
    ax.scatter(ts, winners, c=[colour(w) for w in winners], s=12, zorder=2,
               label="selected antibody")
    diff = [s for s in selections if s["winner"] != s["stage1_winner"]]
    ax.scatter([s["t"] for s in diff], [s["winner"] for s in diff], s=40, facecolors="none",
               edgecolors=DIFFERENCE_COLOUR, lw=0.8, zorder=3, label="idiotypic difference")
    ax.set_yticks(range(len(names)), [antibody_label(i, names) for i in range(len(names))],
                  fontsize=7)
    for i, tick in enumerate(ax.get_yticklabels()):
        tick.set_color(colour(i))
    ax.set_ylim(-0.7, len(names) - 0.3)
    ax.set_xlabel("time (s)")
    ax.set_title("Antibody timeline")
    ax.legend(**LEGEND)
    save(fig, out)


def concentration_lines(rows: Sequence[Sequence[float]], winners: Sequence[int],
                        top: int = TOP_CONCENTRATIONS) -> list[int]:
    """The antibodies the concentrations picture draws, most often first: those
    that won most arbitrations (`winners`, one a period), at most `top`; when none won, the
    `top` highest at the end (ties: the lower id)."""
    n = len(rows[0]) if rows else 0
    wins = [0] * n
    for w in winners:
        if 0 <= w < n:
            wins[w] += 1
    if any(wins):
        ranked = sorted((i for i in range(n) if wins[i]), key=lambda i: (-wins[i], i))
    else:
        ranked = sorted(range(n), key=lambda i: (-rows[-1][i], i))
    return ranked[:top]


def _wins(count: int) -> str:
    return f"{count} win" if count == 1 else f"{count} wins"


def concentrations_figure(times: Sequence[float], rows: Sequence[Sequence[float]],
                          names: Sequence[str], winners: Sequence[int] = (),
                          system: str | None = None) -> Any:
    """Each antibody's concentration at each arbitration. Held constant (S1 holds them all
    at 1): one line and a title saying so. Else small multiples, one panel for each antibody
    `concentration_lines` picks (titled with its wins): its line in its colour, dots where it
    won, over a grey band from the lowest to the highest of all antibodies at each time."""
    n = len(rows[0]) if rows else 0
    values = [v for row in rows for v in row]
    if not values or max(values) - min(values) <= FLAT:
        fig, ax = pyplot().subplots(figsize=(10, 4.5))
        title = "Antibody concentrations"
        if values:
            why = "S1 holds them at 1: no network" if system == "S1" else "constant throughout"
            ax.plot(times, [row[0] for row in rows], lw=1.2, color="0.3",
                    label=f"all {n} antibodies")
            title += f": all {n} at {values[0]:g} ({why})"
            ax.legend(**LEGEND)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("concentration")
        ax.set_title(title, fontsize=10)
        return fig
    shown = concentration_lines(rows, winners)
    wins = list(winners)
    won = len({w for w in wins if 0 <= w < n})
    fig, axes = pyplot().subplots(len(shown), 1, sharex=True, sharey=True, squeeze=False,
                                  figsize=(10, 1.0 + 1.25 * len(shown)))
    low, high = [min(row) for row in rows], [max(row) for row in rows]
    for ax, i in zip(axes[:, 0], shown, strict=True):
        ax.fill_between(times, low, high, color="0.88", lw=0)
        ax.plot(times, [row[i] for row in rows], lw=1.0, color=colour(i), ls=line_style(i))
        at = [k for k, w in enumerate(wins[: len(rows)]) if w == i]
        ax.scatter([times[k] for k in at], [rows[k][i] for k in at], s=6, color=colour(i),
                   zorder=3)
        ax.set_title(f"{antibody_label(i, names)}: {_wins(wins.count(i))}", fontsize=8,
                     loc="left", color=colour(i))
        ax.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel("time (s)")
    axes[len(shown) // 2, 0].set_ylabel("concentration")
    which = (f"the {len(shown)} antibodies that won most often (of {won} that won)" if won
             else f"the {len(shown)} antibodies highest at the end (no arbitration won)")
    fig.suptitle(f"Antibody concentrations: {which}; dots: its wins; grey band: all {n}, "
                 "lowest to highest", fontsize=10)
    fig.tight_layout()
    return fig


def plot_concentrations(out: Path, times: Sequence[float], rows: Sequence[Sequence[float]],
                        names: Sequence[str], winners: Sequence[int] = (),
                        system: str | None = None) -> None:
    """concentrations_figure, saved to `out`."""
    save(concentrations_figure(times, rows, names, winners, system), out)


def nearest(times: Sequence[float], t: float) -> int:
    """Index of the time in sorted `times` closest to `t`."""
    import bisect

    i = bisect.bisect_left(times, t)
    if i <= 0:
        return 0
    if i >= len(times):
        return len(times) - 1
    return i if times[i] - t < t - times[i - 1] else i - 1
