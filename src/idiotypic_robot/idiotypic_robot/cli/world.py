"""`idiotypic world generate --seed N [...] --out F`: write a generated world file.

Defaults, ranges and choices come from config/world_generator.yaml (sim/world/generator.py);
the file written loads with `load_world` (its solvability proof already passed and cached).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("world", help="world files: generate one",
                              description="World files (format: worlds/README.md).")
    sub = p.add_subparsers(dest="world_command", required=True, metavar="SUBCOMMAND")
    g = sub.add_parser(
        "generate", help="write a random world: rooms on a grid, doorways, obstacles",
        description="Write a world of square rooms on a grid passed in a random order (each "
        "room shares a wall with the next, which holds their doorway), with LO-HI random boxes "
        "and cylinders per room placed so the loader's solvability proof passes. The same seed "
        "and options give the same file, byte for byte. Defaults and ranges: "
        "config/world_generator.yaml. Exit 2 on bad input.")
    text = _help()
    g.add_argument("--seed", required=True, type=int, help=f"the world's seed{text['seed']}")
    g.add_argument("--rooms", type=int, help=f"rooms passed in order{text['rooms']}")
    g.add_argument("--size", type=float, help=f"m, side of each square room{text['size']}")
    g.add_argument("--obstacles", metavar="LO-HI", help=f"obstacles per room{text['obstacles']}")
    g.add_argument("--door-width", type=float, help=f"m, every doorway's gap{text['door_width']}")
    g.add_argument("--out", required=True, type=Path, help="world file to write, e.g. w.yaml")
    g.set_defaults(func=generate)


def _help() -> dict[str, str]:
    """' (default D, range LO..HI)' per option from the config ('' if it cannot be read: the
    command itself then names the problem)."""
    from idiotypic_robot.errors import InputError
    from idiotypic_robot.sim.world.generator import OPTION_NAMES, generator_config

    try:
        opts = generator_config()["options"]
    except InputError:
        return dict.fromkeys(OPTION_NAMES, "")
    out = {}
    for name in OPTION_NAMES:
        o = opts[name]
        default = o.get("default")
        if isinstance(default, list):
            default = "-".join(map(str, default))
        shown = f"default {default:g}, " if isinstance(default, float) else (
            f"default {default}, " if default is not None else "")
        out[name] = f" ({shown}range {o['min']}..{o['max']})"
    return out


OPTION_FLAGS = {"seed": "--seed", "rooms": "--rooms", "size": "--size",
                "obstacles": "--obstacles", "door_width": "--door-width"}


def generate(args: argparse.Namespace) -> int:
    from idiotypic_robot.errors import InputError
    from idiotypic_robot.outputs import write_output
    from idiotypic_robot.sim.world.generator import check_options, generate_world, parse_range

    raw = {"seed": args.seed}
    for name in ("rooms", "size", "door_width"):
        if getattr(args, name) is not None:
            raw[name] = getattr(args, name)
    if args.obstacles is not None:
        raw["obstacles"] = parse_range(args.obstacles)
    options = check_options(raw, OPTION_FLAGS.__getitem__)
    out: Path = args.out
    if out.is_dir():
        raise InputError(f"--out {out}: is a folder, expected a world file name")
    if not out.parent.is_dir():
        raise InputError(f"--out {out}: folder {out.parent} does not exist")
    if not os.access(out.parent, os.W_OK | os.X_OK):
        raise InputError(f"--out {out}: folder {out.parent} is not writable")
    write_output(out, generate_world(options), "world file")  # a reader never sees half
    print(f"{out}: {options.command()}", file=sys.stderr)
    return 0
