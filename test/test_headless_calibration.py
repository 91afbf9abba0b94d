"""The task calibration of issue 3: S1 pre-trials (P1-P5 x 2 seeds, strong learning).

Every run finishes, mean t lies in [120, 600] s, mean n_s >= 5, and config/score.yaml's phi is
the phi these runs give (mean t / mean n_s, eq. 17).
"""

import statistics
from concurrent.futures import ProcessPoolExecutor

import pytest

from idiotypic_robot.experiments.protocol import load_protocol, runner_config
from idiotypic_robot.headless.metrics import ScoreParams
from idiotypic_robot.headless.runner import run_headless

pytestmark = pytest.mark.slow


def run_spec(config: dict) -> dict:
    out = run_headless(config)
    return {"finished": out["finished"], "t": out["t"], "stalls": out["stalls"]}


def test_pretrials_calibration():
    protocol = load_protocol("pretrials")
    assert len(protocol.runs) == 10 and {r.system for r in protocol.runs} == {"S1"}
    assert {r.weak for r in protocol.runs} == {False}
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(run_spec, [runner_config(r) for r in protocol.runs]))
    assert all(r["finished"] for r in results), results
    mean_t = statistics.mean(r["t"] for r in results)
    mean_n = statistics.mean(r["stalls"] for r in results)
    assert 120.0 <= mean_t <= 600.0
    assert mean_n >= 5.0
    assert ScoreParams.from_yaml().phi == pytest.approx(mean_t / mean_n, abs=0.005)
