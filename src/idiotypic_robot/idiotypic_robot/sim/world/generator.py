"""Generated worlds: rooms on a grid passed in a random order, doorways, random obstacles.

`generate_world(options)` returns the text of a world file (format: worlds/README.md) that
`load_world` accepts: square rooms of side `size` on a self-avoiding route over the cells of
config/world_generator.yaml's grid (consecutive rooms share a wall, which holds their doorway),
LO-HI boxes and cylinders per room kept clear of the doorways, the start and the goal line,
redrawn until the loader's own solvability proof (sim/world/solvability.py) passes. The same options
give the same bytes. Every default, range and choice is in config/world_generator.yaml, read by
`generator_config`; `check_options` validates user options with one-line errors naming them.
"""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import yaml

from idiotypic_robot.errors import InputError
from idiotypic_robot.params.files import parse_yaml, read_mapping
from idiotypic_robot.paths import config_path
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.world import layout as lay
from idiotypic_robot.sim.world import solvability

CONFIG_FILE = "world_generator.yaml"
OPTION_NAMES = ("seed", "rooms", "size", "obstacles", "door_width")
CONFIG_KEYS = {
    "options", "grid", "outer_wall_thickness", "partition_thickness", "door_corner_margin",
    "room_names", "name_format", "finish_area", "blocking_thickness", "marker", "goal",
    "start_margin", "yaw_step_deg", "box_probability", "box_length", "box_width",
    "cylinder_radius", "wall_gap", "obstacle_gap", "door_clearance", "start_clearance",
    "goal_clearance", "placement_tries", "proof_attempts", "decimals",
}


def generator_config() -> dict[str, Any]:
    """config/world_generator.yaml, its keys checked (unknown or missing: one line)."""
    path = config_path(CONFIG_FILE)
    doc = read_mapping(path, CONFIG_KEYS)
    opts = doc["options"]
    if not isinstance(opts, dict) or set(opts) != set(OPTION_NAMES):
        raise InputError(f"{path}: options must give exactly {', '.join(OPTION_NAMES)}")
    if len(doc["room_names"]) < opts["rooms"]["max"]:
        raise InputError(f"{path}: room_names has fewer letters than options.rooms.max")
    return doc


@dataclass(frozen=True)
class WorldOptions:
    """What a generated world depends on (besides config/world_generator.yaml)."""

    seed: int
    rooms: int
    size: float
    obstacles: tuple[int, int]
    door_width: float

    def to_dict(self) -> dict[str, Any]:
        return {"seed": self.seed, "rooms": self.rooms, "size": self.size,
                "obstacles": list(self.obstacles), "door_width": self.door_width}

    def command(self) -> str:
        return (f"idiotypic world generate --seed {self.seed} --rooms {self.rooms} --size "
                f"{self.size:g} --obstacles {self.obstacles[0]}-{self.obstacles[1]} "
                f"--door-width {self.door_width:g}")


def parse_range(text: str) -> list[int] | str:
    """`LO-HI` -> [LO, HI]; the text itself when it is not two integers (check_options says)."""
    lo, sep, hi = text.partition("-")
    try:
        return [int(lo), int(hi)] if sep else text
    except ValueError:
        return text


def check_options(raw: Mapping[str, Any], label: Callable[[str], str],
                  cfg: dict[str, Any] | None = None) -> WorldOptions:
    """Options (missing ones from the config's defaults; `seed` is required) checked against
    config/world_generator.yaml; InputError "<label(name)> <value>: <why>" on the first bad one."""
    cfg = cfg if cfg is not None else generator_config()
    spec = cfg["options"]
    where = f"config/{CONFIG_FILE}"

    def bad(name: str, value: Any, why: str) -> InputError:
        return InputError(f"{label(name)} {value!r}: {why}")

    def integer(name: str, value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad(name, value, "must be an integer")
        lo, hi = spec[name]["min"], spec[name]["max"]
        if not lo <= value <= hi:
            raise bad(name, value, f"must be in {lo}..{hi} ({where})")
        return value

    def number(name: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or value != value:
            raise bad(name, value, "must be a number")
        lo, hi = spec[name]["min"], spec[name]["max"]
        if not lo <= value <= hi:
            raise bad(name, value, f"must be in [{lo:g}, {hi:g}] m ({where})")
        return float(value)

    if "seed" not in raw:
        raise InputError(f"{label('seed')}: missing (the world's seed)")
    seed = integer("seed", raw["seed"])
    rooms = integer("rooms", raw.get("rooms", spec["rooms"]["default"]))
    columns, rows = cfg["grid"]
    if rooms > columns * rows:
        raise bad("rooms", rooms, f"more than the {columns * rows} cells of the {columns} x "
                                  f"{rows} grid ({where})")
    size = number("size", raw.get("size", spec["size"]["default"]))
    obstacles = raw.get("obstacles", spec["obstacles"]["default"])
    if (not isinstance(obstacles, list | tuple) or len(obstacles) != 2
            or any(isinstance(v, bool) or not isinstance(v, int) for v in obstacles)):
        raise bad("obstacles", obstacles, "expected LO-HI, two integers (e.g. 3-5)")
    lo, hi = obstacles
    olo, ohi = spec["obstacles"]["min"], spec["obstacles"]["max"]
    if not (olo <= lo <= ohi and olo <= hi <= ohi):
        raise bad("obstacles", f"{lo}-{hi}", f"counts must be in {olo}..{ohi} per room ({where})")
    if lo > hi:
        raise bad("obstacles", f"{lo}-{hi}", f"LO {lo} is above HI {hi}")
    width = number("door_width", raw.get("door_width", spec["door_width"]["default"]))
    widest = size - 2.0 * cfg["door_corner_margin"]
    if width > widest:
        raise bad("door_width", width, f"too wide for a {size:g} m wall (at most size - 2 x "
                                       f"door_corner_margin = {widest:g} m, {where})")
    unknown = sorted(set(raw) - set(OPTION_NAMES))
    if unknown:
        raise InputError(f"{label(unknown[0])}: unknown option (known: {', '.join(OPTION_NAMES)})")
    return WorldOptions(seed, rooms, size, (lo, hi), width)


def world_sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def generate_world(options: WorldOptions, params: SimParams | None = None,
                   cfg: dict[str, Any] | None = None) -> str:
    """The world file's text; InputError (naming --obstacles) when no obstacle layout passes
    the solvability proof within `proof_attempts`."""
    from idiotypic_robot.sim.world.files import parse_world

    cfg = cfg if cfg is not None else generator_config()
    params = params if params is not None else SimParams.from_yaml()
    draw = lay.Draw(options.seed)
    columns, rows = cfg["grid"]
    cells = lay.route(draw, options.rooms, columns, rows)
    size, dec = options.size, cfg["decimals"]
    placed = [lay.doorway_point(draw, a, b, size, options.door_width,
                                cfg["door_corner_margin"], dec)
              for a, b in itertools.pairwise(cells)]
    doors = [at for at, _ in placed]
    start = _start(draw, cfg, cells[0], size)
    goal_line = _goal_line(cfg, cells[-1], placed[-1][1], size)
    inset = max(cfg["outer_wall_thickness"], cfg["partition_thickness"]) / 2 + cfg["wall_gap"]
    keep = _keepouts(cfg, cells, doors, start, goal_line)
    header = (f"# Generated by `{options.command()}`\n# (generator: config/{CONFIG_FILE}; "
              "format: worlds/README.md). Do not edit by hand; regenerate it.\n")
    obstacles = [_room(draw, cfg, options, cells, i, inset, keep) for i in range(len(cells))]
    failures: dict[int, int] = {}
    for _attempt in range(cfg["proof_attempts"]):
        doc = _document(cfg, options, cells, doors, start, goal_line, obstacles)
        text = header + dump_world(doc)
        try:
            world = parse_world(parse_yaml(text, "<generated world>"), "<generated world>",
                                params)
            leg = solvability.unsolved_leg_cached(world, text.encode("utf-8"), params)
        except InputError as exc:
            if "key 'goal" not in str(exc):
                raise
            leg = len(doors)  # the goal marker cannot be seen large enough: redraw the last room
        if leg is None:
            return text
        failures[leg] = failures.get(leg, 0) + 1
        redraw = {min(leg, len(cells) - 1)}
        if failures[leg] % 2 == 0 and leg + 1 < len(cells):
            redraw.add(leg + 1)  # the room beyond the doorway may be in the way too
        for i in sorted(redraw):
            obstacles[i] = _room(draw, cfg, options, cells, i, inset, keep)
    raise InputError(f"--obstacles {options.obstacles[0]}-{options.obstacles[1]}: no layout "
                     f"of seed {options.seed} passed the solvability proof in "
                     f"{cfg['proof_attempts']} attempts; give fewer obstacles or larger rooms")


def dump_world(doc: Mapping[str, Any]) -> str:
    """A world document as maze.yaml is written: one line per key, list item or mapping."""
    def flow(value: Any) -> str:
        text = yaml.safe_dump(value, default_flow_style=True, width=10**9,
                              sort_keys=False).strip()
        return text.removesuffix("...").strip()  # a plain scalar's document end marker

    lines = []
    for key, value in doc.items():
        if isinstance(value, list) and value and isinstance(value[0], dict):
            lines.append(f"{key}:")
            lines += [f"  - {flow(item)}" for item in value]
        elif isinstance(value, dict) and any(isinstance(v, dict | list) for v in value.values()):
            lines.append(f"{key}:")
            lines += [f"  {k}: {flow(v)}" for k, v in value.items()]
        else:
            lines.append(f"{key}: {flow(value)}")
    return "\n".join(lines) + "\n"


def _start(draw: lay.Draw, cfg: dict[str, Any], cell: lay.Cell, size: float) -> dict[str, float]:
    m, dec = cfg["start_margin"], cfg["decimals"]
    x0, y0 = cell[0] * size, cell[1] * size
    steps = round(360.0 / cfg["yaw_step_deg"])
    yaw = draw.integer(0, steps - 1) * cfg["yaw_step_deg"]
    return {"x": round(draw.uniform(x0 + m, x0 + size - m), dec),
            "y": round(draw.uniform(y0 + m, y0 + size - m), dec),
            "yaw_deg": float(yaw if yaw <= 180.0 else yaw - 360.0)}


def _goal_line(cfg: dict[str, Any], cell: lay.Cell, door_on_vertical_wall: bool, size: float
               ) -> list[list[float]]:
    """The final line across the last room, through its centre and parallel to the wall of
    its entry doorway, from wall to wall (its ends `goal.inset` inside the room's edges)."""
    cx, cy = (cell[0] + 0.5) * size, (cell[1] + 0.5) * size
    h = size / 2.0 - cfg["goal"]["inset"]
    dec = cfg["decimals"]
    if door_on_vertical_wall:
        return [[round(cx, dec), round(cy - h, dec)], [round(cx, dec), round(cy + h, dec)]]
    return [[round(cx - h, dec), round(cy, dec)], [round(cx + h, dec), round(cy, dec)]]


def _keepouts(cfg: dict[str, Any], cells: list[lay.Cell], doors: list[lay.Point],
              start: dict[str, float], goal_line: list[list[float]]) -> list[lay.Keepout]:
    out = []
    for i in range(len(cells)):
        discs = [(tuple(doors[j]), cfg["door_clearance"]) for j in (i - 1, i)
                 if 0 <= j < len(doors)]
        if i == 0:
            discs.append(((start["x"], start["y"]), cfg["start_clearance"]))
        capsules = []
        if i == len(cells) - 1:
            capsules.append((tuple(goal_line[0]), tuple(goal_line[1]), cfg["goal_clearance"]))
        out.append(lay.Keepout(tuple(discs), tuple(capsules)))
    return out


def _room(draw: lay.Draw, cfg: dict[str, Any], options: WorldOptions, cells: list[lay.Cell],
          i: int, inset: float, keep: list[lay.Keepout]) -> list[dict[str, Any]]:
    count = draw.integer(*options.obstacles)
    for _ in range(cfg["placement_tries"]):
        obs = lay.room_obstacles(draw, cfg, count, cells[i], options.size, inset, keep[i])
        if obs is not None:
            return obs
    raise InputError(f"--obstacles {options.obstacles[0]}-{options.obstacles[1]}: {count} "
                     f"obstacles find no place in a {options.size:g} m room clear of its "
                     "doorways, start and goal; give fewer obstacles or larger rooms")


def _document(cfg: dict[str, Any], options: WorldOptions, cells: list[lay.Cell],
              doors: list[lay.Point], start: dict[str, float],
              goal_line: list[list[float]], obstacles: list[list[dict[str, Any]]]
              ) -> dict[str, Any]:
    size = options.size
    names = cfg["room_names"]
    rooms = []
    for k, (c, r) in enumerate(cells):
        x0, y0, x1, y1 = c * size, r * size, (c + 1) * size, (r + 1) * size
        rooms.append({"name": names[k], "polygon": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]})
    walls = lay.walls(cells, size, cfg["outer_wall_thickness"], cfg["partition_thickness"])
    goal = cfg["goal"]
    return {
        "name": cfg["name_format"].format(seed=options.seed),
        "finish_area": cfg["finish_area"],
        "doorway_width": options.door_width,
        "blocking_thickness": cfg["blocking_thickness"],
        "marker_defaults": dict(cfg["marker"]),
        "start": start,
        "walls": [{"from": list(a), "to": list(b), "thickness": t} for a, b, t in walls],
        "obstacles": [ob for room in obstacles for ob in room],
        "rooms": rooms,
        "doorways": [{"from": names[k], "to": names[k + 1], "at": list(d), "marker": {}}
                     for k, d in enumerate(doors)],
        "goal": {"line": goal_line, "thickness": goal["thickness"],
                 "marker": {"size": goal["marker_size"], "height": goal["marker_height"]}},
    }
