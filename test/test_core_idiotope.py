"""The variable idiotope (core/idiotope.py): start, update rule, seeding, fixed mode untouched."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from idiotypic_robot.core.arbiter import Arbiter
from idiotypic_robot.core.idiotope import (
    FIXED,
    VARIABLE,
    IdiotopeRates,
    initial_idiotope,
    normalise_rows,
    random_idiotope,
    update_idiotope,
)
from idiotypic_robot.core.learning import RewardParams
from idiotypic_robot.core.network import NetworkParams
from idiotypic_robot.core.tables import read_antibodies, read_idiotope, read_paratope
from idiotypic_robot.errors import InputError
from idiotypic_robot.headless.runner import HeadlessRun, RunConfig
from idiotypic_robot.paths import config_path, world_path

RATES = IdiotopeRates(idiotope_increment=0.2, idiotope_decay=0.3)


def test_random_start_rows_sum_to_one_in_unit_interval() -> None:
    m = random_idiotope(10)
    assert m.shape == (16, 8)
    np.testing.assert_allclose(m.sum(axis=1), 1.0, atol=1e-12)
    assert (m >= 0).all() and (m <= 1).all()
    assert len(np.unique(m.round(9))) > 100  # random, not a constant matrix


def test_random_start_is_deterministic_per_seed() -> None:
    np.testing.assert_array_equal(random_idiotope(12), random_idiotope(12))
    assert not np.array_equal(random_idiotope(12), random_idiotope(13))


def test_random_start_is_its_own_stream() -> None:
    """Not the draws np.random.default_rng(seed) gives (the simulator's noise stream)."""
    plain = np.random.default_rng(7).random((16, 8))
    assert not np.allclose(random_idiotope(7), normalise_rows(plain))


def test_negative_score_moves_entry_towards_disallowed() -> None:
    start = random_idiotope(3)
    before = start.copy()
    after = update_idiotope(start, 4, 2, -0.01, RATES)
    np.testing.assert_array_equal(start, before)  # input untouched
    raw = before[4, 2] + 0.2 * (1 - before[4, 2])
    row = before[4].copy()
    row[2] = raw
    np.testing.assert_allclose(after[4], row / row.sum(), rtol=1e-12)
    assert after[4, 2] > before[4, 2]
    others = [j for j in range(8) if j != 2]
    assert (after[4, others] < before[4, others]).all()  # the rest of the row shrinks
    np.testing.assert_array_equal(np.delete(after, 4, axis=0), np.delete(before, 4, axis=0))


@pytest.mark.parametrize("reward", [0.0, 0.37])
def test_non_negative_score_decays_entry(reward: float) -> None:
    before = random_idiotope(5)
    after = update_idiotope(before, 9, 6, reward, RATES)
    row = before[9].copy()
    row[6] *= 1 - 0.3
    np.testing.assert_allclose(after[9], row / row.sum(), rtol=1e-12)
    assert after[9, 6] < before[9, 6]
    np.testing.assert_allclose(after.sum(axis=1), 1.0, atol=1e-12)


def test_repeated_negative_scores_approach_one_and_stay_normalised() -> None:
    m = random_idiotope(1)
    values = [m[0, 5]]
    for _ in range(200):
        m = update_idiotope(m, 0, 5, -1.0, RATES)
        values.append(m[0, 5])
    assert all(b > a for a, b in itertools.pairwise(values))
    assert values[-1] > 0.95
    np.testing.assert_allclose(m.sum(axis=1), 1.0, atol=1e-12)


def test_zero_rates_leave_the_matrix_unchanged() -> None:
    start = random_idiotope(2)
    still = IdiotopeRates(idiotope_increment=0.0, idiotope_decay=0.0)
    np.testing.assert_allclose(update_idiotope(start, 1, 1, -1.0, still), start, rtol=1e-12)


def test_zero_row_normalises_to_uniform() -> None:
    m = np.zeros((2, 8))
    m[1, 3] = 2.0
    out = normalise_rows(m)
    np.testing.assert_allclose(out[0], 1 / 8)
    np.testing.assert_allclose(out[1], np.eye(8)[3])


@pytest.mark.parametrize("field", ["idiotope_increment", "idiotope_decay"])
def test_rates_out_of_range_are_refused(field: str) -> None:
    values = {"idiotope_increment": 0.1, "idiotope_decay": 0.1, field: 1.5}
    with pytest.raises(InputError, match=field):
        IdiotopeRates(**values)


def test_rates_from_config_file() -> None:
    rates = IdiotopeRates.from_yaml()
    assert 0 <= rates.idiotope_increment <= 1 and 0 <= rates.idiotope_decay < 1


def test_variable_refused_with_s1() -> None:
    with pytest.raises(InputError, match="S1 has no network"):
        NetworkParams("S1", idiotope=VARIABLE)


def test_initial_idiotope_modes() -> None:
    np.testing.assert_array_equal(initial_idiotope(FIXED, None, 4), read_idiotope())
    np.testing.assert_array_equal(initial_idiotope(VARIABLE, None, 4), random_idiotope(4))
    given = config_path("idiotope.csv")
    np.testing.assert_array_equal(initial_idiotope(VARIABLE, given, 4), read_idiotope(given))


def _arbiter(mode: str) -> Arbiter:
    return Arbiter(read_paratope(config_path("paratope", "P1.csv")),
                   initial_idiotope(mode, None, 11), NetworkParams("S3", idiotope=mode),
                   RewardParams.from_yaml(), read_antibodies(), RATES)


def test_arbiter_learns_the_idiotope_only_when_variable() -> None:
    """Drive both arbiters with one short headless run's decisions."""
    run = HeadlessRun(RunConfig(world=str(world_path("maze.yaml")), system="S3",
                                paratope=str(config_path("paratope", "P1.csv")), seed=11,
                                timeout=30.0, idiotope_mode=VARIABLE))
    start = run.arbiter.idiotope.copy()
    summary = run.run()
    final = np.asarray(summary["final_idiotope"])
    assert summary["idiotope"] == VARIABLE
    assert not np.allclose(final, start)
    np.testing.assert_allclose(final.sum(axis=1), 1.0, atol=1e-5)
    rewards = [s["reward"] for s in summary["selections"] if s["reward"] is not None]
    assert any(r < 0 for r in rewards) and any(r >= 0 for r in rewards)
    fixed = HeadlessRun(RunConfig(world=str(world_path("maze.yaml")), system="S3",
                                  paratope=str(config_path("paratope", "P1.csv")), seed=11,
                                  timeout=30.0))
    fixed_summary = fixed.run()
    assert "final_idiotope" not in fixed_summary and "idiotope" not in fixed_summary
    np.testing.assert_array_equal(fixed.arbiter.idiotope, read_idiotope())
    assert _arbiter(FIXED).idiotope_rates is None
    assert _arbiter(VARIABLE).idiotope_rates == RATES


def test_headless_variable_run_is_deterministic_and_keeps_the_sim_stream() -> None:
    """Same seed, same run; and the simulator's noise draws do not depend on the idiotope's."""
    def go(mode: str) -> HeadlessRun:
        r = HeadlessRun(RunConfig(world=str(world_path("maze.yaml")), system="S3",
                                  paratope=str(config_path("paratope", "P2.csv")), seed=13,
                                  timeout=20.0, idiotope_mode=mode))
        r.run()
        return r

    a, b, fixed = go(VARIABLE), go(VARIABLE), go(FIXED)
    assert a.summary()["final_idiotope"] == b.summary()["final_idiotope"]
    assert a.selections == b.selections
    assert a.selections != fixed.selections  # the idiotope changed the decisions...
    # ... but not the simulator's noise streams (drawn every tick whatever the robot does).
    assert a.sim.tick == fixed.sim.tick
    for name in ("_sense_rng", "_motion_rng"):
        assert (str(getattr(a.sim, name).bit_generator.state)
                == str(getattr(fixed.sim, name).bit_generator.state)), name
