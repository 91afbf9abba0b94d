"""The selection step (SPEC section 5) and reinforcement (eq. 15)."""

import numpy as np
import pytest

from idiotypic_robot.core.network import NetworkParams, normalise, reinforce, select
from idiotypic_robot.core.tables import read_idiotope, read_paratope
from idiotypic_robot.paths import config_path

EXAMPLE = config_path("paratope", "example.csv")


@pytest.fixture(scope="module")
def idiotope() -> np.ndarray:
    return read_idiotope()


@pytest.fixture(scope="module")
def example() -> np.ndarray:
    return read_paratope(EXAMPLE)


def flags(*ids: int) -> np.ndarray:
    out = np.zeros(8, dtype=bool)
    out[list(ids)] = True
    return out


def test_worked_example_to_four_decimals(example, idiotope):
    s = select(example, idiotope, flags(1, 3, 5), 5, np.ones(16), NetworkParams("S2", k1=0.625))
    assert s.stage1_winner == 14
    assert s.winner == 10
    assert round(s.t1[14], 4) == 1.7825
    assert round(s.t1[10], 4) == 1.7600
    assert round(s.t2[10], 4) == 0.5770
    assert round(s.t3[10], 4) == 0.4160
    assert round(s.tg[10], 4) == 1.8154
    assert s.t2[14] == 0.0 and s.t3[14] == 0.0
    assert s.tg[14] == s.t1[14]


def test_s1_ignores_the_idiotope(example, idiotope):
    rng = np.random.default_rng(3)
    other = rng.dirichlet(np.ones(8), size=16)
    params = NetworkParams("S1")
    for d in range(8):
        a = select(example, idiotope, flags(d, 3), d, np.ones(16), params)
        b = select(example, other, flags(d, 3), d, np.ones(16), params)
        assert a.winner == b.winner == a.stage1_winner
        np.testing.assert_array_equal(a.tg, b.tg)


@pytest.mark.parametrize("system", ["S1", "S2"])
def test_s1_s2_hold_concentrations_at_one(example, idiotope, system):
    c = np.linspace(0.1, 2.0, 16)
    s = select(example, idiotope, flags(1, 3, 5), 5, c, NetworkParams(system))
    np.testing.assert_array_equal(s.concentrations, np.ones(16))
    _p, c2 = reinforce(example, s, -0.5, system)
    np.testing.assert_array_equal(c2, np.ones(16))


def test_s2_uses_unit_concentrations_even_if_given_others(example, idiotope):
    a = select(example, idiotope, flags(1, 3, 5), 5, np.ones(16), NetworkParams("S2"))
    b = select(example, idiotope, flags(1, 3, 5), 5, np.linspace(0.1, 3, 16), NetworkParams("S2"))
    np.testing.assert_array_equal(a.tg, b.tg)


def test_s3_concentrations_sum_to_sixteen_after_every_step(example, idiotope):
    rng = np.random.default_rng(0)
    p, c = example.copy(), np.ones(16)
    params = NetworkParams("S3", b=80.0)
    for _ in range(200):
        ids = rng.choice(8, size=rng.integers(1, 4), replace=False)
        d = int(rng.choice(ids))
        s = select(p, idiotope, flags(*ids), d, c, params)
        assert s.concentrations.sum() == pytest.approx(16.0, abs=1e-9)
        assert (s.concentrations >= 0).all()
        p, c = reinforce(p, s, float(rng.normal(0, 0.2)), "S3")
        assert c.sum() == pytest.approx(16.0, abs=1e-9)


def test_s3_worked_step_by_hand(example, idiotope):
    c = np.linspace(0.5, 1.5, 16)
    c = c * 16 / c.sum()
    params = NetworkParams("S3", k1=0.625, b=80.0, k2=0.05)
    s = select(example, idiotope, flags(1, 3, 5), 5, c, params)
    w1 = s.stage1_winner
    i = 3
    t2 = sum(example[w1, m] * idiotope[i, m] for m in range(8)) * c[i] * c[w1]
    t3 = sum((1 - example[i, m]) * idiotope[w1, m] for m in range(8)) * c[i] * c[w1]
    assert s.t2[i] == pytest.approx(t2)
    assert s.t3[i] == pytest.approx(t3)
    raw = np.maximum(c + 80.0 * s.tg - 0.05 * c, 0)
    np.testing.assert_allclose(s.concentrations, raw * 16 / raw.sum())
    np.testing.assert_allclose(s.activation, s.concentrations * s.tg)
    assert s.winner == int(np.argmax(s.activation))


def test_strong_g_rule_zero_match_to_dominant_is_discounted(example, idiotope):
    p = example.copy()
    p[14, 5] = 0.0  # stage-1 winner of the worked example loses its match to antigen 5
    s = select(p, idiotope, flags(1, 3, 5), 5, np.ones(16), NetworkParams("S2"))
    assert s.t1[14] == 0.0 and s.tg[14] == 0.0
    assert s.t2[14] == 0.0 and s.t3[14] == 0.0
    assert s.stage1_winner == 10  # the next best T1 (1.76)


def test_weak_g_rule_keeps_weight_two(example, idiotope):
    p = example.copy()
    p[14, 5] = 0.0
    s = select(p, idiotope, flags(1, 3, 5), 5, np.ones(16), NetworkParams("S2", weak=True))
    assert s.t1[14] == pytest.approx(0.25 * p[14, 1] + 0.25 * p[14, 3])
    assert s.t1[14] > 0.0


def test_h_array_excludes_zero_t1_and_the_stage1_winner(example, idiotope):
    p = example.copy()
    p[2, 5] = 0.0
    s = select(p, idiotope, flags(1, 3, 5), 5, np.ones(16), NetworkParams("S2"))
    assert s.t2[2] == s.t3[2] == s.tg[2] == 0.0
    w1 = s.stage1_winner
    assert s.t2[w1] == s.t3[w1] == 0.0


def test_ties_break_to_lowest_index(idiotope):
    p = np.full((16, 8), 0.5)
    for system in ("S1", "S2", "S3"):
        s = select(p, idiotope, flags(3), 3, np.ones(16), NetworkParams(system, k1=1.0))
        assert s.stage1_winner == 0
    s = select(p, idiotope, flags(3), 3, np.ones(16), NetworkParams("S2", k1=1.0))
    # every competitor has the same Tg; the lowest index among the maxima wins
    best = np.flatnonzero(s.tg == s.tg.max())
    assert s.winner == best[0]


def test_reinforcement_is_clamped_to_unit_interval(example, idiotope):
    s = select(example, idiotope, flags(1, 3, 5), 5, np.ones(16), NetworkParams("S1"))
    up, _ = reinforce(example, s, 5.0, "S1")
    down, _ = reinforce(example, s, -5.0, "S1")
    assert up[s.winner, 5] == 1.0
    assert down[s.winner, 5] == 0.0
    assert example[s.winner, 5] == 0.75  # input untouched
    changed = np.argwhere(up != example)
    assert changed.tolist() == [[s.winner, 5]]


def test_penalised_winner_concentration_reverts(example, idiotope):
    c = np.ones(16)
    s = select(example, idiotope, flags(1, 3, 5), 5, c, NetworkParams("S3"))
    w = s.winner
    assert s.concentrations[w] != 1.0
    _, rewarded = reinforce(example, s, 0.1, "S3")
    np.testing.assert_array_equal(rewarded, s.concentrations)
    _, penalised = reinforce(example, s, -0.1, "S3")
    expected = s.concentrations.copy()
    expected[w] = 1.0
    np.testing.assert_allclose(penalised, expected * 16 / expected.sum())
    assert penalised.sum() == pytest.approx(16.0)


def test_normalise_recovers_from_extinction():
    np.testing.assert_array_equal(normalise(np.zeros(16)), np.ones(16))


@pytest.mark.parametrize(
    "kwargs", [{"system": "S4"}, {"k1": 1.5}, {"k1": -0.1}, {"b": 0.0}, {"k2": float("nan")}]
)
def test_bad_network_params(kwargs):
    from idiotypic_robot.errors import InputError

    with pytest.raises(InputError):
        NetworkParams(**kwargs)
