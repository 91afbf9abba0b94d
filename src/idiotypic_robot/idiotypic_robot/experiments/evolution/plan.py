"""An evolution file (config/evolution/NAME.yaml): load, check strictly, expand into runs.

Every key is known and every value checked; a problem is one InputError naming the file, the
key and the value. The training seeds must be disjoint from every experiment protocol's
(the evolved paratope is judged on those).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration import checks
from idiotypic_robot.experiments.calibration.plan import _check_seeds
from idiotypic_robot.experiments.evolution.ga import CROSSOVERS, GAParams
from idiotypic_robot.experiments.inputs import check_paratope, check_run, check_world
from idiotypic_robot.experiments.protocol import (
    RunSpec,
    _name,
    _param,
    _resolve_phi,
    _seeds,
    load_settings,
    resolve_paratope,
    resolve_world,
)
from idiotypic_robot.params import table
from idiotypic_robot.params.files import named_file, read_text

TOP_KEYS = {"name", "description", "training", "ga"}
TRAINING_KEYS = {"system", "worlds", "seeds", "timeout"}
GA_KEYS = {"seed", "population", "generations", "include", "elites", "tournament", "crossover",
           "crossover_rate", "mutation_rate", "mutation_sigma"}
MIN_POPULATION = 2


@dataclass
class EvolutionPlan:
    source: str
    text: str  # the file as written (copied into the output dir)
    document: dict[str, Any]
    name: str
    system: str
    worlds: list[str]
    seeds: list[int]
    timeout: float | None
    seed: int  # the GA's generator
    generations: int  # default of --generations
    include: list[str]  # paratopes put into the initial population
    ga: GAParams
    network: dict[str, Any]  # k1, b, k2, weak of config/params/network.yaml
    phi: float
    inputs: dict[str, str]  # world and included paratope files -> their text (hashed)

    @property
    def runs_per_individual(self) -> int:
        return len(self.worlds) * len(self.seeds)

    @property
    def hash(self) -> str:
        """The file (but its description and ga.generations, which --generations overrides),
        its worlds, included paratopes, phi and network values: a resume needs them unchanged."""
        doc = {k: v for k, v in self.document.items() if k != "description"}
        doc["ga"] = {k: v for k, v in doc["ga"].items() if k != "generations"}
        blob = json.dumps({"plan": doc, "inputs": self.inputs, "phi": self.phi,
                           "network": self.network}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def run_specs(self, matrix_id: str, generation: int) -> list[RunSpec]:
        """The runs scoring one matrix (ids named by the matrix, so it is run once only)."""
        return [
            RunSpec(run_id=f"{matrix_id}/{Path(world).stem}/s{seed}", protocol=self.name,
                    group=f"gen-{generation:04d}", label=self.name, system=self.system,
                    world=world, stage="first", paratope=matrix_id, seed=seed,
                    timeout=self.timeout, phi=self.phi, **self.network)
            for world in self.worlds
            for seed in self.seeds
        ]


def evolution_file(name_or_path: str) -> Path:
    """A path, or a name under config/evolution/."""
    path = named_file(name_or_path, "evolution", "evolution file")
    if path is None:
        raise InputError(f"evolution file {name_or_path!r}: no such file (nor "
                         f"config/evolution/{name_or_path}.yaml)")
    return path


def _int(where: str, key: str, value: Any, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise InputError(f"{where}.{key}: {value!r} must be an integer >= {least}")
    return value


def _fraction(where: str, key: str, value: Any) -> float:
    number = checks.finite(where, key, value)
    if not 0.0 <= number <= 1.0:
        raise InputError(f"{where}.{key}: {value!r} must be in [0, 1]")
    return number


def _section(where: str, doc: Mapping[str, Any], key: str, known: set[str]) -> Mapping[str, Any]:
    if key not in doc:
        raise InputError(f"{where}: missing key {key!r}")
    section = checks.entry(f"{where}: {key}", doc[key], known, ", ".join(sorted(known)))
    for name in sorted(known):
        if name not in section and name != "timeout":
            raise InputError(f"{where}: {key}: missing key {name!r}")
    return section


def _training(source: str, doc: Mapping[str, Any]
              ) -> tuple[str, list[str], list[int], Any, Any]:
    """System, worlds, seeds, timeout and the first world loaded."""
    train = _section(source, doc, "training", TRAINING_KEYS)
    where = f"{source}: training"
    system = train["system"]
    if system not in table.SYSTEMS:
        raise InputError(f"{where}.system: {system!r} must be one of {', '.join(table.SYSTEMS)}")
    worlds = train["worlds"]
    if not isinstance(worlds, list) or not worlds:
        raise InputError(f"{where}.worlds: {worlds!r} must be a non-empty list of world files")
    loaded = []
    for world in worlds:
        _name(f"{where}.worlds", "world", world)
        loaded.append(check_world(source, "training.worlds", world))
    if len({Path(w).stem for w in worlds}) != len(worlds):
        raise InputError(f"{where}.worlds: {worlds!r} name a world twice (run ids use the stem)")
    if not isinstance(train["seeds"], list):
        raise InputError(f"{where}.seeds: {train['seeds']!r} must be a list of run seeds")
    seeds = list(_seeds(f"{where}.seeds", train["seeds"]))
    timeout = train.get("timeout")
    if timeout is not None:
        timeout = _param(f"{where}.timeout", "timeout", timeout)
    return system, worlds, seeds, timeout, loaded[0]


def _ga(source: str, doc: Mapping[str, Any]) -> tuple[int, int, list[str], GAParams]:
    ga = _section(source, doc, "ga", GA_KEYS)
    where = f"{source}: ga"
    seed = _int(where, "seed", ga["seed"], 0)
    population = _int(where, "population", ga["population"], MIN_POPULATION)
    generations = _int(where, "generations", ga["generations"], 1)
    include = ga["include"]
    if not isinstance(include, list):
        raise InputError(f"{where}.include: {include!r} must be a list of paratopes ([] = none)")
    for name in include:
        _name(f"{where}.include", "paratope", name)
        check_paratope(source, "ga.include", name)
    if len(include) > population:
        raise InputError(f"{where}.include: {len(include)} paratopes exceed the population "
                         f"({population})")
    elites = _int(where, "elites", ga["elites"], 0)
    if elites >= population:
        raise InputError(f"{where}.elites: {elites} must be below the population ({population})")
    tournament = _int(where, "tournament", ga["tournament"], 1)
    if tournament > population:
        raise InputError(f"{where}.tournament: {tournament} exceeds the population "
                         f"({population})")
    if ga["crossover"] not in CROSSOVERS:
        raise InputError(f"{where}.crossover: {ga['crossover']!r} must be one of "
                         f"{', '.join(CROSSOVERS)}")
    sigma = checks.finite(where, "mutation_sigma", ga["mutation_sigma"])
    if sigma <= 0:
        raise InputError(f"{where}.mutation_sigma: {ga['mutation_sigma']!r} must be > 0")
    params = GAParams(
        population=population, elites=elites, tournament=tournament, crossover=ga["crossover"],
        crossover_rate=_fraction(where, "crossover_rate", ga["crossover_rate"]),
        mutation_rate=_fraction(where, "mutation_rate", ga["mutation_rate"]),
        mutation_sigma=sigma,
    )
    return seed, generations, [str(p) for p in include], params


def load_plan(name_or_path: str) -> EvolutionPlan:
    from idiotypic_robot.core.config import network_params
    from idiotypic_robot.params.files import read_yaml

    path = evolution_file(name_or_path)
    source = str(path)
    doc = checks.entry(source, read_yaml(path), TOP_KEYS, "keys name, training, ga")
    name = _name(source, "name", doc.get("name"))
    if "/" in name:
        raise InputError(f"{source}: name {name!r} must not contain '/'")
    description = doc.get("description", "")
    if not isinstance(description, str):
        raise InputError(f"{source}: description {description!r} must be a string")
    system, worlds, seeds, timeout, first_world = _training(source, doc)
    seed, generations, include, ga = _ga(source, doc)
    _check_seeds(f"{source}: training", seeds, what="training")
    settings = load_settings()
    phi = _resolve_phi(f"{source}: phi", None, settings)
    net = network_params()
    inputs = {f"world {w}": read_text(resolve_world(w)) for w in worlds}
    inputs.update({f"paratope {p}": read_text(resolve_paratope(p)) for p in include})
    plan = EvolutionPlan(
        source=source, text=read_text(path), document=dict(doc), name=name, system=system,
        worlds=worlds, seeds=seeds, timeout=timeout, seed=seed, generations=generations,
        include=include, ga=ga, phi=phi, inputs=inputs,
        network={"k1": net.k1, "b": net.b, "k2": net.k2, "weak": net.weak},
    )
    check_run(f"{source}: training", plan.run_specs("check", 0)[0], first_world, None)
    return plan
