"""The genetic algorithm (experiments/evolution/ga.py) and the evolution file's strict checker."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from idiotypic_robot.cli.main import main as cli_main
from idiotypic_robot.core.paratope import generate, generate_from
from idiotypic_robot.core.tables import MATRIX_RANGE, csv_values, read_paratope
from idiotypic_robot.experiments.evolution import ga
from idiotypic_robot.experiments.evolution.plan import load_plan
from idiotypic_robot.experiments.protocol import resolve_paratope
from idiotypic_robot.paths import config_path

PARAMS = ga.GAParams(population=8, elites=2, tournament=3, crossover="uniform",
                     crossover_rate=0.9, mutation_rate=0.2, mutation_sigma=0.05)
PAPER = [read_paratope(resolve_paratope(f"P{i}")) for i in range(1, 6)]


def evolve_pure(params: ga.GAParams, seed: int, generations: int) -> list[list[np.ndarray]]:
    """Generations bred with a made-up fitness (sum of entries), all from one seed."""
    rng = np.random.default_rng(seed)
    pop = ga.initial_population(params, rng, PAPER[:2])
    out = [pop]
    for _ in range(generations):
        pop = ga.breed(params, rng, pop, [float(m.sum()) for m in pop])
        out.append(pop)
    return out


def test_same_seed_same_evolution_other_seed_another():
    a, b, c = evolve_pure(PARAMS, 1, 4), evolve_pure(PARAMS, 1, 4), evolve_pure(PARAMS, 2, 4)
    assert all(np.array_equal(x, y) for ga_, gb in zip(a, b, strict=True)
               for x, y in zip(ga_, gb, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a[-1], c[-1], strict=True))


def test_initial_population_paper_paratopes_then_eq10_from_the_generator():
    rng = np.random.default_rng(7)
    pop = ga.initial_population(PARAMS, rng, PAPER)
    assert len(pop) == PARAMS.population
    for mine, paper in zip(pop, PAPER, strict=False):
        assert np.array_equal(mine, paper)  # the CSVs' 6 decimals are kept exactly
    again = np.random.default_rng(7)
    for m in pop[len(PAPER):]:
        expected = csv_values(generate_from(again))
        assert np.array_equal(m, expected)
        assert np.allclose(m.mean(axis=1), 0.625, atol=1e-5)  # eq. 10 rows
    assert np.array_equal(generate(3), generate_from(np.random.default_rng(3)))  # P1-P5 as before


def test_elites_pass_unchanged_and_children_stay_in_range_at_csv_precision():
    rng = np.random.default_rng(0)
    pop = ga.initial_population(PARAMS, rng)
    fitness = [5.0, None, 1.0, 3.0, float("nan"), 2.0, 9.0, 4.0]
    wild = ga.GAParams(**{**PARAMS.__dict__, "mutation_rate": 1.0, "mutation_sigma": 5.0})
    nxt = ga.breed(wild, rng, pop, fitness)
    assert np.array_equal(nxt[0], pop[2]) and np.array_equal(nxt[1], pop[5])
    for m in nxt:
        assert m.shape == (16, 8) and MATRIX_RANGE[0] <= m.min() and m.max() <= MATRIX_RANGE[1]
        assert np.array_equal(m, csv_values(m))
    assert sum((m == 0).sum() + (m == 1).sum() for m in nxt[2:]) > 0  # clipped, not wrapped


def test_failed_individuals_rank_last_and_full_tournament_picks_the_best():
    key = ga.rank_key([3.0, None, float("nan"), 1.0])
    assert list(np.argsort(key, kind="stable")) == [3, 0, 1, 2]
    full = ga.GAParams(**{**PARAMS.__dict__, "population": 4, "tournament": 4})
    rng = np.random.default_rng(0)
    assert {ga.tournament(full, rng, key) for _ in range(20)} == {3}


@pytest.mark.parametrize("kind", ["uniform", "rows"])
def test_crossover_takes_each_entry_or_row_from_a_parent(kind):
    params = ga.GAParams(**{**PARAMS.__dict__, "crossover": kind})
    a, b = np.zeros((16, 8)), np.ones((16, 8))
    child = ga.crossover(params, np.random.default_rng(4), a, b)
    assert set(np.unique(child)) == {0.0, 1.0}
    if kind == "rows":
        assert all(len(set(row)) == 1 for row in child)
    else:
        assert any(len(set(row)) == 2 for row in child)


def test_mutation_rate_zero_changes_nothing_and_rate_one_changes_about_everything():
    m = csv_values(generate(1))
    still = ga.GAParams(**{**PARAMS.__dict__, "mutation_rate": 0.0})
    assert np.array_equal(ga.mutate(still, np.random.default_rng(0), m), m)
    every = ga.GAParams(**{**PARAMS.__dict__, "mutation_rate": 1.0})
    assert (ga.mutate(every, np.random.default_rng(0), m) != m).mean() > 0.95


def test_matrix_id_names_exact_values():
    m = csv_values(generate(1))
    assert ga.matrix_id(m) == ga.matrix_id(m.copy())
    bumped = m.copy()
    bumped[3, 4] += 1e-6
    assert ga.matrix_id(bumped) != ga.matrix_id(m)


# ---- the evolution file --------------------------------------------------------------------

def shipped() -> dict:
    return yaml.safe_load(config_path("evolution", "paratopes.yaml").read_text())


def test_shipped_file_loads_with_the_lead_s_training_values():
    plan = load_plan("paratopes")
    assert (plan.system, plan.worlds, plan.seeds) == ("S3", ["maze.yaml"], [200, 201, 202, 203])
    assert plan.include == ["P1", "P2", "P3", "P4", "P5"]
    assert plan.runs_per_individual == 4


def _set(doc: dict, dotted: str, value: object) -> dict:
    node = doc
    *head, last = dotted.split(".")
    for part in head:
        node = node[part]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return doc


class _Delete:
    """The key is removed (a repr of its own: test ids must be the same in every process)."""

    def __repr__(self) -> str:
        return "DELETE"


DELETE = _Delete()
BAD = [
    ("colour", "red", "unknown key 'colour'"),
    ("ga.speed", 3, "ga: unknown key 'speed'"),
    ("training.world", "maze.yaml", "training: unknown key 'world'"),
    ("ga.population", 1, "ga.population: 1 must be an integer >= 2"),
    ("ga.population", 4.5, "ga.population: 4.5 must be an integer"),
    ("ga.generations", 0, "ga.generations: 0 must be an integer >= 1"),
    ("ga.seed", -1, "ga.seed: -1 must be an integer >= 0"),
    ("ga.elites", 16, "ga.elites: 16 must be below the population (16)"),
    ("ga.tournament", 17, "ga.tournament: 17 exceeds the population (16)"),
    ("ga.tournament", 0, "ga.tournament: 0 must be an integer >= 1"),
    ("ga.crossover", "single-point", "ga.crossover: 'single-point' must be one of uniform, rows"),
    ("ga.crossover_rate", 1.5, "ga.crossover_rate: 1.5 must be in [0, 1]"),
    ("ga.mutation_rate", "often", "ga.mutation_rate: 'often' is not a finite number"),
    ("ga.mutation_sigma", 0, "ga.mutation_sigma: 0 must be > 0"),
    ("ga.include", "P1", "ga.include: 'P1' must be a list"),
    ("ga.include", ["P9"], "ga.include 'P9': no file"),
    ("ga.population", 4, "ga.include: 5 paratopes exceed the population (4)"),
    ("ga.mutation_rate", DELETE, "ga: missing key 'mutation_rate'"),
    ("training.system", "S7", "training.system: 'S7' must be one of S1, S2, S3"),
    ("training.worlds", [], "training.worlds: [] must be a non-empty list"),
    ("training.worlds", ["nowhere.yaml"], "training.worlds 'nowhere.yaml': no file"),
    ("training.seeds", [200, 200], "repeat a seed"),
    ("training.seeds", 4, "training.seeds: 4 must be a list"),
    ("training.seeds", [10, 200], "seeds: used by protocol"),
    ("training.timeout", -5, "training.timeout"),
]


@pytest.mark.parametrize("dotted, value, message", BAD,
                         ids=[f"{d}={'deleted' if v is DELETE else repr(v)}" for d, v, _ in BAD])
def test_bad_evolution_files_exit_2_with_one_line(tmp_path, capsys, dotted, value, message):
    path = tmp_path / "evo.yaml"
    path.write_text(yaml.safe_dump(_set(shipped(), dotted, value)))
    code = cli_main(["evolve", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert str(path) in err[0] and message in err[0], err[0]
    assert not (tmp_path / "out").exists()  # nothing started


@pytest.mark.parametrize("argv, message", [
    (["missing.yaml"], "no such file"),
    (["paratopes", "--generations", "0"], "--generations 0: must be >= 1"),
    (["paratopes", "--workers", "0"], "--workers 0: must be >= 1"),
    (["paratopes", "--scheduler", "localhost"], "expected tcp://HOST:PORT"),
    (["paratopes", "--workers", "1", "--scheduler", "tcp://127.0.0.1:9"], "not allowed with"),
])
def test_bad_options_exit_2_with_one_line(tmp_path: Path, capsys, argv, message):
    code = cli_main(["evolve", *argv, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err


def test_evolved_protocol_holds_the_evolved_paratope_against_p1_p5_on_held_seeds():
    from idiotypic_robot.experiments.protocol import load_protocol

    proto = load_protocol("evolved")
    assert len(proto.runs) == 2 * 6 * 6
    assert {r.world for r in proto.runs} == {"maze.yaml", "mirror.yaml"}
    assert {r.paratope for r in proto.runs} == {"evolved", "P1", "P2", "P3", "P4", "P5"}
    assert {r.system for r in proto.runs} == {"S3"} and {r.stage for r in proto.runs} == {"first"}
    held = {r.seed for r in proto.runs}
    assert held == set(range(10, 16)) and not held & set(load_plan("paratopes").seeds)
    assert resolve_paratope("evolved") == config_path("paratope", "evolved.csv")
