"""`idiotypic anatomy INPUT [--png F] [--json]`: where a run's time went.

INPUT is a run summary JSON (`idiotypic run --json`), a bag (`idiotypic launch --record`; its
summary rebuilt as `idiotypic bag report` does) or a results dir of `idiotypic experiment`.
The analysis is experiments/anatomy.py (one run) and experiments/anatomy_results.py (a results
dir); this module reads the input, prints the text table or the JSON and draws the PNG.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

from idiotypic_robot.cli.argtypes import param_help, param_type
from idiotypic_robot.errors import InputError

MCAP_MAGIC = b"\x89MCAP"
TIME_COLOURS = "viridis"  # trajectory colour map: early dark, late yellow
WANDER_COLOUR, WANDER_ALPHA = "gold", 0.25  # a wandering room's shade


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "anatomy", help="where a run's time went: rooms, stuck windows, antibody cycles, "
        "rewards, traps",
        description="Per room time and doorway times, stuck windows (where, how long, under "
        "which antigens and antibodies), repeated antibody cycles, reward statistics per "
        "(antibody, antigen), traps (wedged windows, loops, wandering rooms, each with its "
        "periods' rows) and a one-line verdict, for a run summary JSON, a bag or a results "
        "dir (aggregated). Settings: config/params/anatomy.yaml.")
    p.add_argument("input", help="run JSON (`idiotypic run --json`), .mcap bag or results dir")
    p.add_argument("--world", help="world file (default: found from the summary's world name)")
    p.add_argument("--png", metavar="F", help="also draw the trajectory coloured by time with "
                   "the stuck places and traps marked (a results dir: every run's)")
    p.add_argument("--json", action="store_true", help="print the analysis as one JSON line")
    from idiotypic_robot.params import table

    for name in table.ANATOMY.names:
        p.add_argument("--" + name.replace("_", "-"), type=param_type(name), default=None,
                       metavar="M" if table.entry(name).type == "double" else "N",
                       help=f"{param_help(name)} (default {table.default(name)}, "
                       f"config/params/{table.ANATOMY.file})")
    p.set_defaults(func=run)


def input_kind(path: Path) -> str:
    """'results', 'bag' or 'summary'."""
    if path.is_dir():
        return "results"
    if not path.is_file():
        raise InputError(f"{path}: no such file or directory")
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(MCAP_MAGIC))
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    return "bag" if head == MCAP_MAGIC or path.suffix == ".mcap" else "summary"


def load_run(path: Path, kind: str) -> tuple[dict[str, Any], str | None]:
    """The run summary and, for a bag, the world file its metadata names."""
    from idiotypic_robot.cli.render import read_json
    from idiotypic_robot.experiments.anatomy import check_summary

    if kind == "bag":
        from idiotypic_robot.bag.report import extract_run, summary

        data = extract_run(path)
        return check_summary(summary(data), str(path)), data.metadata.get("world_file")
    return check_summary(read_json(str(path)), str(path)), None


def run(args: argparse.Namespace) -> int:
    from idiotypic_robot.cli import anatomy_text
    from idiotypic_robot.cli.render import png_path
    from idiotypic_robot.experiments.anatomy import AnatomySettings, Names, analyse_run
    from idiotypic_robot.experiments.anatomy_results import analyse_results, find_world
    from idiotypic_robot.params import table

    path = Path(args.input)
    kind = input_kind(path)
    out = png_path(args.png, "--png") if args.png else None
    settings = AnatomySettings.load(**{n: getattr(args, n) for n in table.ANATOMY.names})
    names = Names.from_config()
    summary: dict[str, Any] | None = None
    if kind == "results":
        doc = analyse_results(path, settings, names, args.world)
        world = None
        text = anatomy_text.results_table(doc, settings)
    else:
        summary, hint = load_run(path, kind)
        world = find_world(summary.get("world"), str(path), hint, args.world)
        doc = analyse_run(summary, world, settings, names)
        doc["source"] = {"kind": kind, "path": str(path), "system": summary.get("system"),
                         "seed": summary.get("seed")}
        text = anatomy_text.run_table(doc, settings)
    print(json.dumps(doc, separators=(",", ":")) if args.json else text)
    sys.stdout.flush()  # the analysis is out before the picture can fail
    if out is not None:
        if world is None:
            world = _results_world(doc, args.world)
        try:
            draw(world, doc, out, kind, summary)
        except OSError as exc:
            raise InputError(f"--png {out}: cannot write ({exc.strerror})") from None
        print(f"png: {out}", file=sys.stderr)
    return 0


def _results_world(doc: dict[str, Any], explicit: str | None) -> Any:
    """The world a results dir's picture is drawn on: --world, else the one most runs used
    (only the stuck places of runs in it are drawn)."""
    from idiotypic_robot.experiments.anatomy_results import load_world_file

    world = load_world_file(explicit or doc["world_files"][0]["file"])
    if not explicit:
        for key in ("stuck_places", "trap_places"):
            doc[key] = [p for p in doc[key] if p["world_file"] == world.source]
    return world


def draw(world: Any, doc: dict[str, Any], out: Path, kind: str,
         summary: dict[str, Any] | None) -> None:
    """The world (pictures.py's map, as render draws it), the trajectory coloured by time,
    stuck places and traps."""
    import numpy as np
    from matplotlib.collections import LineCollection

    from idiotypic_robot import pictures

    fig, ax = pictures.map_figure(world.bounds)
    pictures.draw_world(ax, world)
    places = doc["stuck"] if kind != "results" else doc["stuck_places"]
    if summary is not None and len(summary["trajectory"]) >= 2:
        traj = np.asarray(summary["trajectory"], dtype=float)
        pts = traj[:, 1:3].reshape(-1, 1, 2)
        lines = LineCollection(np.concatenate([pts[:-1], pts[1:]], axis=1), cmap=TIME_COLOURS,
                               linewidths=1.6, zorder=3)
        lines.set_array(traj[1:, 0])
        ax.add_collection(lines)
        fig.colorbar(lines, ax=ax, label="t (s)", orientation="horizontal", fraction=0.04,
                     pad=0.08)
    if places:
        longest = max(p["periods"] for p in places)
        ax.scatter([p["x"] for p in places], [p["y"] for p in places],
                   s=[30 + 300 * p["periods"] / longest for p in places], facecolors="none",
                   edgecolors="crimson", linewidths=1.5, zorder=6,
                   label=f"stuck ({len(places)}; size: periods)")
        for p in sorted(places, key=lambda p: -p["periods"])[:doc["settings"]["table_rows"]]:
            ax.annotate(f"{p['periods']}", (p["x"], p["y"]), xytext=(5, 5), fontsize=7,
                        textcoords="offset points", color="crimson", zorder=7)
    draw_traps(ax, world, doc, kind)
    if kind == "results":
        drawn = len({p["run_id"] for p in [*places, *doc["trap_places"]]})
        title = (f"{world.name}: {doc['runs']} runs of {doc['results']} ({doc['finished']} "
                 f"finished); stuck places and traps of {drawn} runs in this world")
    else:
        nowhere = [c for c in doc["cycles"] if c["goes_nowhere"]]
        if nowhere:
            ax.scatter([c["x"] for c in nowhere], [c["y"] for c in nowhere], marker="D", s=40,
                       facecolors="none", edgecolors="darkorange", linewidths=1.2, zorder=6,
                       label=f"cycle going nowhere ({len(nowhere)})")
        state = "finished" if doc["finished"] else "did not finish"
        t = doc["traps"]
        wedged = "wedged n/a" if t["wedged"] is None else f"{len(t['wedged'])} wedged"
        title = (f"{world.name}: {state} at t = {doc['t']:.1f} s, {doc['stuck_periods']} of "
                 f"{doc['periods']} periods stuck\n{wedged}, {len(t['loops'])} loop(s), "
                 f"{len(t['wandering'])} wandering room(s)")
    ax.set_title(title)
    pictures.map_legend(ax)
    pictures.save(fig, out)


TRAP_MARKERS = {"wedged": ("s", "black"), "loop": ("^", "darkviolet")}  # marker, edge colour


def draw_traps(ax: Any, world: Any, doc: dict[str, Any], kind: str) -> None:
    """Wedged windows (squares) and loops (triangles) where their rows were, sized by
    periods; a run's wandering rooms shaded (a results dir: those of the runs drawn)."""
    from matplotlib.patches import Polygon

    if kind == "results":
        places = doc["trap_places"]
        wander = Counter(p["room"] for p in places if p["kind"] == "wandering")
    else:
        t = doc["traps"]
        places = [*(t["wedged"] or []), *t["loops"]]
        wander = Counter(f["room"] for f in t["wandering"])
    for trap, (marker, edge) in TRAP_MARKERS.items():
        mine = [p for p in places if p["kind"] == trap]
        if mine:
            longest = max(p["periods"] for p in mine)
            ax.scatter([p["x"] for p in mine], [p["y"] for p in mine], marker=marker,
                       s=[40 + 200 * p["periods"] / longest for p in mine], facecolors="none",
                       edgecolors=edge, linewidths=1.4, zorder=6,
                       label=f"{trap} ({len(mine)}; size: periods)")
    for room in world.rooms:
        if wander[room.name]:
            ax.add_patch(Polygon(room.polygon, closed=True, fc=WANDER_COLOUR,
                                 alpha=WANDER_ALPHA, zorder=1))
    if wander:
        ax.plot([], [], color=WANDER_COLOUR, lw=6, alpha=WANDER_ALPHA,
                label="wandering room" + (" (runs)" if kind == "results" else ""))
