"""SPEC section 5, every T1 = 0: the three readings of `zero_match` (lowest, uniform, others).

The hand-worked case: the worked example's paratope with column 5 set to 0, antigens 1, 3, 5
presenting and 5 dominant, so (strong learning) every antibody has T1 = 0.
"""

from __future__ import annotations

import numpy as np
import pytest

from idiotypic_robot.core.arbiter import Arbiter
from idiotypic_robot.core.config import network_params
from idiotypic_robot.core.idiotope import idiotope_rng
from idiotypic_robot.core.learning import RewardParams
from idiotypic_robot.core.network import (
    LOWEST,
    OTHERS,
    UNIFORM,
    NetworkParams,
    reinforce,
    select,
    zero_match_choice,
    zero_match_rng,
)
from idiotypic_robot.core.tables import read_antibodies, read_idiotope, read_paratope
from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.paths import config_path

SYSTEMS = table.SYSTEMS
READINGS = table.ZERO_MATCH_READINGS


@pytest.fixture(scope="module")
def idiotope() -> np.ndarray:
    return read_idiotope()


@pytest.fixture(scope="module")
def example() -> np.ndarray:
    return read_paratope(config_path("paratope", "example.csv"))


@pytest.fixture(scope="module")
def zero5(example: np.ndarray) -> np.ndarray:
    """No antibody matches antigen 5."""
    p = example.copy()
    p[:, 5] = 0.0
    return p


def flags(*ids: int) -> np.ndarray:
    out = np.zeros(8, dtype=bool)
    out[list(ids)] = True
    return out


def run(p, idiotope, presenting, system, reading, rng=None, **kw):
    return select(p, idiotope, presenting, 5, np.ones(16), NetworkParams(system,
                  zero_match=reading, **kw), rng)


def test_readings_declared_once():
    assert (LOWEST, UNIFORM, OTHERS) == READINGS == ("lowest", "uniform", "others")
    assert table.entry("zero_match").choices == READINGS
    assert NetworkParams().zero_match == table.default("zero_match") == LOWEST
    with pytest.raises(InputError, match="zero_match"):
        NetworkParams(zero_match="random")
    assert network_params(zero_match=OTHERS).zero_match == OTHERS


@pytest.mark.parametrize("system", SYSTEMS)
def test_every_t1_zero_in_the_hand_case(zero5, idiotope, system):
    for reading in READINGS:
        s = run(zero5, idiotope, flags(1, 3, 5), system, reading, zero_match_rng(0))
        assert not s.t1.any() and not s.tg.any() and not s.t2.any() and not s.t3.any()
        assert s.winner == s.stage1_winner


@pytest.mark.parametrize("system", SYSTEMS)
def test_lowest_picks_antibody_0(zero5, idiotope, system):
    s = run(zero5, idiotope, flags(1, 3, 5), system, LOWEST)
    assert s.stage1_winner == s.winner == 0


@pytest.mark.parametrize("system", SYSTEMS)
def test_uniform_is_the_seeded_draw(zero5, idiotope, system):
    for seed in (0, 7, 12345):
        expected = int(zero_match_rng(seed).integers(16))
        s = run(zero5, idiotope, flags(1, 3, 5), system, UNIFORM, zero_match_rng(seed))
        assert s.stage1_winner == s.winner == expected


def test_uniform_is_deterministic_per_seed_and_covers_the_repertoire(zero5, idiotope):
    def choices(seed: int) -> list[int]:
        rng = zero_match_rng(seed)
        return [run(zero5, idiotope, flags(1, 3, 5), "S3", UNIFORM, rng).winner
                for _ in range(20)]

    assert choices(3) == choices(3)
    assert choices(3) != choices(4)
    firsts = {run(zero5, idiotope, flags(1, 3, 5), "S1", UNIFORM, zero_match_rng(s)).winner
              for s in range(60)}
    assert len(firsts) >= 10  # 16 equally likely antibodies over 60 seeds


def test_uniform_stream_is_its_own(zero5):
    """Not the stream of default_rng(seed) (eq. 10 paratopes) nor the variable idiotope's."""
    for seed in (0, 1, 99):
        ours = zero_match_rng(seed).random(8)
        assert not np.allclose(ours, np.random.default_rng(seed).random(8))
        assert not np.allclose(ours, idiotope_rng(seed).random(8))


def test_others_by_hand(zero5, idiotope):
    # 0.25 (P[:, 1] + P[:, 3]) of the worked example: row 7 has 0.69 + 0.73 = 1.42, the
    # largest (next: row 11, 0.71 + 0.60 = 1.31; rows 10 and 12, 1.28).
    sums = zero5[:, 1] + zero5[:, 3]
    assert round(float(sums[7]), 2) == 1.42
    assert sorted(np.round(sums, 2))[-2] == 1.31
    for system in SYSTEMS:
        s = run(zero5, idiotope, flags(1, 3, 5), system, OTHERS, zero_match_rng(0))
        assert s.stage1_winner == s.winner == 7


def test_others_ties_break_to_the_lowest_index():
    p = np.full((16, 8), 0.5)
    p[:, 5] = 0.0
    assert zero_match_choice(p, flags(1, 3, 5), 5, OTHERS, zero_match_rng(0)) == 0
    p[9, 3] = 0.6
    assert zero_match_choice(p, flags(1, 3, 5), 5, OTHERS, zero_match_rng(0)) == 9


@pytest.mark.parametrize("system", SYSTEMS)
def test_others_falls_back_to_uniform_when_only_the_dominant_presents(zero5, idiotope, system):
    for seed in (0, 5, 6):
        expected = int(zero_match_rng(seed).integers(16))
        s = run(zero5, idiotope, flags(5), system, OTHERS, zero_match_rng(seed))
        assert s.stage1_winner == s.winner == expected


def test_others_falls_back_to_uniform_when_the_others_score_zero(zero5, idiotope):
    p = zero5.copy()
    p[:, [1, 3]] = 0.0
    for weak in (False, True):  # weak: every T1 = 0 needs every presenting column at 0
        s = run(p, idiotope, flags(1, 3, 5), "S2", OTHERS, zero_match_rng(8), weak=weak)
        assert s.winner == int(zero_match_rng(8).integers(16))


def test_weak_learning_reaches_the_rule_only_with_no_match_at_all(zero5, idiotope):
    s = run(zero5, idiotope, flags(1, 3, 5), "S1", LOWEST, weak=True)
    assert s.t1.all()  # weak: G[i, d] = 2 on a zero match, and the 1/4 weights still count
    assert s.stage1_winner == 7  # T1 = 0.25 (P[:, 1] + P[:, 3]): the normal argmax


@pytest.mark.parametrize("reading", READINGS)
def test_normal_case_unchanged_and_draws_nothing(example, idiotope, reading):
    rng = zero_match_rng(0)
    before = rng.bit_generator.state
    s = run(example, idiotope, flags(1, 3, 5), "S2", reading, rng, k1=0.625)
    assert (s.stage1_winner, s.winner) == (14, 10)
    assert round(s.tg[10], 4) == 1.8154
    assert rng.bit_generator.state == before  # the stream stays aligned across readings
    for system in ("S1", "S3"):
        s = run(example, idiotope, flags(1, 3, 5), system, reading, rng)
        assert s.stage1_winner == 14


def test_s3_concentrations_barely_move_when_every_t1_is_zero(zero5, idiotope):
    c = np.linspace(0.5, 1.5, 16)
    c = c * 16 / c.sum()
    s = select(zero5, idiotope, flags(1, 3, 5), 5, c, NetworkParams("S3", zero_match=LOWEST))
    np.testing.assert_allclose(s.concentrations, c)  # eq. 8 with Tg = 0, renormalised
    assert s.winner == 0 and not s.activation.any()


def test_reinforcement_scores_the_chosen_winner(zero5, idiotope):
    s = run(zero5, idiotope, flags(1, 3, 5), "S3", OTHERS, zero_match_rng(0))
    rewarded, _ = reinforce(zero5, s, 0.2, "S3")
    assert rewarded[7, 5] == pytest.approx(0.2)
    after = run(rewarded, idiotope, flags(1, 3, 5), "S3", OTHERS, zero_match_rng(0))
    assert after.t1[7] > 0.0 and after.stage1_winner == 7  # a match now: the normal rule
    penalised, _ = reinforce(zero5, s, -0.2, "S3")
    np.testing.assert_array_equal(penalised, zero5)  # clamped at 0: no effect


def _arbiter(seed: int, reading: str) -> Arbiter:
    p = np.zeros((16, 8))
    return Arbiter(p, read_idiotope(), NetworkParams("S1", zero_match=reading),
                   RewardParams.from_yaml(), read_antibodies(), seed=seed)


def test_arbiter_keeps_one_stream_of_the_run_seed():
    from idiotypic_robot.core.sensing import SensorSummary

    summary = SensorSummary(min_range=3.0, min_sector=3, max_sector=4, average=3.0,
                            rear_mean=3.0, stalled=False)

    def winners(seed: int) -> list[int]:
        arbiter = _arbiter(seed, UNIFORM)
        return [arbiter.arbitrate(summary, flags(3), 3).selection.winner for _ in range(12)]

    rng = zero_match_rng(21)
    expected = [int(rng.integers(16)) for _ in range(12)]
    assert winners(21) == winners(21) == expected
    assert winners(22) != expected
    lowest = _arbiter(21, LOWEST)
    assert lowest.arbitrate(summary, flags(3), 3).selection.winner == 0
