"""Generated worlds in protocols: `world: {generate: {seeds: [...], rooms, size, ...}}`.

A group's `world` may ask for generated worlds (sim/world/generator.py): it expands into one
world per seed, each run spec naming its world's generator options in `world_generator`.
Before runs start, `materialise` generates each world once (or, resuming a results dir, takes
the file that dir already holds), adds the file's sha256 to every spec (so the protocol hash,
and each run's record, say exactly which world a result came from) and `write_worlds` stores
the files content-addressed in the results dir (`worlds/<sha256[:16]>.yaml`, listed in
meta.json under `generated_worlds`). Workers read the world from the content-addressed cache
(`$IDIOTYPIC_CACHE_DIR/worlds/<sha256>.yaml`), regenerating and checking it where it is missing
(a Dask worker on another host).
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration import checks
from idiotypic_robot.sim.world.generator import (
    WorldOptions,
    check_options,
    generate_world,
    generator_config,
    world_sha256,
)
from idiotypic_robot.sim.world.solvability import cache_dir

WORLD_KEYS = {"generate"}
GENERATE_KEYS = {"seeds", "rooms", "size", "obstacles", "door_width"}
SUBDIR = "worlds"
FILE_HASH_CHARS = 16  # of the sha256 in a results dir's world file name


def expand(where: str, value: Any) -> list[tuple[str, dict[str, Any]]]:
    """(world name, generator options) per seed of a `world: {generate: {...}}` mapping."""
    if not isinstance(value, dict) or set(value) != WORLD_KEYS:
        raise InputError(f"{where}: world {value!r} must be a file name or "
                         "{generate: {seeds: [...], ...}}")
    gen = checks.entry(f"{where}: world.generate", value["generate"], GENERATE_KEYS,
                       "the generator's options")
    seeds = gen.get("seeds")
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds >= 1:
        seeds = list(range(seeds))
    if not isinstance(seeds, list) or not seeds:
        raise InputError(f"{where}: world.generate.seeds {seeds!r} must be a count >= 1 or a "
                         "non-empty list of world seeds")
    if len(set(map(repr, seeds))) != len(seeds):
        raise InputError(f"{where}: world.generate.seeds {seeds!r} repeat a seed")
    cfg = generator_config()
    out = []
    for seed in seeds:
        raw = {**{k: v for k, v in gen.items() if k != "seeds"}, "seed": seed}
        opts = check_options(raw, lambda name: f"{where}: world.generate.{name}", cfg)
        out.append((cfg["name_format"].format(seed=opts.seed), opts.to_dict()))
    return out


def options_of(gen: dict[str, Any]) -> WorldOptions:
    """The WorldOptions a spec's `world_generator` names (its sha256, if any, left aside)."""
    return WorldOptions(int(gen["seed"]), int(gen["rooms"]), float(gen["size"]),
                        (int(gen["obstacles"][0]), int(gen["obstacles"][1])),
                        float(gen["door_width"]))


def _key(gen: dict[str, Any]) -> str:
    return json.dumps(options_of(gen).to_dict(), sort_keys=True)


def results_file(sha: str) -> str:
    """A world's file in a results dir, relative to it."""
    return f"{SUBDIR}/{sha[:FILE_HASH_CHARS]}.yaml"


def materialise(protocol: Any, folder: Path) -> tuple[Any, list[dict[str, Any]]]:
    """The protocol with each generated world's sha256 in its specs, and the worlds (options,
    sha256, file, text). A results dir's meta.json names the worlds it already holds: those are
    reused as they are (resume with the same worlds), the others generated."""
    held = _held(folder)
    worlds: dict[str, dict[str, Any]] = {}
    for spec in protocol.runs:
        gen = spec.world_generator
        if gen is None or _key(gen) in worlds:
            continue
        key = _key(gen)
        text = held.get(key)
        if text is None:
            text = generate_world(options_of(gen))
        sha = world_sha256(text)
        _cache(sha, text)
        worlds[key] = {**options_of(gen).to_dict(), "sha256": sha, "file": results_file(sha),
                       "text": text}
    if not worlds:
        return protocol, []
    runs = [spec if spec.world_generator is None else replace(
        spec, world_generator={**options_of(spec.world_generator).to_dict(),
                               "sha256": worlds[_key(spec.world_generator)]["sha256"]})
        for spec in protocol.runs]
    return replace(protocol, runs=runs), list(worlds.values())


def _held(folder: Path) -> dict[str, str]:
    """Options key -> text of the generated worlds a results dir holds (intact files only)."""
    try:
        meta = json.loads((folder / "meta.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    out = {}
    for entry in meta.get("generated_worlds", []) if isinstance(meta, dict) else []:
        try:
            text = (folder / entry["file"]).read_text(encoding="utf-8")
            key = _key(entry)
        except (OSError, KeyError, TypeError, ValueError):
            continue
        if world_sha256(text) == entry.get("sha256"):
            out[key] = text
    return out


def write_worlds(folder: Path, worlds: list[dict[str, Any]]) -> None:
    """Each world's file into the results dir (content-addressed: an existing one is kept)."""
    for world in worlds:
        path = folder / world["file"]
        if path.is_file() and world_sha256(path.read_text(encoding="utf-8")) == world["sha256"]:
            continue
        try:
            _write(path, world["text"])
        except OSError as exc:
            raise InputError(f"{path}: cannot write the generated world ({exc.strerror})") \
                from None


def meta_entries(worlds: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """What meta.json records of each world (all but its text)."""
    return [{k: v for k, v in w.items() if k != "text"} for w in worlds]


def world_file(gen: dict[str, Any]) -> Path:
    """The file of a spec's generated world (after `materialise`): the cache's copy, made
    again from the options if missing; InputError if the options no longer give that file."""
    sha = gen.get("sha256")
    if not isinstance(sha, str):
        raise InputError(f"generated world {gen!r}: no sha256 (materialise the protocol first)")
    path = cache_dir() / SUBDIR / f"{sha}.yaml"
    if path.is_file():
        return path
    text = generate_world(options_of(gen))
    if world_sha256(text) != sha:
        raise InputError(f"generated world seed {gen['seed']}: this generator makes a file with "
                         f"sha256 {world_sha256(text)[:16]}, the results name {sha[:16]} "
                         "(generator or config/world_generator.yaml changed)")
    _cache(sha, text)
    return path


def _cache(sha: str, text: str) -> None:
    path = cache_dir() / SUBDIR / f"{sha}.yaml"
    if path.is_file():
        return
    try:
        _write(path, text)
    except OSError as exc:
        raise InputError(f"{path}: cannot write the generated world ({exc.strerror}); set "
                         "IDIOTYPIC_CACHE_DIR to a writable folder") from None


def _write(path: Path, text: str) -> None:
    """Atomically (a concurrent reader sees the whole file or none)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".yaml")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
