"""`zero_match` in whole runs: the headless runner draws from the run seed's own stream, a
lockstep graph run (arbiter_node's `seed`, which `idiotypic launch` passes) draws alike, and
a calibration file may search it (params/network.yaml's one calibrated key).

The paratopes have zero columns, so every T1 is 0 whenever those antigens are dominant.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from idiotypic_robot.core.config import network_params
from idiotypic_robot.core.network import zero_match_rng
from idiotypic_robot.core.tables import read_paratope, write_matrix
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration.parameters import documents
from idiotypic_robot.experiments.calibration.plan import load_plan
from idiotypic_robot.headless.runner import run_headless
from idiotypic_robot.params.table import ZERO_MATCH_READINGS as READINGS
from idiotypic_robot.paths import config_overlay, config_path, world_path

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]
NETWORK = config_path("params", "network.yaml")


def _network(reading: str) -> dict[str, Any]:
    doc = yaml.safe_load(NETWORK.read_text())
    doc["arbiter_node"]["ros__parameters"]["zero_match"] = reading
    return doc


def _winners(reading: str, seed: int, paratope: np.ndarray, system: str = "S1") -> list[int]:
    summary = run_headless({
        "world": str(world_path("maze.yaml")), "system": system, "seed": seed,
        "paratope_matrix": paratope.tolist(), "timeout": 60.0, "keep_trajectory": False,
        "config_files": {"params/network.yaml": _network(reading)}})
    return [s["stage1_winner"] for s in summary["selections"]]


def test_headless_run_draws_from_the_seeds_stream():
    zeros = np.zeros((16, 8))  # every T1 = 0 until a positive score
    assert _winners("lowest", 12, zeros)[0] == 0
    for seed in (12, 13):
        assert _winners("uniform", seed, zeros)[0] == int(zero_match_rng(seed).integers(16))
    some = read_paratope(config_path("paratope", "P2.csv"))
    some[:, [3, 4]] = 0.0  # open space / enclosed: often dominant
    for system in ("S1", "S3"):
        first = _winners("uniform", 12, some, system)
        assert first == _winners("uniform", 12, some, system)
        assert first != _winners("uniform", 13, some, system)
        assert first != _winners("lowest", 12, some, system)


def _json(cmd: list[str], env: dict[str, str], timeout: float) -> dict:
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0, out.stderr[-2000:]
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    assert len(lines) == 1, out.stdout[-2000:]
    return json.loads(lines[0])


@pytest.mark.timeout(180)
def test_lockstep_graph_equals_headless_with_uniform_zero_match(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    paratope = read_paratope(config_path("paratope", "P2.csv"))
    paratope[:, [3, 4]] = 0.0
    write_matrix(tmp_path / "p.csv", paratope, "P2 with columns 3 and 4 at 0")
    params = tmp_path / "zero_match.yaml"
    params.write_text("arbiter_node:\n  ros__parameters:\n    zero_match: uniform\n")
    args = ["--world", str(ROOT / "worlds" / "maze.yaml"), "--system", "S3", "--paratope",
            str(tmp_path / "p.csv"), "--seed", "12", "--timeout", "60", "--params",
            str(params), "--json"]
    headless = _json([*CLI, "run", *args], dict(os.environ), 60)
    lowest = _json([*CLI, "run", *args[:-3], "--json"], dict(os.environ), 60)
    assert headless["selections"] != lowest["selections"]  # the draws made a difference
    graph = _json([*CLI, "launch", *args, "--lockstep", "--real-time-factor", "0"], ros_env, 150)
    rest = {k: v for k, v in graph.items() if k != "trajectory"}
    assert rest == {k: v for k, v in headless.items() if k != "trajectory"}


def _calibration(tmp_path: Path, **extra: Any) -> Path:
    doc = yaml.safe_load(config_path("calibration", "paper-s1.yaml").read_text())
    doc["parameters"].update(extra)
    path = tmp_path / "cal.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


ZERO_MATCH_ENTRY = {"file": "params/network.yaml", "node": "arbiter_node", "key": "zero_match",
                    "choices": list(READINGS)}


def test_calibration_searches_zero_match(tmp_path: Path):
    plan = load_plan(str(_calibration(tmp_path, zero_match=ZERO_MATCH_ENTRY)))
    [param] = [p for p in plan.parameters if p.name == "zero_match"]
    assert param.kind == "choice" and list(param.choices or {}) == list(READINGS)
    assert param.base == "lowest"
    for reading in READINGS:
        files = documents(plan.parameters, {"zero_match": reading}, plan.bases)
        network = files["params/network.yaml"]["arbiter_node"]["ros__parameters"]
        assert network["zero_match"] == reading
        assert network["system"] == _network("lowest")["arbiter_node"]["ros__parameters"][
            "system"]  # the rest of the file as it is
        with config_overlay(files):
            assert network_params(system="S1").zero_match == reading


@pytest.mark.parametrize("entry", [
    {"file": "params/network.yaml", "node": "arbiter_node", "key": "system",
     "choices": ["S1", "S3"]},
    {"file": "params/network.yaml", "node": "arbiter_node", "key": "k1", "low": 0.1,
     "high": 0.9},
])
def test_calibration_refuses_the_rest_of_network_yaml(tmp_path: Path, entry: dict):
    """Also when zero_match, from the same file, comes first."""
    path = _calibration(tmp_path, zero_match=ZERO_MATCH_ENTRY, other=entry)
    with pytest.raises(InputError) as info:
        load_plan(str(path))
    assert "parameters.other.file: 'params/network.yaml'" in str(info.value)
    assert "only its zero_match" in str(info.value)
