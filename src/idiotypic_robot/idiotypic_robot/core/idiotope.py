"""The variable idiotope (S4; paper VII-B): a random start and one update per learning step.

"The next step to this research is therefore to investigate whether similar results can be
obtained when an initially random variable idiotope is used. The variable matrix would develop
by incrementing antibody-antigen combinations that produce a high rate of negative
reinforcement learning scores" (Whitbrook et al. 2007, VII-B).

- The start: every element uniform in [0, 1) ("Numbers in the range 0.00 to 1.00 are
  possible", V-C), then each row divided by its sum ("the sum of elements for each antibody
  (across all antigens) is set to 1.00"), as config/idiotope.csv is. The draws come from a
  stream of their own, derived from the run seed (SeedSequence spawn key IDIOTOPE_STREAM), so
  no other draw of the run (simulator noise) changes.
- After each learning step (eq. 15), the (winner, dominant) element moves towards 1
  ("disallowed") by the fraction `idiotope_increment` of its distance to 1 when the score r_f was
  negative, and loses the fraction `idiotope_decay` of itself otherwise; then the winner's row is
  renormalised to sum 1. With increment = decay = lambda the element before renormalising is
  an exponential moving average of "this pair scored negative", i.e. its rate of negative
  scores over about the last 1 / lambda scorings (config/params/idiotope.yaml).

Pure functions of numpy arrays; inputs are never modified.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from idiotypic_robot.core.tables import N_ANTIBODIES, N_ANTIGENS, read_idiotope
from idiotypic_robot.params import table
from idiotypic_robot.params.checks import check_fields

FIXED, VARIABLE = table.IDIOTOPE_MODES
# The spawn key of the idiotope's random stream: SeedSequence(seed) itself (spawn key ()) is
# what np.random.default_rng(seed) uses, so a non-empty key gives draws independent of it.
IDIOTOPE_STREAM = 1


@dataclass(frozen=True, slots=True)
class IdiotopeRates:
    """How far one learning step moves an element (values in config/params/idiotope.yaml)."""

    idiotope_increment: float  # fraction of the distance to 1 closed after a negative score
    idiotope_decay: float  # fraction of the element lost after a score >= 0

    def __post_init__(self) -> None:
        check_fields(self, table.IDIOTOPE)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> IdiotopeRates:
        """config/params/idiotope.yaml (or `path`, which must give every rate)."""
        return cls(**table.IDIOTOPE.load(path))


def normalise_rows(matrix: np.ndarray) -> np.ndarray:
    """Each row divided by its sum (rows sum to 1); a row of zeros becomes uniform."""
    m = np.asarray(matrix, dtype=float)
    sums = m.sum(axis=1, keepdims=True)
    uniform = np.full_like(m, 1.0 / m.shape[1])
    return np.where(sums > 0.0, m / np.where(sums > 0.0, sums, 1.0), uniform)


def idiotope_rng(seed: int) -> np.random.Generator:
    """The idiotope's own random stream of run seed `seed`."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(IDIOTOPE_STREAM,)))


def random_idiotope(seed: int) -> np.ndarray:
    """The variable idiotope's start: uniform [0, 1) elements, rows normalised to sum 1."""
    return normalise_rows(idiotope_rng(seed).random((N_ANTIBODIES, N_ANTIGENS)))


def initial_idiotope(mode: str, path: str | Path | None, seed: int) -> np.ndarray:
    """The idiotope a run starts with: fixed -> the file (default config/idiotope.csv);
    variable -> the file if one is given, else `random_idiotope(seed)`."""
    if mode == VARIABLE and not path:
        return random_idiotope(seed)
    return read_idiotope(path or None)


def update_idiotope(
    idiotope: np.ndarray, winner: int, dominant: int, reward: float, rates: IdiotopeRates
) -> np.ndarray:
    """The idiotope after the winner's action on `dominant` scored `reward` (r_f)."""
    out = np.array(idiotope, dtype=float)
    value = out[winner, dominant]
    if reward < 0.0:  # towards "disallowed": the combination produced a negative score
        value += rates.idiotope_increment * (1.0 - value)
    else:
        value -= rates.idiotope_decay * value
    out[winner, dominant] = min(1.0, max(0.0, value))
    out[winner] = normalise_rows(out[winner][np.newaxis, :])[0]
    return out
