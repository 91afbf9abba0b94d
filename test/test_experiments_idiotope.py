"""The variable idiotope in protocols (key `idiotope`), the idiotope protocol and its report."""

from __future__ import annotations

import json
import math
import random
import statistics
from pathlib import Path

import numpy as np
import pytest
from results_helpers import write_results

from idiotypic_robot.cli.main import main as cli_main
from idiotypic_robot.core.idiotope import random_idiotope
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.executor import execute_run
from idiotypic_robot.experiments.protocol import load_protocol, runner_config

# The protocols as they were before the `idiotope` key existed (hash, run count, sha256 of
# the run ids joined by newlines, first 16 hex digits), measured at commit 753082d; the
# hashes are those with phi 5.11 (config/score.yaml since the raster profile's pre-trials; the
# hash covers phi, so with 6.72 and 9.67 they were others; the run ids did not move).
BEFORE = {
    "b-sweep": ("5b0fde3fa3d037c1", 330, "69a7e88ffa97ae6b"),
    "k1-sweep": ("6fbfaf7e8c31a33a", 294, "368f8d66afee3ffe"),
    "main": ("43feeb08b9124364", 180, "5b0035d77304cf01"),
    "params": ("ac53abb23790abb9", 60, "1ebd4b913cbab188"),
    "pretrials": ("aa7dfaa015c14383", 30, "d3bbee69de6ffd5e"),
    "smoke": ("bf2628359a0cf1a8", 9, "a3821e77558bfda7"),
    "weak": ("d8cd9f419b4acabf", 60, "58a1d84877a186e7"),
}


@pytest.mark.parametrize("name", sorted(BEFORE))
def test_existing_protocols_keep_their_run_ids_and_hashes(name: str) -> None:
    import hashlib

    proto = load_protocol(name)
    ids = hashlib.sha256("\n".join(r.run_id for r in proto.runs).encode()).hexdigest()[:16]
    assert (proto.hash, len(proto.runs), ids) == BEFORE[name]
    assert all(r.idiotope is None and "idiotope" not in r.to_dict() for r in proto.runs)
    assert all(runner_config(r)["idiotope_mode"] == "fixed" for r in proto.runs)


def test_idiotope_protocol_pairs_fixed_and_variable() -> None:
    proto = load_protocol("idiotope")
    assert len(proto.runs) == 60 and "idiotope" in proto.report
    fixed = [r for r in proto.runs if r.idiotope is None]
    variable = [r for r in proto.runs if r.idiotope == "variable"]
    assert len(fixed) == len(variable) == 30
    assert all(r.system == "S3" and r.world == "maze.yaml" for r in proto.runs)
    key = [(r.paratope, r.seed) for r in fixed]
    assert key == [(r.paratope, r.seed) for r in variable]
    assert {s for _, s in key} == set(range(10, 16))
    assert {p for p, _ in key} == {"P1", "P2", "P3", "P4", "P5"}
    assert all(r.run_id.endswith("/idiotope=variable") for r in variable)
    assert not any("idiotope" in r.run_id for r in fixed)
    assert runner_config(variable[0])["idiotope_mode"] == "variable"


def _doc(tmp_path: Path, group: dict) -> str:
    doc = {"name": "x", "phi": 9.0, "defaults": {"world": "maze.yaml", "paratopes": ["P1"],
                                                 "seeds": 2}, "groups": [group]}
    path = tmp_path / "x.yaml"
    path.write_text(json.dumps(doc))
    return str(path)


@pytest.mark.parametrize(("group", "message"), [
    ({"id": "a", "system": "S1", "idiotope": "variable"}, "needs system S2 or S3"),
    ({"id": "a", "system": "S3", "idiotope": "varied"}, "'idiotope' = 'varied' is not one of"),
    ({"id": "a", "system": "S3", "idiotope": "variable", "mirror": "mirror.yaml"},
     "with mirror"),
])
def test_bad_idiotope_keys_are_one_line_errors(tmp_path, group, message) -> None:
    path = _doc(tmp_path, group)
    with pytest.raises(InputError, match=message) as info:
        load_protocol(path)
    assert path in str(info.value) and "\n" not in str(info.value)


def test_a_variable_run_through_the_executor_carries_its_final_idiotope() -> None:
    spec = next(r for r in load_protocol("idiotope").runs if r.idiotope)
    d = {**spec.to_dict(), "timeout": 15.0}
    from idiotypic_robot.experiments.executor import DEFAULT_RUNNER

    rec = execute_run(d, None, DEFAULT_RUNNER, ["trajectory", "selections"])
    assert rec["status"] == "ok", rec.get("error")
    final = np.asarray(rec["result"]["final_idiotope"])
    assert final.shape == (16, 8) and not np.allclose(final, random_idiotope(spec.seed))


# ---- the report -----------------------------------------------------------------------------

PHI = 9.0


def _run(group: str, label: str, seed: int, paratope: str, variable: bool, t: float,
         stalls: int, doorways: int) -> dict:
    rid = f"{group}/maze/{paratope}/s{seed}/k1=0.625/b=80" + ("/idiotope=variable" * variable)
    spec = {"run_id": rid, "protocol": "idiotope", "group": group, "label": label,
            "system": "S3", "world": "maze.yaml", "stage": "first", "paratope": paratope,
            "seed": seed, "weak": False, "k1": 0.625, "b": 80.0, "k2": 0.05, "timeout": None,
            "phi": PHI, "depends_on": None}
    result: dict = {"finished": doorways == 5, "t": t, "stalls": stalls, "rates": {},
                    "doorways_passed": doorways}
    if variable:
        spec["idiotope"] = "variable"
        result["final_idiotope"] = random_idiotope(seed + 100).tolist()
    return {"run_id": rid, "status": "ok", "spec": spec, "result": result}


def test_idiotope_report_paired_test_matches_an_independent_computation(tmp_path) -> None:
    rng = random.Random(3)
    lines, pairs = [], []
    for paratope in ("P1", "P2"):
        for seed in range(10, 16):
            f = _run("S3", "S3 fixed", seed, paratope, False, rng.uniform(200, 900),
                     rng.randint(5, 80), rng.randint(0, 5))
            v = _run("S3-variable", "S3 variable", seed, paratope, True, rng.uniform(200, 900),
                     rng.randint(5, 80), rng.randint(0, 5))
            lines += [f, v]
            pairs.append((f, v))
    rng.shuffle(lines)  # pairing is by key, not by order
    folder = write_results(tmp_path / "idiotope", "idiotope", ["idiotope", "summary"], lines,
                           PHI)
    assert cli_main(["report", str(folder)]) == 0
    data = json.loads((folder / "report.json").read_text())
    md = (folder / "report.md").read_text()
    assert "Fixed vs variable idiotope" in md and "Paired by paratope and seed" in md

    def score(r: dict) -> float:
        return (PHI * r["result"]["stalls"] + r["result"]["t"]) / 2

    diffs = [score(v) - score(f) for f, v in pairs]
    n = len(diffs)
    t = statistics.mean(diffs) / (statistics.stdev(diffs) / math.sqrt(n))
    got = data["idiotope_idiotope_paired"]["S"]
    assert got["n"] == n
    assert got["mean_diff"] == pytest.approx(statistics.mean(diffs))
    assert got["t"] == pytest.approx(t)
    assert got["variable_lower"] == sum(d < 0 for d in diffs)
    # two-tailed p from the t distribution with n - 1 df (regularised incomplete beta)
    from scipy.special import betainc

    df = n - 1
    p = betainc(df / 2, 0.5, df / (df + t * t))
    assert got["p"] == pytest.approx(p, rel=1e-9)
    doors = [v["result"]["doorways_passed"] - f["result"]["doorways_passed"] for f, v in pairs]
    got_doors = data["idiotope_idiotope_paired"]["doorways"]
    assert got_doors["mean_diff"] == pytest.approx(statistics.mean(doors))
    assert got_doors["sd_diff"] == pytest.approx(statistics.stdev(doors))
    assert data["idiotope_idiotope_paired"]["finished"] == {
        "S3 fixed": sum(f["result"]["finished"] for f, _ in pairs),
        "S3 variable": sum(v["result"]["finished"] for _, v in pairs)}
    mats = data["idiotope_idiotope_matrices"]
    assert mats["runs"] == n and len(mats["mean_final_idiotope"]) == 16
    assert data["idiotope_idiotope"]["S3 variable"]["N"] == n
