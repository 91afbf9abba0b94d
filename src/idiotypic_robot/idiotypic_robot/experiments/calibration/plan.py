"""A calibration file (config/calibration/NAME.yaml): load, validate, expand into trial runs.

What it may say, and what it may not: it runs S1 alone (the paper set its free values in
pre-trials with S1), on seeds no experiment protocol uses, with at least MIN_RUNS_PER_TRIAL
runs a trial. Every problem is one InputError naming the file, field and value.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration import checks
from idiotypic_robot.experiments.calibration.gating import Gate, parse_gate, parse_prune
from idiotypic_robot.experiments.calibration.objective import Target, parse_target
from idiotypic_robot.experiments.calibration.parameters import (
    FreeParameter,
    dependency_order,
    documents,
    parse_parameter,
    value_range,
)
from idiotypic_robot.experiments.inputs import check_paratope, check_world, load_problem
from idiotypic_robot.experiments.protocol import (
    RunSpec,
    _name,
    _number,
    _seeds,
    available_protocols,
    load_protocol,
    load_settings,
    protocol_file,
    resolve_paratope,
    resolve_world,
)
from idiotypic_robot.params.files import named_file
from idiotypic_robot.paths import config_path

MIN_RUNS_PER_TRIAL = 20  # issue 9: a trial's measures average over at least this many runs
SYSTEM = "S1"  # the only system a calibration runs
TOP_KEYS = {
    "name", "description", "system", "world", "paratopes", "seeds", "runs_per_trial", "timeout",
    "parameters", "targets", "objective", "search",
}
SEARCH_KEYS = {"sampler", "seed", "startup_trials", "multivariate", "trials", "batch"}
OPTIONAL_SEARCH_KEYS = {"prune", "start_at_base"}
OBJECTIVE_KEYS = {"missing_error"}
OPTIONAL_OBJECTIVE_KEYS = {"finish_gate", "gate_offset"}
# `file: world` in a parameter: a key of the calibration's world file (its layout: scale,
# obstacle_scale, doorway_width, ...); each trial's world is written content-addressed.
WORLD_FILE = "world"
SAMPLERS = ("tpe", "random")
NOT_CALIBRATED = {"params/network.yaml": "the network (system, k1, b, k2, learning, idiotope) "
                  "is not calibrated: S1 does not use it and S2/S3 are never run here (only "
                  "its zero_match, which S1 uses too, may be searched)"}
# Keys of a NOT_CALIBRATED file that may be searched: the every-T1 = 0 reading (SPEC section 5).
CALIBRATED_KEYS = {"params/network.yaml": ("zero_match",)}


@dataclass(frozen=True)
class SearchSettings:
    sampler: str
    seed: int
    startup_trials: int
    multivariate: bool
    trials: int  # default of --trials: trials the study should hold when done
    batch: int  # trials asked and run at once (their runs share the workers)
    pruner: str = "none"  # "median": Optuna's MedianPruner after each rung of after_runs
    after_runs: tuple[int, ...] = ()  # rungs: runs done when a trial's progress is judged
    prune_startup_trials: int = 0  # trials run whole before any is pruned
    start_at_base: bool = False  # the first trial takes the base files' values (where it can)


@dataclass
class CalibrationPlan:
    source: str
    text: str  # the file as written (copied into the output dir)
    document: dict[str, Any]  # the file as read
    name: str
    world: str
    paratopes: list[str]
    seeds: list[int]
    timeout: float | None
    parameters: list[FreeParameter]  # enabled ones, each after the one it is a factor of
    disabled: list[str]
    targets: list[Target]
    missing_error: float
    gate: Gate
    search: SearchSettings
    bases: dict[str, Any]  # file under config/ -> its document, for every file parameters touch
    network: dict[str, float]  # k1, b, k2 of config/params/network.yaml (S1 ignores them)
    phi: float

    @property
    def runs_per_trial(self) -> int:
        return len(self.paratopes) * len(self.seeds)

    @property
    def hash(self) -> str:
        """The calibration file's contents and the base documents: a study is resumed only
        with both unchanged (comments, the description and search.trials may change)."""
        plan = {k: v for k, v in self.document.items() if k != "description"}
        plan["search"] = {k: v for k, v in plan["search"].items() if k != "trials"}
        blob = json.dumps({"plan": plan, "bases": self.bases}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def trial_world(self, values: Mapping[str, Any]) -> str:
        """The world a trial runs in: the calibration's, or (world parameters) its document
        with the trial's values, written content-addressed to the cache (a path)."""
        files = documents(self.parameters, values, self.bases)
        if WORLD_FILE not in files:
            return str(resolve_world(self.world))
        return str(write_trial_world(files[WORLD_FILE]))

    def run_specs(self, trial: int, values: Mapping[str, Any]) -> list[RunSpec]:
        """The trial's runs, seed by seed (each seed's runs cover every paratope: a rung of
        the pruner sees them all)."""
        files = documents(self.parameters, values, self.bases)
        world = self.world
        if WORLD_FILE in files:
            world = str(write_trial_world(files.pop(WORLD_FILE)))
        group = trial_id(trial)
        return [
            RunSpec(
                run_id=f"{group}/{Path(self.world).stem}/{Path(paratope).stem}/s{seed}",
                protocol=self.name, group=group, label=group, system=SYSTEM, world=world,
                stage="first", paratope=paratope, seed=seed, weak=False, timeout=self.timeout,
                phi=self.phi, config_files=files or None, **self.network,
            )
            for seed in self.seeds
            for paratope in self.paratopes
        ]


def write_trial_world(document: Any) -> Path:
    """A trial's world document as a file named by its content in the cache's worlds/."""
    import yaml

    from idiotypic_robot.sim.world.solvability import cache_dir

    text = yaml.safe_dump(document, sort_keys=False)
    sha = hashlib.sha256(text.encode()).hexdigest()
    path = cache_dir() / "worlds" / f"calibration-{sha[:16]}.yaml"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
    return path


def trial_id(number: int) -> str:
    return f"trial-{number:04d}"


def calibration_file(name_or_path: str) -> Path:
    """A path, or a name under config/calibration/; an experiment protocol's name is refused."""
    path = named_file(name_or_path, "calibration", "calibration file")
    if path is not None:
        return path
    if name_or_path in available_protocols():
        _refuse_protocol(str(protocol_file(name_or_path)), None)
    raise InputError(f"calibration file {name_or_path!r}: no such file (nor "
                     f"config/calibration/{name_or_path}.yaml)")


def _refuse_protocol(source: str, doc: Any) -> None:
    """An experiment protocol given to calibrate: name the S2/S3 groups it would run."""
    if doc is None:
        from idiotypic_robot.params.files import read_yaml

        doc = read_yaml(source)
    groups = doc.get("groups") if isinstance(doc, Mapping) else None
    defaults = (doc.get("defaults") or {}) if isinstance(doc, Mapping) else {}
    for index, group in enumerate(groups if isinstance(groups, list) else []):
        system = {**defaults, **group}.get("system") if isinstance(group, Mapping) else None
        if system != SYSTEM:
            raise InputError(f"{source}: groups[{index}].system {system!r}: calibrate runs S1 "
                             "only (this is an experiment protocol; give a calibration file)")
    raise InputError(f"{source}: groups: an experiment protocol, not a calibration file "
                     "(config/calibration/)")


def _base_documents(source: str, entries: Mapping[str, Any], world: str) -> dict[str, Any]:
    from idiotypic_robot.params.files import read_yaml

    bases: dict[str, Any] = {}
    for name, entry in entries.items():
        file = entry.get("file") if isinstance(entry, Mapping) else None
        if not isinstance(file, str) or not entry.get("enabled", True):
            continue
        if file in NOT_CALIBRATED and entry.get("key") not in CALIBRATED_KEYS.get(file, ()):
            raise InputError(f"{source}: parameters.{name}.file: {file!r}: "
                             f"{NOT_CALIBRATED[file]}")
        if file in bases:
            continue
        if file == WORLD_FILE:
            bases[file] = read_yaml(resolve_world(world))
            continue
        path = config_path(*Path(file).parts)
        if Path(file).is_absolute() or ".." in Path(file).parts or not path.is_file():
            continue  # parse_parameter names it as unknown
        bases[file] = read_yaml(path)
    return bases


def _check_seeds(source: str, seeds: Sequence[int], what: str = "calibration") -> None:
    """Calibration (or an evolution's training) seeds must be disjoint from the seeds of every
    experiment protocol."""
    settings = load_settings()
    clashes = []
    for name in available_protocols():
        protocol = load_protocol(name, settings)
        shared = sorted(set(seeds) & {r.seed for r in protocol.runs})
        if shared:
            clashes.append(f"{name!r} ({protocol.source}: {shared})")
    if clashes:
        raise InputError(f"{source}: seeds: used by protocol {', '.join(clashes)}; {what} "
                         "seeds must be disjoint from every evaluation seed")


def _search(source: str, doc: Any, runs: int) -> SearchSettings:
    where = f"{source}: search"
    doc = checks.entry(where, doc, SEARCH_KEYS | OPTIONAL_SEARCH_KEYS,
                       ", ".join(sorted(SEARCH_KEYS)))
    for key in SEARCH_KEYS:
        if key not in doc:
            raise InputError(f"{where}: missing key {key!r}")
    if doc["sampler"] not in SAMPLERS:
        raise InputError(f"{where}.sampler: {doc['sampler']!r} must be one of "
                         f"{', '.join(SAMPLERS)}")
    ints = {}
    for key, least in (("seed", 0), ("startup_trials", 0), ("trials", 1), ("batch", 1)):
        value = doc[key]
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise InputError(f"{where}.{key}: {value!r} must be an integer >= {least}")
        ints[key] = value
    if not isinstance(doc["multivariate"], bool):
        raise InputError(f"{where}.multivariate: {doc['multivariate']!r} must be true or false")
    prune = parse_prune(f"{where}.prune", doc["prune"], runs) if "prune" in doc else {}
    start = doc.get("start_at_base", False)
    if not isinstance(start, bool):
        raise InputError(f"{where}.start_at_base: {start!r} must be true or false")
    return SearchSettings(sampler=doc["sampler"], multivariate=doc["multivariate"], **ints,
                          **prune, start_at_base=start)


def load_plan(name_or_path: str, *, min_runs: int = MIN_RUNS_PER_TRIAL) -> CalibrationPlan:
    """Read and check a calibration file. `min_runs` is lowered only by the tests."""
    from idiotypic_robot.core.config import network_params
    from idiotypic_robot.params.files import read_yaml

    path = calibration_file(name_or_path)
    source = str(path)
    doc = read_yaml(path)
    if not isinstance(doc, Mapping):
        raise InputError(f"{source}: expected a mapping with keys name, parameters, targets, ...")
    if "groups" in doc:
        _refuse_protocol(source, doc)
    for key in doc:
        if key not in TOP_KEYS:
            raise InputError(f"{source}: unknown key {key!r}")
    system = doc.get("system", SYSTEM)
    if system != SYSTEM:
        raise InputError(f"{source}: system {system!r}: calibrate runs S1 only (the paper set "
                         "its free values in pre-trials with S1; S2/S3 are never calibrated)")
    for key in ("name", "world", "paratopes", "seeds", "runs_per_trial", "parameters",
                "targets", "objective", "search"):
        if key not in doc:
            raise InputError(f"{source}: missing key {key!r}")
    name = _name(source, "name", doc["name"])
    world = _name(source, "world", doc["world"])
    loaded = check_world(source, "world", world)
    if not isinstance(doc["paratopes"], list) or not doc["paratopes"]:
        raise InputError(f"{source}: paratopes {doc['paratopes']!r} must be a non-empty list")
    paratopes = [_name(source, "paratopes", p) for p in doc["paratopes"]]
    for p in paratopes:
        check_paratope(source, "paratopes", p)
    seeds = _seeds(source, doc["seeds"])
    runs = doc["runs_per_trial"]
    if isinstance(runs, bool) or not isinstance(runs, int):
        raise InputError(f"{source}: runs_per_trial {runs!r} must be an integer")
    if runs < min_runs:
        raise InputError(f"{source}: runs_per_trial {runs} is fewer than {min_runs} "
                         "(the least a trial's measures may average over)")
    if runs != len(paratopes) * len(seeds):
        raise InputError(f"{source}: runs_per_trial {runs} is not paratopes x seeds "
                         f"({len(paratopes)} x {len(seeds)} = {len(paratopes) * len(seeds)})")
    _check_seeds(source, seeds)
    timeout = doc.get("timeout")
    if timeout is not None:
        timeout = _number(source, "timeout", timeout)
        if timeout <= 0:
            raise InputError(f"{source}: timeout {timeout!r} must be > 0 simulated seconds")

    entries = doc["parameters"]
    if not isinstance(entries, Mapping) or not entries:
        raise InputError(f"{source}: parameters must be a non-empty mapping NAME -> entry")
    bases = _base_documents(source, entries, world)
    parsed = [parse_parameter(f"{source}: parameters.{n}", str(n), e, bases)
              for n, e in entries.items()]
    ordered = dependency_order(f"{source}: parameters", parsed)
    if not ordered:
        raise InputError(f"{source}: parameters: none is enabled")
    _check_ranges(source, ordered, bases, loaded, paratopes[0])

    targets_doc = doc["targets"]
    if not isinstance(targets_doc, Mapping) or not targets_doc:
        raise InputError(f"{source}: targets must be a non-empty mapping NAME -> entry")
    targets = [parse_target(f"{source}: targets.{n}", str(n), e) for n, e in targets_doc.items()]
    if sum(t.weight for t in targets) <= 0:
        raise InputError(f"{source}: targets: the weights sum to 0")
    objective = doc["objective"]
    if (not isinstance(objective, Mapping) or not set(objective) >= OBJECTIVE_KEYS
            or set(objective) - OBJECTIVE_KEYS - OPTIONAL_OBJECTIVE_KEYS):
        raise InputError(f"{source}: objective {objective!r} must be {{missing_error: NUMBER}} "
                         "(optionally with finish_gate, gate_offset)")
    missing_error = _number(f"{source}: objective", "missing_error", objective["missing_error"])
    if missing_error < 0:
        raise InputError(f"{source}: objective.missing_error {missing_error!r} must be >= 0")

    settings = load_settings()
    phi = _number(str(settings["score_path"]), "phi", read_yaml(settings["score_path"]).get("phi"))
    net = network_params()
    return CalibrationPlan(
        source=source, text=path.read_text(), document=dict(doc), name=name, world=world,
        paratopes=paratopes, seeds=seeds, timeout=timeout, parameters=ordered,
        disabled=[p.name for p in parsed if not p.enabled], targets=targets,
        missing_error=missing_error, gate=parse_gate(f"{source}: objective", objective),
        search=_search(source, doc["search"], runs), bases=bases,
        network={"k1": net.k1, "b": net.b, "k2": net.k2}, phi=phi,
    )


def _check_ranges(
    source: str, params: Sequence[FreeParameter], bases: Mapping[str, Any], world: Any,
    paratope: str,
) -> None:
    """A sampled value keeps the sign of the value it replaces (a reverse antibody stays
    reverse, a right turn stays right), and the extreme values pass the files' own loaders."""
    ranges = value_range(params)
    for p in params:
        if p.name not in ranges or not isinstance(p.base, int | float) or p.base == 0:
            continue
        lo, hi = ranges[p.name]
        if (p.base > 0 and lo < 0) or (p.base < 0 and hi > 0):
            raise InputError(f"{source}: parameters.{p.name}: values {lo:g}..{hi:g} change the "
                             f"sign of {p.address} ({p.base!r}); a calibrated value keeps it")
    lows = {name: lo for name, (lo, _) in ranges.items()}
    highs = {name: hi for name, (_, hi) in ranges.items()}
    choices = [p for p in params if p.kind == "choice"]
    first = {p.name: next(iter((p.choices or {}).values())) for p in choices}
    cases = [("low", {**lows, **first}), ("high", {**highs, **first})]
    for p in choices:
        for label, value in (p.choices or {}).items():
            cases.append((f"choice {label!r}", {**lows, **first, p.name: value}))
    run = (world, str(resolve_paratope(paratope)))
    for what, values in cases:
        # A trial world out of the loader's reach (a doorway blocked, say) is a trial that
        # cannot be run, not a malformed calibration file: those are recorded per trial.
        problem = _load_problem(_config_files(params, values, bases), *run)
        if problem is None:
            continue
        # name the parameter whose extreme alone is refused (those of the file named first)
        suspects = sorted(params, key=lambda p: f"config/{p.address.file}" not in problem)
        for p in suspects:
            alone = {p.name: values[p.name]}
            if _load_problem(_config_files(params, alone, bases), *run) is not None:
                raise InputError(f"{source}: parameters.{p.name}: {what} value "
                                 f"{values[p.name]!r} is refused: {problem}")
        raise InputError(f"{source}: parameters: all at their {what} values are refused: "
                         f"{problem}")


def _config_files(params: Sequence[FreeParameter], values: Mapping[str, Any],
                  bases: Mapping[str, Any]) -> dict[str, Any]:
    files = documents(params, values, bases)
    files.pop(WORLD_FILE, None)
    return files


def _load_problem(files: Mapping[str, Any], world: Any, paratope: str) -> str | None:
    """What the runner's loaders say of an S1 run with these config files (None: they load)."""
    from idiotypic_robot.headless.runner import RunConfig

    config = RunConfig(world=str(world.source), system=SYSTEM, paratope=paratope,
                       keep_trajectory=False)
    return load_problem(config, world, files)
