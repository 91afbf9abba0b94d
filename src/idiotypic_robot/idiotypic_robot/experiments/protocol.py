"""Experiment protocols as data: load, validate and expand config/experiments/<name>.yaml.

A protocol expands into a deterministic list of run specs with stable run ids, so that a
results file can be resumed and checked against the protocol that produced it (by hash).
The schema is documented in config/experiments/README.md.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from idiotypic_robot.core.files import limits
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments import generated_worlds
from idiotypic_robot.headless.metrics import ScoreParams
from idiotypic_robot.params import table
from idiotypic_robot.params.files import named_file, read_mapping, read_yaml, resolve_named
from idiotypic_robot.params.spec import ParameterError, check_value
from idiotypic_robot.paths import PARATOPE_SUFFIX, WORLD_SUFFIX, config_path, world_path

REPORTS = ("summary", "main", "k1-sweep", "b-sweep", "params", "weak", "generalisation",
           "idiotope", "evolved")
TOP_KEYS = {"name", "description", "phi", "defaults", "groups", "report"}
RUN_KEYS = {"world", "system", "paratopes", "seeds", "k1", "b", "k2", "weak", "timeout", "mirror",
            "idiotope"}
FIXED_IDIOTOPE = table.IDIOTOPE_MODES[0]
GROUP_KEYS = RUN_KEYS | {"id", "label"}
SETTINGS_FILE = "settings.yaml"
SETTINGS_KEYS = {
    "score_file",
    "levels",
    "t_test",
    "drop_keys",
    "scheduler_timeout_s",
    "stable_b_range",
}


@dataclass(frozen=True)
class RunSpec:
    """One headless run: everything needed to build the runner's config (names, not paths)."""

    run_id: str
    protocol: str
    group: str
    label: str
    system: str
    world: str
    stage: str  # "first" (fresh paratope) or "mirror" (paratope from `depends_on`)
    paratope: str
    seed: int
    weak: bool
    k1: float
    b: float
    k2: float
    timeout: float | None
    phi: float
    depends_on: str | None = None
    # config files replaced for this run (path under config/ -> YAML document): a calibration
    # trial's parameters. Left out of to_dict when None, so protocol hashes stay as they were.
    config_files: dict[str, Any] | None = None
    # a generated world (experiments/generated_worlds.py): its generator options and, once
    # materialised, its file's sha256. Left out of to_dict when None, as config_files.
    world_generator: dict[str, Any] | None = None
    # "variable" (S4); None = fixed, left out of to_dict and the run id (ids, hashes as before)
    idiotope: str | None = None

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        for key in ("config_files", "world_generator", "idiotope"):
            if out[key] is None:
                del out[key]
        return out


@dataclass
class Protocol:
    name: str
    source: str
    document: dict[str, Any]
    phi: float
    runs: list[RunSpec] = field(default_factory=list)
    report: list[str] = field(default_factory=list)

    @property
    def hash(self) -> str:
        """Fingerprint of the expanded runs: a results dir from another protocol is refused."""
        blob = json.dumps(
            {"name": self.name, "runs": [r.to_dict() for r in self.runs]},
            sort_keys=True,
            separators=(",", ":"),
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


def load_settings(path: Path | None = None) -> dict[str, Any]:
    """Experiment-wide parameters (thresholds, phi source, test type) from settings.yaml."""
    path = path or config_path("experiments", SETTINGS_FILE)
    data = read_mapping(path, SETTINGS_KEYS)
    score = Path(data["score_file"])
    score = score if score.is_absolute() else config_path(*score.parts)
    data["score_path"] = score
    params = ScoreParams.from_yaml(score)  # the one reader of score.yaml (headless.metrics)
    data["good_score"], data["bad_score"] = params.good_score, params.bad_score
    if data["t_test"] not in ("welch", "student"):
        raise InputError(f"{path}: t_test {data['t_test']!r} must be 'welch' or 'student'")
    return data


def protocol_file(name_or_path: str) -> Path:
    """A protocol name (config/experiments/NAME.yaml) or a path to a YAML file."""
    path = named_file(name_or_path, "experiments", "protocol")
    if path is None or name_or_path == Path(SETTINGS_FILE).stem:  # settings: not a protocol
        known = ", ".join(available_protocols()) or "none"
        raise InputError(f"protocol {name_or_path!r}: unknown (known: {known})")
    return path


def available_protocols() -> list[str]:
    folder = config_path("experiments")
    if not folder.is_dir():
        return []
    return sorted(p.stem for p in folder.glob("*.yaml") if p.name != SETTINGS_FILE)


def _number(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"{where}: {key} {value!r} is not a finite number")
    return float(value)


def _param(where: str, name: str, value: Any) -> Any:
    """`value` checked as parameter `name` of params.table (as the nodes and the CLI do)."""
    try:
        return check_value(table.entry(name), value)
    except ParameterError as exc:
        raise InputError(f"{where}: {exc}") from None


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list) else [value]


def _seeds(where: str, value: Any) -> range | list[int]:
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise InputError(f"{where}: seeds {value!r} must be a count >= 1 or a list")
        # Lazy: the run count is checked (config/limits.yaml, far below table.SEED_MAX) before
        # anything is expanded, so every seed of range(value) is in the seed's range.
        return range(value)
    if not isinstance(value, list) or not value:
        raise InputError(f"{where}: seeds {value!r} must be a count >= 1 or a list of ints")
    seeds = [_param(where, "seed", s) for s in value]
    if len(set(seeds)) != len(seeds):
        raise InputError(f"{where}: seeds {value!r} repeat a seed")
    return seeds


def _name(where: str, key: str, value: Any) -> str:
    if not isinstance(value, str) or not value:
        raise InputError(f"{where}: {key} {value!r} must be a non-empty string")
    if key == "id" and "/" in value:
        raise InputError(f"{where}: id {value!r} must not contain '/' (run ids use it)")
    return value


def _resolve_phi(where: str, value: Any, settings: dict[str, Any]) -> float:
    """phi: a number fixed by the protocol, {from_results: DIR}, or (null) the config file."""
    if value is None:
        phi = ScoreParams.from_yaml(settings["score_path"]).phi
    elif isinstance(value, dict):
        if set(value) != {"from_results"}:
            raise InputError(f"{where} {value!r} must be a number, null or {{from_results: DIR}}")
        phi = phi_from_results(Path(str(value["from_results"])))
    else:
        phi = _number(where.rsplit(": ", 1)[0], "phi", value)
    if phi <= 0:
        raise InputError(f"{where} {phi!r} must be > 0")
    return phi


def phi_from_results(folder: Path) -> float:
    """phi = mean t / mean n_s over the finished runs of a pre-trials results dir (eq. 17)."""
    from idiotypic_robot.experiments.store import read_records

    records = [r for r in read_records(folder).values() if r["status"] == "ok"]
    if not records:
        raise InputError(f"{folder}: phi from_results: no successful runs")
    ts = [float(r["result"]["t"]) for r in records]
    ns = [float(r["result"]["stalls"]) for r in records]
    if sum(ns) == 0:
        raise InputError(f"{folder}: phi from_results: no stalls in any run (phi undefined)")
    return (sum(ts) / len(ts)) / (sum(ns) / len(ns))


def load_protocol(name_or_path: str, settings: dict[str, Any] | None = None) -> Protocol:
    """Read, validate and expand a protocol. Raises InputError naming file, key and value."""
    settings = settings or load_settings()
    path = protocol_file(name_or_path)
    doc = read_yaml(path, limits()["protocol_file_bytes"], "protocol file")
    return build_protocol(doc, str(path), settings)


def build_protocol(doc: Any, source: str, settings: dict[str, Any]) -> Protocol:
    if not isinstance(doc, dict):
        raise InputError(f"{source}: expected a mapping with keys name, groups, ...")
    for key in doc:
        if key not in TOP_KEYS:
            raise InputError(f"{source}: unknown key {key!r}")
    name = _name(source, "name", doc.get("name"))
    stem = Path(source).stem
    if stem != name and Path(source).parent == config_path("experiments"):
        raise InputError(f"{source}: name {name!r} differs from the file name {stem!r}")
    phi = _resolve_phi(f"{source}: phi", doc.get("phi"), settings)  # where names the key
    report = doc.get("report", ["summary"])
    if not isinstance(report, list):
        raise InputError(f"{source}: report {report!r} must be a list")
    for item in report:
        if item not in REPORTS:
            raise InputError(f"{source}: report {item!r} unknown (known: {', '.join(REPORTS)})")
    defaults = doc.get("defaults", {}) or {}
    if not isinstance(defaults, dict):
        raise InputError(f"{source}: defaults must be a mapping")
    for key in defaults:
        if key not in RUN_KEYS:
            raise InputError(f"{source}: defaults: unknown key {key!r}")
    groups = doc.get("groups")
    if not isinstance(groups, list) or not groups:
        raise InputError(f"{source}: groups must be a non-empty list")
    runs: list[RunSpec] = []
    seen_groups: set[str] = set()
    for index, group in enumerate(groups):
        if not isinstance(group, dict):
            raise InputError(f"{source}: groups[{index}] must be a mapping")
        where = f"{source}: groups[{index}]"
        for key in group:
            if key not in GROUP_KEYS:
                raise InputError(f"{where}: unknown key {key!r}")
        gid = _name(where, "id", group.get("id"))
        where = f"{source}: group {gid!r}"
        if gid in seen_groups:
            raise InputError(f"{where}: duplicate group id")
        seen_groups.add(gid)
        runs.extend(_expand_group(where, name, gid, {**defaults, **group}, phi,
                                  limits()["protocol_runs"] - len(runs)))
    ids = [r.run_id for r in runs]
    if len(set(ids)) != len(ids):
        dup = next(i for i in ids if ids.count(i) > 1)
        raise InputError(f"{source}: run id {dup!r} appears twice (overlapping groups)")
    return Protocol(name=name, source=source, document=doc, phi=phi, runs=runs, report=report)


def _expand_group(
    where: str, protocol: str, gid: str, g: dict[str, Any], phi: float, room: int
) -> list[RunSpec]:
    """The group's runs; InputError if they are more than `room` (what the run limit leaves)."""
    for key in ("world", "system", "paratopes", "seeds"):
        if key not in g:
            raise InputError(f"{where}: missing key {key!r}")
    system = _param(where, "system", g["system"])
    if isinstance(g["world"], dict):  # {generate: {...}}: one world per world seed
        worlds = generated_worlds.expand(where, g["world"])
        if g.get("mirror") is not None:
            raise InputError(f"{where}: mirror {g['mirror']!r} with a generated world: a "
                             "generated world has no mirror image (leave `mirror` out)")
    else:
        worlds = [(_name(where, "world", g["world"]), None)]
    paratopes = [_name(where, "paratopes", p) for p in _as_list(g["paratopes"])]
    seeds = _seeds(where, g["seeds"])
    # Defaults: the project's network.yaml, as for `idiotypic run`.
    k1s = [_param(where, "k1", v) for v in _as_list(g.get("k1", table.default("k1")))]
    bs = [_param(where, "b", v) for v in _as_list(g.get("b", table.default("b")))]
    k2 = _param(where, "k2", g.get("k2", table.default("k2")))
    weak = g.get("weak", table.default("learning") == "weak")
    if not isinstance(weak, bool):  # the learning scheme: weak (true) or strong (false)
        raise InputError(f"{where}: weak {weak!r} must be true or false")
    timeout = g.get("timeout")  # None: the runner's default (config/params/control.yaml)
    if timeout is not None:
        timeout = _param(where, "timeout", timeout)
    mirror = g.get("mirror")
    if mirror is not None:
        mirror = _name(where, "mirror", mirror)
    idiotope = _idiotope(where, g, system, mirror)
    label = str(g.get("label", gid))
    count = (len(worlds) * len(k1s) * len(bs) * len(paratopes) * len(seeds)
             * (1 if mirror is None else 2))
    if count > room:
        limit = limits()["protocol_runs"]
        before = f" (+ {limit - room} in the groups before it)" if room < limit else ""
        raise InputError(f"{where}: expands to {count} runs{before}, above the limit of {limit} "
                         "runs of a protocol (config/limits.yaml)")
    out: list[RunSpec] = []
    for (world, generator), k1, b, paratope, seed in itertools.product(worlds, k1s, bs,
                                                                      paratopes, seeds):
        base = RunSpec(
            run_id=_run_id(gid, world, paratope, seed, k1, b, idiotope), protocol=protocol,
            group=gid, label=label, system=system, world=world, stage="first",
            paratope=paratope, seed=seed, weak=weak, k1=k1, b=b, k2=k2, timeout=timeout,
            phi=phi, world_generator=generator, idiotope=idiotope,
        )
        out.append(base)
        if mirror is not None:
            out.append(RunSpec(**{
                **base.to_dict(),
                "run_id": _run_id(gid, mirror, paratope, seed, k1, b),
                "world": mirror,
                "stage": "mirror",
                "depends_on": base.run_id,
            }))
    return out


def _idiotope(where: str, g: dict[str, Any], system: str, mirror: str | None) -> str | None:
    """The group's idiotope mode: None (fixed, the default) or "variable" (S2/S3, no mirror)."""
    mode = _param(where, "idiotope", g.get("idiotope", table.default("idiotope")))
    if mode == FIXED_IDIOTOPE:
        return None
    if system == "S1":
        raise InputError(f"{where}: idiotope {mode!r} needs system S2 or S3 (S1 has no network)")
    if mirror is not None:
        raise InputError(f"{where}: idiotope {mode!r} with mirror: a Mirror run takes the Maze "
                         "run's final paratope only, not its idiotope; give no mirror")
    return mode


def _run_id(gid: str, world: str, paratope: str, seed: int, k1: float, b: float,
            idiotope: str | None = None) -> str:
    rid = f"{gid}/{Path(world).stem}/{Path(paratope).stem}/s{seed}/k1={k1:.3f}/b={b:g}"
    return f"{rid}/idiotope={idiotope}" if idiotope else rid


def resolve_world(name: str) -> Path:
    """A world name (`maze` or `maze.yaml` under worlds/) or a path."""
    return resolve_named(name, world_path(), WORLD_SUFFIX)


def resolve_paratope(name: str) -> Path:
    """A paratope name (config/paratope/NAME.csv) or a path to a CSV."""
    return resolve_named(name, config_path("paratope"), PARATOPE_SUFFIX)


def runner_config(
    spec: RunSpec, paratope_matrix: list[list[float]] | None = None, keep_trajectory: bool = False
) -> dict:
    """The config dict of `run_headless` for one spec (Mirror runs get the Maze matrix)."""
    config: dict[str, Any] = {
        "keep_trajectory": keep_trajectory,
        "world": str(generated_worlds.world_file(spec.world_generator) if spec.world_generator
                     else resolve_world(spec.world)),
        "system": spec.system,
        "seed": spec.seed,
        "weak": spec.weak,
        "k1": spec.k1,
        "b": spec.b,
        "k2": spec.k2,
        "timeout": spec.timeout,
        "phi": spec.phi,
        "idiotope_mode": spec.idiotope or FIXED_IDIOTOPE,
    }
    if spec.config_files:
        config["config_files"] = spec.config_files
    if paratope_matrix is not None:
        config["paratope_matrix"] = paratope_matrix
    else:
        config["paratope"] = str(resolve_paratope(spec.paratope))
    return config
