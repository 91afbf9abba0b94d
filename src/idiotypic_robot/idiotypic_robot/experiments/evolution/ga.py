"""The genetic algorithm on 16 x 8 paratope matrices (plain numpy; lower fitness is better).

A generation of `population` matrices breeds the next: the `elites` best pass unchanged, every
other child has two parents chosen by tournament (`tournament` individuals drawn without
replacement, the fittest wins), is their crossover with probability `crossover_rate` (else a
copy of the first parent), and then mutates: each entry with probability `mutation_rate` moves
by a Gaussian step of standard deviation `mutation_sigma`, clipped to the paratope's range
(core.tables.MATRIX_RANGE). `uniform` crossover takes each entry from either parent with
probability 1/2, `rows` takes each antibody's whole row (its affinities to the 8 antigens).

Every matrix is kept at the precision of a paratope CSV (core.tables.csv_values), so the CSV
written of an individual is exactly the matrix that was evaluated. All randomness comes from
the one numpy Generator the caller passes (seeded from the evolution file; its state is
checkpointed), so the same file gives the same evolution.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from idiotypic_robot.core.paratope import generate_from
from idiotypic_robot.core.tables import MATRIX_RANGE, N_ANTIBODIES, N_ANTIGENS, csv_values

CROSSOVERS = ("uniform", "rows")
SHAPE = (N_ANTIBODIES, N_ANTIGENS)


@dataclass(frozen=True)
class GAParams:
    population: int
    elites: int
    tournament: int
    crossover: str  # one of CROSSOVERS
    crossover_rate: float  # probability a child is a crossover (else a copy of parent 1)
    mutation_rate: float  # probability of each entry mutating
    mutation_sigma: float  # standard deviation of a mutation step


def rank_key(fitness: Sequence[float | None]) -> np.ndarray:
    """Fitness as a sortable array: a failed individual (None, NaN) ranks last."""
    values = np.array([np.inf if f is None else float(f) for f in fitness], dtype=float)
    values[np.isnan(values)] = np.inf
    return values


def initial_population(
    params: GAParams, rng: np.random.Generator, included: Sequence[np.ndarray] = ()
) -> list[np.ndarray]:
    """`included` matrices (the paper's P1-P5, if the file asks) then eq. 10 ones from `rng`."""
    out = [csv_values(np.clip(m, *MATRIX_RANGE)) for m in included][: params.population]
    while len(out) < params.population:
        out.append(csv_values(np.clip(generate_from(rng), *MATRIX_RANGE)))
    return out


def tournament(params: GAParams, rng: np.random.Generator, key: np.ndarray) -> int:
    """Index of the fittest of `tournament` individuals drawn without replacement (ties: the
    lower index)."""
    entrants = np.sort(rng.choice(len(key), size=params.tournament, replace=False))
    return int(entrants[np.argmin(key[entrants])])


def crossover(
    params: GAParams, rng: np.random.Generator, a: np.ndarray, b: np.ndarray
) -> np.ndarray:
    if params.crossover == "rows":
        mask = (rng.random(N_ANTIBODIES) < 0.5)[:, None]
    else:
        mask = rng.random(SHAPE) < 0.5
    return np.where(mask, a, b)


def mutate(params: GAParams, rng: np.random.Generator, child: np.ndarray) -> np.ndarray:
    hit = rng.random(SHAPE) < params.mutation_rate
    step = rng.normal(0.0, params.mutation_sigma, SHAPE)
    return csv_values(np.clip(child + np.where(hit, step, 0.0), *MATRIX_RANGE))


def breed(
    params: GAParams,
    rng: np.random.Generator,
    population: Sequence[np.ndarray],
    fitness: Sequence[float | None],
) -> list[np.ndarray]:
    """The next generation (its first `elites` members are this one's best, in rank order)."""
    key = rank_key(fitness)
    order = np.argsort(key, kind="stable")
    out = [population[i].copy() for i in order[: params.elites]]
    while len(out) < params.population:
        first = population[tournament(params, rng, key)]
        second = population[tournament(params, rng, key)]
        if rng.random() < params.crossover_rate:
            child = crossover(params, rng, first, second)
        else:
            child = first.copy()
        out.append(mutate(params, rng, child))
    return out


def matrix_id(matrix: np.ndarray) -> str:
    """A short name of a matrix's exact values (run ids use it: a matrix met again, such as an
    elite, is not run again)."""
    return hashlib.sha256(np.ascontiguousarray(matrix, dtype="<f8").tobytes()).hexdigest()[:12]
