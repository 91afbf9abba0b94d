"""The idiotypic selection step (paper eqs. 3-9, 11-14; SPEC section 5) and eq. 15.

One function per stage, all on a 16 x 8 paratope P, the fixed idiotope I and the
concentrations C. S1 uses stage 1 only, S2 stages 1-2 with C held at 1, S3 all three.
Ties break to the lowest index (np.argmax returns the first maximum).

When every T1 is 0 (no antibody matches the dominant antigen; the text is silent), the
stage-1 winner is chosen by `params.zero_match` (`zero_match_choice`), the same for all three
systems; see `select`.
"""

from dataclasses import dataclass, field

import numpy as np

from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.params.checks import check_fields

SYSTEMS = table.SYSTEMS
LOWEST, UNIFORM, OTHERS = table.ZERO_MATCH_READINGS
# The spawn key of the zero-match draws' random stream (core.idiotope's is 1): SeedSequence
# (seed) itself is np.random.default_rng(seed)'s, so these draws are independent of it.
ZERO_MATCH_STREAM = 2
DOMINANT_WEIGHT = 2.0  # G[i, d] (eq. 11)
OTHER_WEIGHT = 0.25  # G[i, j] for the other presenting antigens


def _default(name: str) -> object:
    return field(default_factory=lambda: table.default(name, table.ARBITER_NODE))


@dataclass(frozen=True, slots=True)
class NetworkParams:
    """System, k1, b, k2, the learning scheme, the idiotope mode and the zero-match reading;
    defaults and ranges from params.table (values in config/params/network.yaml)."""

    system: str = _default("system")  # type: ignore[assignment]
    k1: float = _default("k1")  # type: ignore[assignment]
    b: float = _default("b")  # type: ignore[assignment]
    k2: float = _default("k2")  # type: ignore[assignment]
    weak: bool = field(default_factory=lambda: table.default("learning") == "weak")
    idiotope: str = _default("idiotope")  # type: ignore[assignment]
    zero_match: str = _default("zero_match")  # type: ignore[assignment]

    def __post_init__(self) -> None:
        check_fields(self, table.NETWORK, ("system", "k1", "b", "k2", "idiotope", "zero_match"))
        if self.system == "S1" and self.idiotope != table.IDIOTOPE_MODES[0]:
            raise InputError(f"parameter 'idiotope' = {self.idiotope!r} needs S2 or S3: S1 has "
                             "no network, so no idiotope to vary")


@dataclass(frozen=True, slots=True)
class Selection:
    """Everything one selection step computed (what `explain` prints and nodes publish)."""

    dominant: int
    presenting: tuple[int, ...]
    t1: np.ndarray
    t2: np.ndarray
    t3: np.ndarray
    tg: np.ndarray
    stage1_winner: int
    winner: int
    concentrations_before: np.ndarray
    concentrations: np.ndarray  # after eq. 8 + eq. 14 (S3); all ones for S1/S2
    activation: np.ndarray  # eq. 9 (S3); equals tg for S1/S2


def antigen_weights(presenting: np.ndarray, dominant: int) -> np.ndarray:
    """The G row shared by every antibody with P[i, d] > 0 (eq. 11)."""
    weights = np.where(presenting, OTHER_WEIGHT, 0.0)
    weights[dominant] = DOMINANT_WEIGHT
    return weights


def stage1(p: np.ndarray, presenting: np.ndarray, dominant: int, weak: bool) -> np.ndarray:
    """T1 (eq. 3): weighted match to the presenting antigens; 0 where P[i, d] = 0 (strong)."""
    t1 = p @ antigen_weights(presenting, dominant)
    if not weak:
        t1[p[:, dominant] == 0.0] = 0.0
    return t1


def stage2(
    p: np.ndarray, idiotope: np.ndarray, t1: np.ndarray, w1: int, c: np.ndarray, k1: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """T2 suppression (eqs. 4, 12), T3 stimulation (eqs. 5, 13) and Tg (eq. 6)."""
    h = t1 > 0.0
    h[w1] = False
    collide = np.where(h, c * c[w1], 0.0)
    t2 = (idiotope @ p[w1]) * collide
    t3 = ((1.0 - p) @ idiotope[w1]) * collide
    tg = t1 - k1 * t2 + t3
    return t2, t3, tg


def normalise(c: np.ndarray) -> np.ndarray:
    """Eq. 14 times N: concentrations sum to the number of antibodies.

    If every concentration has died out, the repertoire restarts at 1 each (the paper's
    antibodies are never removed).
    """
    total = c.sum()
    if total <= 0.0:
        return np.ones_like(c)
    return c * (c.size / total)


def stage3(c: np.ndarray, tg: np.ndarray, b: float, k2: float) -> tuple[np.ndarray, np.ndarray]:
    """New concentrations (eq. 8, floored at 0, eq. 14) and activation (eq. 9)."""
    updated = normalise(np.maximum(c + b * tg - k2 * c, 0.0))
    return updated, updated * tg


def zero_match_rng(seed: int) -> np.random.Generator:
    """The zero-match draws' own random stream of run seed `seed`."""
    return np.random.default_rng(np.random.SeedSequence(int(seed),
                                                        spawn_key=(ZERO_MATCH_STREAM,)))


def zero_match_choice(
    p: np.ndarray, presenting: np.ndarray, dominant: int, reading: str,
    rng: np.random.Generator,
) -> int:
    """The stage-1 winner when every T1 is 0 (SPEC section 5, readings a-c).

    lowest: antibody 0 (np.argmax of all zeros). uniform: one draw from `rng`, uniform over
    all N antibodies. others: argmax of stage 1 over the other presenting antigens alone
    (weights 1/4, the dominant's column left out; ties to the lowest index), and the uniform
    draw when no other antigen presents or every antibody scores 0 there too.
    """
    if reading == LOWEST:
        return 0
    if reading == OTHERS:
        others = np.array(presenting, dtype=bool)
        others[dominant] = False
        if others.any():
            t1_others = p @ np.where(others, OTHER_WEIGHT, 0.0)
            if (t1_others > 0.0).any():
                return int(np.argmax(t1_others))
    return int(rng.integers(p.shape[0]))


def select(
    p: np.ndarray,
    idiotope: np.ndarray,
    presenting: np.ndarray,
    dominant: int,
    concentrations: np.ndarray,
    params: NetworkParams,
    rng: np.random.Generator | None = None,
) -> Selection:
    """One arbitration: the stage-1 winner, the network's verdict and the new concentrations.

    Every T1 = 0: the stage-1 winner w1 is `zero_match_choice` (reading params.zero_match;
    `rng` its stream, which the Arbiter keeps for the run; None = a fresh stream of seed 0,
    for one-off selections). It is the winner of every system. S1: w1. S2/S3: H is 0 for
    every antibody (H needs T1 > 0), so T2 = T3 = 0 and Tg = 0 everywhere (Tg = 0 where
    T1 = 0, and Tg(w1) = T1(w1) = 0): the network has nothing to weigh, so argmax Tg or
    argmax A (all 0) would only restate antibody 0, and the winner is w1. S3 still applies
    eq. 8 with Tg = 0 (C' = (1 - k2) C, renormalised: C unchanged up to rounding).
    Reinforcement (eq. 15) then scores that winner as usual.
    """
    presenting = np.asarray(presenting, dtype=bool)
    t1 = stage1(p, presenting, dominant, params.weak)
    zero = not (t1 > 0.0).any()
    if zero:
        w1 = zero_match_choice(p, presenting, dominant, params.zero_match,
                               zero_match_rng(0) if rng is None else rng)
    else:
        w1 = int(np.argmax(t1))
    if params.system == "S1":
        zeros = np.zeros_like(t1)
        ones = np.ones_like(t1)
        return Selection(
            dominant,
            tuple(np.flatnonzero(presenting).tolist()),
            t1,
            zeros,
            zeros.copy(),
            t1.copy(),
            w1,
            w1,
            ones,
            ones.copy(),
            t1.copy(),
        )
    c = concentrations if params.system == "S3" else np.ones_like(t1)
    t2, t3, tg = stage2(p, idiotope, t1, w1, c, params.k1)
    if params.system == "S2":
        new_c, activation, winner = c.copy(), tg, int(np.argmax(tg))
    else:
        new_c, activation = stage3(c, tg, params.b, params.k2)
        winner = int(np.argmax(activation))
    if zero:
        winner = w1
    return Selection(
        dominant,
        tuple(np.flatnonzero(presenting).tolist()),
        t1,
        t2,
        t3,
        tg,
        w1,
        winner,
        c.copy(),
        new_c,
        activation,
    )


def reinforce(
    p: np.ndarray,
    selection: Selection,
    reward: float,
    system: str,
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 15 clamped to [0, 1], and the concentration revert for a penalised S3 winner.

    Returns the new paratope and concentrations (inputs are not modified).
    """
    w, d = selection.winner, selection.dominant
    p = p.copy()
    p[w, d] = min(1.0, max(0.0, p[w, d] + reward))
    c = selection.concentrations.copy()
    if reward < 0.0 and system == "S3":
        c[w] = selection.concentrations_before[w]
        c = normalise(c)
    return p, c
