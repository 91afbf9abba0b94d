"""Protocols with generated worlds: expansion, materialised files, records, resume, the
existing protocols' hashes, and the generalisation report's paired tests."""

from __future__ import annotations

import argparse
import hashlib
import json
import random
from pathlib import Path

import pytest
from results_helpers import write_results

from idiotypic_robot.cli import experiment as experiment_cli
from idiotypic_robot.cli.main import main as cli_main
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments import generated_worlds, stats
from idiotypic_robot.experiments.protocol import build_protocol, load_protocol, load_settings
from idiotypic_robot.sim import load_world
from idiotypic_robot.sim.world.generator import world_sha256

# Protocol hash and sha256 of the run ids (in order, one a line) of every protocol as they
# were before generated worlds existed (measured on commit 753082d): they must not move. The
# hashes are those with phi 5.11 (config/score.yaml since the raster profile's pre-trials; the
# hash covers phi, so with 6.72 and 9.67 they were others; the run ids did not move).
PINNED = {
    "b-sweep": ("5b0fde3fa3d037c1", "69a7e88ffa97ae6b"),
    "k1-sweep": ("6fbfaf7e8c31a33a", "368f8d66afee3ffe"),
    "main": ("43feeb08b9124364", "5b0035d77304cf01"),
    "params": ("ac53abb23790abb9", "1ebd4b913cbab188"),
    "pretrials": ("aa7dfaa015c14383", "d3bbee69de6ffd5e"),
    "smoke": ("bf2628359a0cf1a8", "a3821e77558bfda7"),
    "weak": ("d8cd9f419b4acabf", "58a1d84877a186e7"),
}


def fake_run(config: dict) -> dict:
    """Stand-in for run_headless: loads the world it is given (the generated file must be
    there and valid) and returns a summary depending on the world and the system."""
    world = load_world(config["world"])
    stalls = len(world.boxes) + {"S1": 9, "S2": 5, "S3": 0}[config["system"]]
    return {"finished": False, "t": 30.0, "stalls": stalls, "world_name": world.name,
            "rates": {}, "long_stall_sequences": []}


def test_existing_protocols_keep_their_hashes_and_run_ids():
    for name, (digest, ids_digest) in PINNED.items():
        proto = load_protocol(name)
        ids = "\n".join(r.run_id for r in proto.runs)
        assert (proto.hash, hashlib.sha256(ids.encode()).hexdigest()[:16]) == (
            digest, ids_digest), name
        assert all("world_generator" not in r.to_dict() for r in proto.runs)


def _doc(**world) -> dict:
    return {"name": "gen-test", "phi": 9.0,
            "defaults": {"world": {"generate": {"seeds": [3, 1], "rooms": 3, **world}},
                         "paratopes": ["P1", "P2"], "seeds": [10, 11], "timeout": 30.0},
            "groups": [{"id": "S1", "system": "S1"}, {"id": "S3", "system": "S3"}]}


def test_a_generate_block_expands_into_one_world_per_seed():
    proto = build_protocol(_doc(), "gen-test.yaml", load_settings())
    assert len(proto.runs) == 2 * 2 * 2 * 2  # groups x world seeds x paratopes x run seeds
    assert [r.run_id for r in proto.runs[:5]] == [
        "S1/gen-s3/P1/s10/k1=0.625/b=80", "S1/gen-s3/P1/s11/k1=0.625/b=80",
        "S1/gen-s3/P2/s10/k1=0.625/b=80", "S1/gen-s3/P2/s11/k1=0.625/b=80",
        "S1/gen-s1/P1/s10/k1=0.625/b=80"]
    assert proto.runs[0].world_generator == {"seed": 3, "rooms": 3, "size": 9.0,
                                             "obstacles": [3, 5], "door_width": 1.2}
    other = build_protocol(_doc(size=8.0), "gen-test.yaml", load_settings())
    assert other.hash != proto.hash  # the options are part of the runs


def test_the_generalisation_protocol_is_as_fixed():
    proto = load_protocol("generalisation")
    assert len(proto.runs) == 3 * 20 * 5
    assert {r.world_generator["seed"] for r in proto.runs} == set(range(1, 21))
    assert {r.seed for r in proto.runs} == {10} and {r.system for r in proto.runs} == {
        "S1", "S2", "S3"}
    assert {r.paratope for r in proto.runs} == {"P1", "P2", "P3", "P4", "P5"}
    defaults = generated_worlds.generator_config()["options"]
    assert all(r.world_generator["rooms"] == defaults["rooms"]["default"] for r in proto.runs)
    assert "generalisation" in proto.report


@pytest.mark.parametrize(("change", "message"), [
    ({"mirror": "mirror.yaml"}, "mirror 'mirror.yaml' with a generated world"),
    ({"world": {"generate": {"seeds": [1], "rooms": 40}}},
     "world.generate.rooms 40: must be in 2..16"),
    ({"world": {"generate": {"seeds": [1, 1]}}}, "world.generate.seeds [1, 1] repeat a seed"),
    ({"world": {"generate": {"seeds": []}}}, "world.generate.seeds [] must be a count"),
    ({"world": {"generate": {"seeds": [1], "colour": 1}}}, "world.generate: unknown key"),
    ({"world": {"generate": {"seeds": [1], "obstacles": [4, 2]}}}, "LO 4 is above HI 2"),
    ({"world": {"build": {}}}, "must be a file name or {generate"),
])
def test_bad_generate_blocks_name_the_key(change, message):
    doc = _doc()
    doc["defaults"].update(change)
    with pytest.raises(InputError, match="group 'S1'") as err:
        build_protocol(doc, "gen-test.yaml", load_settings())
    assert message in str(err.value)


def _experiment(protocol: Path, out: Path, resume: bool = False) -> int:
    args = argparse.Namespace(protocol=str(protocol), out=out, workers=1, scheduler=None,
                              resume=resume, retry_failed=False, keep_trajectories=False,
                              max_runs=None, no_progress=True)
    return experiment_cli.run(args, runner=fake_run)


def test_worlds_are_written_before_the_runs_and_named_in_every_record(tmp_path, monkeypatch):
    monkeypatch.setenv("IDIOTYPIC_CACHE_DIR", str(tmp_path / "cache"))
    doc = _doc()
    doc["defaults"]["paratopes"] = ["P1"]
    doc["defaults"]["seeds"] = [10]
    path = tmp_path / "gen-test.yaml"
    path.write_text(json.dumps(doc))
    out = tmp_path / "res"
    assert _experiment(path, out) == 0
    meta = json.loads((out / "meta.json").read_text())
    held = {w["seed"]: w for w in meta["generated_worlds"]}
    assert sorted(held) == [1, 3]
    records = [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines()]
    assert len(records) == 4 and all(r["status"] == "ok" for r in records)
    for rec in records:
        gen = rec["spec"]["world_generator"]
        entry = held[gen["seed"]]
        text = (out / entry["file"]).read_text()
        assert world_sha256(text) == gen["sha256"] == entry["sha256"]
        assert entry["file"] == f"worlds/{gen['sha256'][:16]}.yaml"
        assert gen["rooms"] == 3 and rec["result"]["world_name"] == f"gen-s{gen['seed']}"
        assert (tmp_path / "cache" / "worlds" / f"{gen['sha256']}.yaml").read_text() == text
    # resume: the worlds the results dir holds are used as they are (nothing regenerated)
    def no_generation(*_args, **_kw):
        raise AssertionError("resume regenerated a world")

    monkeypatch.setattr(generated_worlds, "generate_world", no_generation)
    assert _experiment(path, out, resume=True) == 0
    assert len((out / "results.jsonl").read_text().splitlines()) == 4
    # a worker whose cache lost the file makes it again from the options (and checks it)
    monkeypatch.undo()
    monkeypatch.setenv("IDIOTYPIC_CACHE_DIR", str(tmp_path / "empty-cache"))
    gen = records[0]["spec"]["world_generator"]
    assert world_sha256(generated_worlds.world_file(gen).read_text()) == gen["sha256"]
    with pytest.raises(InputError, match="the results name 0000000000000000"):
        generated_worlds.world_file({**gen, "sha256": "0" * 64})


def test_other_generator_options_are_refused_on_resume(tmp_path, monkeypatch):
    monkeypatch.setenv("IDIOTYPIC_CACHE_DIR", str(tmp_path / "cache"))
    doc = _doc()
    doc["defaults"].update(paratopes=["P1"], seeds=[10])
    doc["defaults"]["world"]["generate"]["seeds"] = [2]
    path = tmp_path / "gen-test.yaml"
    path.write_text(json.dumps(doc))
    assert _experiment(path, tmp_path / "res") == 0
    doc["defaults"]["world"]["generate"]["obstacles"] = [1, 2]
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="holds results of protocol 'gen-test'"):
        _experiment(path, tmp_path / "res", resume=True)


# ---- the generalisation report ---------------------------------------------------------------

PHI = 9.0


def _results(folder: Path, shift: float, worlds: int = 6, paratopes: int = 4) -> None:
    """S1 and S3 runs in the same worlds: world difficulty varies a lot, S3 has `shift` fewer
    stalls than S1 with the same paratope in the same world (plus small noise)."""
    rng = random.Random(5)
    lines = []
    for w in range(1, worlds + 1):
        difficulty = rng.uniform(10, 200)
        for p in range(1, paratopes + 1):
            base = difficulty + rng.uniform(-5, 5)
            for system, stalls in (("S1", base), ("S3", base - shift + rng.uniform(-1, 1))):
                rid = f"{system}/gen-s{w}/P{p}/s10/k1=0.625/b=80"
                spec = {"run_id": rid, "protocol": "generalisation", "group": system,
                        "label": system, "system": system, "world": f"gen-s{w}",
                        "stage": "first", "paratope": f"P{p}", "seed": 10, "phi": PHI,
                        "world_generator": {"seed": w, "sha256": f"{w:064x}"}}
                lines.append({"run_id": rid, "status": "ok", "spec": spec,
                              "result": {"t": 1200.0, "stalls": stalls}})
    write_results(folder, "generalisation", ["generalisation", "summary"], lines, PHI)


def _runs(folder: Path) -> list[dict]:
    return [json.loads(x) for x in (folder / "results.jsonl").read_text().splitlines()]


def _S(rec: dict) -> float:
    return (PHI * rec["result"]["stalls"] + rec["result"]["t"]) / 2


def test_generalisation_report_pairs_runs_by_world_and_paratope(tmp_path):
    _results(tmp_path / "res", shift=4.0)
    assert cli_main(["report", str(tmp_path / "res")]) == 0
    data = json.loads((tmp_path / "res" / "report.json").read_text())["generalisation"]
    assert data["worlds"] == 6 and len(data["per_world"]) == 6
    s = data["paired"]["S3 < S1"]["S"]
    assert s["n"] == 24
    assert s["mean_diff"] == pytest.approx(-4.0 * PHI / 2, abs=0.5 * PHI / 2)
    assert s["significant"] == 0.99 and s["significant_wilcoxon"] == 0.99
    assert data["paired"]["S3 < S1"]["t"]["p"] is None  # t identical in every pair
    assert data["lowest_S_worlds"] == {"S1": 0, "S3": 6}
    # the same runs unpaired: the worlds' spread hides the shift from Welch's test
    pooled = json.loads((tmp_path / "res" / "report.json").read_text())["generalisation_pooled"]
    assert pooled["S3"]["N"] == pooled["S1"]["N"] == 24
    s1 = [r for r in _runs(tmp_path / "res") if r["spec"]["system"] == "S1"]
    s3 = [r for r in _runs(tmp_path / "res") if r["spec"]["system"] == "S3"]
    welch = stats.one_tailed([_S(r) for r in s3], [_S(r) for r in s1], "less")
    assert welch["significant"] is None
    md = (tmp_path / "res" / "report.md").read_text()
    assert "## Generalisation: 2 systems over 6 generated worlds" in md
    assert "| S3 < S1 | S | 24 |" in md


def test_generalisation_report_finds_no_difference_where_there_is_none(tmp_path):
    _results(tmp_path / "res", shift=-4.0)  # S3 worse: H1 (S3 lower) must not hold
    assert cli_main(["report", str(tmp_path / "res")]) == 0
    data = json.loads((tmp_path / "res" / "report.json").read_text())["generalisation"]
    s = data["paired"]["S3 < S1"]["S"]
    assert s["mean_diff"] > 0 and s["significant"] is None and s["significant_wilcoxon"] is None
