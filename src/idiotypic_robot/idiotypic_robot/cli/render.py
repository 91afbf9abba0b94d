"""`idiotypic render WORLD [--run RUN] --out F.png`: a picture of a world and a run in it.

Draws walls, obstacles, rooms, doorways (their blocking lines dashed), markers, the start pose
and the goal; with a run also its trajectory coloured by the antibody in control and its stalls
(selections whose dominant antigen is 5 or 6), in the style of `bag report` (pictures.py).
The run is the JSON `idiotypic run --json` or `launch --json` prints, `bag report`'s
summary.json, or an MCAP bag; `--from`/`--to` show part of it. A run made in another world is
refused, naming both.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from idiotypic_robot.cli.argtypes import non_negative_float, world_file
from idiotypic_robot.core.antigens import STALL_ANTIGENS
from idiotypic_robot.errors import InputError

BAG_SUFFIX = ".mcap"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("render", help="draw a world (and a run's trajectory) to PNG")
    parser.add_argument("world", type=world_file,
                        help="world: a name (maze, mirror: worlds/NAME.yaml) or a YAML file")
    parser.add_argument("--run", help="the run: JSON of `idiotypic run --json` (or launch "
                        "--json, bag report's summary.json) or an .mcap bag")
    parser.add_argument("--from", dest="t_from", type=non_negative_float, metavar="T",
                        help="draw the run from simulated second T on")
    parser.add_argument("--to", dest="t_to", type=non_negative_float, metavar="T",
                        help="draw the run up to simulated second T")
    parser.add_argument("--out", required=True, help="PNG file to write")
    parser.add_argument("--antibodies", help="antibody table (default config/antibodies.yaml)")
    parser.add_argument("--dpi", type=int, default=120, help="resolution (default 120)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from idiotypic_robot.sim.world.files import load_world

    world = load_world(args.world)
    out = png_path(args.out, "--out")
    if (args.t_from is not None or args.t_to is not None) and not args.run:
        raise InputError("--from/--to: give the run to draw with --run")
    run_doc = None
    if args.run:
        run_doc = read_bag(args.run) if Path(args.run).suffix.lower() == BAG_SUFFIX \
            else read_run(args.run)
        made_in = run_doc.get("world")
        if made_in is not None and made_in != world.name:
            raise InputError(f"--run {args.run}: a run in world {made_in!r}, but the picture "
                             f"is of world {world.name!r} ({args.world})")
        run_doc = window(run_doc, args.t_from, args.t_to)
    names = antibody_names(args.antibodies) if run_doc else ()
    render(world, out, run_doc, names, args.dpi)
    print(out)
    return 0


def antibody_names(path: str | None) -> tuple[str, ...]:
    from idiotypic_robot.core.tables import read_antibodies

    return tuple(read_antibodies(path).names)


def read_bag(path: str) -> dict[str, Any]:
    """A recorded run as the summary `bag report` writes (trajectory and selections included)."""
    from idiotypic_robot.bag.report import extract_run, summary

    return summary(extract_run(path))


def window(doc: dict[str, Any], t_from: float | None, t_to: float | None) -> dict[str, Any]:
    """The run cut to simulated seconds [t_from, t_to] (either end open when None)."""
    if t_from is None and t_to is None:
        return doc
    lo = 0.0 if t_from is None else t_from
    hi = math.inf if t_to is None else t_to
    if hi <= lo:
        raise InputError(f"--from {lo:g} --to {hi:g}: the end must come after the start")
    traj = [r for r in doc["trajectory"] if lo <= r[0] <= hi]
    if not traj:
        raise InputError(f"--from {lo:g} --to {hi:g}: the run has no trajectory there "
                         f"(it ends at t = {float(doc.get('t') or 0.0):.1f} s)")
    sels = [s for s in doc.get("selections", []) if lo <= float(s.get("t", lo)) <= hi]
    return {**doc, "trajectory": traj, "selections": sels, "window": (lo, hi)}


def read_json(path: str) -> Any:
    """A JSON file a user hands us (one-line errors)."""
    from idiotypic_robot.params.files import read_text

    text = read_text(Path(path), what="run JSON file")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON: {exc.msg} (line {exc.lineno})") from None


def png_path(text: str, option: str) -> Path:
    """A PNG file name to write, checked before any work is done."""
    out = Path(text)
    if out.suffix.lower() != ".png":
        raise InputError(f"{option}: expected a .png file name, got {text!r}")
    if not out.parent.exists():
        raise InputError(f"{option}: folder {str(out.parent)!r} does not exist")
    return out


def read_run(path: str) -> dict[str, Any]:
    """Load and check the parts of a run JSON the picture uses."""
    doc = read_json(path)
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a JSON object, got {type(doc).__name__}")
    from idiotypic_robot.headless.metrics import check_trajectory

    check_trajectory(doc.get("trajectory"), path, finite=False)
    sels = doc.get("selections", [])
    if not isinstance(sels, list):
        raise InputError(f"{path}: key 'selections' must be a list, got {sels!r}")
    for i, sel in enumerate(sels):
        if not isinstance(sel, dict) or not isinstance(sel.get("dominant"), int):
            raise InputError(f"{path}: key 'selections[{i}].dominant' missing or not an integer")
        if sel["dominant"] in STALL_ANTIGENS and not isinstance(sel.get("t"), int | float):
            raise InputError(f"{path}: key 'selections[{i}].t' missing or not a number")
    return doc


def render(world: Any, out: Path, run_doc: dict[str, Any] | None = None,
           names: tuple[str, ...] = (), dpi: int = 120) -> None:
    from idiotypic_robot import pictures

    fig, ax = pictures.map_figure(world.bounds)
    pictures.draw_world(ax, world)
    title = f"{world.name}"
    if run_doc is not None:
        stalls = pictures.draw_run(ax, run_doc["trajectory"], run_doc.get("selections", []),
                                   names)
        title += " - " + ", ".join(_title_parts(run_doc, stalls))
    ax.set_title(title)
    pictures.map_legend(ax)
    pictures.save(fig, out, dpi)


def _title_parts(doc: dict[str, Any], stalls: int) -> list[str]:
    parts = []
    if "finished" in doc:
        parts.append("finished" if doc["finished"] else "not finished")
    if isinstance(doc.get("t"), int | float):
        parts.append(f"t = {doc['t']:.1f} s")
    if "window" in doc:
        lo, hi = doc["window"]
        parts.append(f"shown {lo:g}-{hi:g} s")
    parts.append(f"stalls shown = {stalls}" if "window" in doc else f"stalls = {stalls}")
    if isinstance(doc.get("score"), int | float):
        parts.append(f"S = {doc['score']:.1f}")
    return parts
