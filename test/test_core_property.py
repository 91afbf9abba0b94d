"""Property: in S2 the idiotypic difference rate never rises with k1 (paper Fig. 4)."""

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from idiotypic_robot.core.network import NetworkParams, select

K1_GRID = np.round(np.linspace(0.0, 1.0, 11), 2)


@st.composite
def worlds(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    p = rng.uniform(0.0, 1.0, size=(16, 8))
    p[rng.random((16, 8)) < 0.05] = 0.0  # some zero matches exercise the G rule
    idiotope = rng.dirichlet(np.ones(8) * 0.5, size=16)
    situations = []
    for _ in range(draw(st.integers(1, 25))):
        ids = rng.choice(8, size=int(rng.integers(1, 5)), replace=False)
        flags = np.zeros(8, dtype=bool)
        flags[ids] = True
        situations.append((flags, int(rng.choice(ids))))
    return p, idiotope, situations


@settings(max_examples=150, deadline=None)
@given(worlds())
def test_s2_difference_count_non_increasing_in_k1(world):
    p, idiotope, situations = world
    ones = np.ones(16)
    counts = []
    for k1 in K1_GRID:
        params = NetworkParams("S2", k1=float(k1))
        selections = [select(p, idiotope, flags, d, ones, params) for flags, d in situations]
        counts.append(sum(s.winner != s.stage1_winner for s in selections))
    assert all(a >= b for a, b in itertools.pairwise(counts)), counts


@settings(max_examples=100, deadline=None)
@given(worlds())
def test_s3_concentrations_stay_normalised(world):
    p, idiotope, situations = world
    c = np.ones(16)
    for flags, d in situations:
        s = select(p, idiotope, flags, d, c, NetworkParams("S3"))
        assert abs(s.concentrations.sum() - 16.0) < 1e-9
        c = s.concentrations
