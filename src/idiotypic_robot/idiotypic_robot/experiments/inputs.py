"""Every file a protocol, calibration or evolution file names, read and checked up front.

`idiotypic experiment`, `calibrate` and `evolve` call these before anything is submitted or
written: each world is loaded by the simulator's loader, each paratope by the table reader,
and one run per distinct set of run values (system, idiotope mode, config files replaced) is
built by the headless runner, which reads every params file, the antibody table and the
idiotope file. A bad file is one InputError naming the file that named it, the key and the
reason (a binary paratope, a world that is not YAML): no run starts, no output dir is made.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.protocol import (
    FIXED_IDIOTOPE,
    Protocol,
    RunSpec,
    resolve_paratope,
    resolve_world,
)


def check_world(where: str, key: str, name: str) -> Any:
    """The world `name` (worlds/NAME or a path) loaded, or one line naming `where` and `key`."""
    from idiotypic_robot.sim import load_world

    path = resolve_world(name)
    if not path.is_file():
        raise InputError(f"{where}: {key} {name!r}: no file {path}")
    try:
        return load_world(path)
    except InputError as exc:
        raise InputError(f"{where}: {key} {name!r}: {exc}") from None


def check_paratope(where: str, key: str, name: str) -> Path:
    """The paratope file of `name` (config/paratope/NAME.csv or a path), read and checked."""
    from idiotypic_robot.core.tables import read_paratope

    path = resolve_paratope(name)
    if not path.is_file():
        raise InputError(f"{where}: {key} {name!r}: no file {path}")
    try:
        read_paratope(path)
    except InputError as exc:
        raise InputError(f"{where}: {key} {name!r}: {exc}") from None
    return path


def check_run(where: str, spec: RunSpec, world: Any, paratope: Path | None) -> None:
    """Build (not run) the headless run of `spec`: every params file, the antibody table, the
    idiotope file and the spec's replaced config files are read by their own loaders."""
    from idiotypic_robot.headless.runner import RunConfig

    config = RunConfig(world=str(world.source), system=spec.system, weak=spec.weak,
                       paratope=None if paratope is None else str(paratope),
                       paratope_matrix=_zero_paratope() if paratope is None else None,
                       seed=spec.seed, k1=spec.k1, b=spec.b, k2=spec.k2, timeout=spec.timeout,
                       phi=spec.phi, idiotope_mode=spec.idiotope or FIXED_IDIOTOPE,
                       keep_trajectory=False)
    problem = load_problem(config, world, spec.config_files)
    if problem is not None:
        raise InputError(f"{where}: {problem}")


def load_problem(config: Any, world: Any, files: Mapping[str, Any] | None) -> str | None:
    """What the runner's loaders say of a run of `config` on the loaded `world` with the config
    files `files` replaced (None: everything loads). A replaced file is named as config/...,
    not as its temporary copy."""
    from idiotypic_robot.headless.runner import HeadlessRun
    from idiotypic_robot.paths import config_overlay

    folder = None
    try:
        with config_overlay(files) as folder:
            HeadlessRun(config, world)
    except InputError as exc:
        return str(exc).replace(str(folder), "config") if folder else str(exc)
    return None


def _zero_paratope() -> list[list[float]]:
    from idiotypic_robot.core.tables import N_ANTIBODIES, N_ANTIGENS

    return [[0.0] * N_ANTIGENS for _ in range(N_ANTIBODIES)]


def _distinct(specs: Iterable[RunSpec]) -> list[RunSpec]:
    """One spec per distinct set of what the runner's loaders read (world and paratope aside)."""
    seen: dict[str, RunSpec] = {}
    for spec in specs:
        key = json.dumps([spec.system, spec.idiotope, spec.weak, spec.k1, spec.b, spec.k2,
                          spec.timeout, spec.config_files], sort_keys=True, default=str)
        seen.setdefault(key, spec)
    return list(seen.values())


def check_inputs(protocol: Protocol) -> None:
    """Every world, paratope and config file the protocol's runs read, before the first run."""
    where = protocol.source
    worlds = {}
    for name in sorted({r.world for r in protocol.runs if r.world_generator is None}):
        worlds[name] = check_world(where, "world", name)
    paratopes = {name: check_paratope(where, "paratopes", name)
                 for name in sorted({r.paratope for r in protocol.runs if r.stage == "first"})}
    fixed = [r for r in protocol.runs if r.world_generator is None and r.stage == "first"]
    for spec in _distinct(fixed):
        check_run(f"{where}: group {spec.group!r}", spec, worlds[spec.world],
                  paratopes[spec.paratope])
