"""`idiotypic evolve` end to end: 2 generations of 4 on 2 short real runs, its resume, its stop.

The runs are the real headless runner (S3, Maze World) cut off at SHORT_RUN_S simulated s.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from process_helpers import stop_when

from idiotypic_robot.cli.main import main as cli_main
from idiotypic_robot.core.tables import read_paratope
from idiotypic_robot.experiments.inputs import check_inputs
from idiotypic_robot.experiments.protocol import build_protocol, load_settings
from idiotypic_robot.experiments.store import read_records
from idiotypic_robot.paths import config_path, world_path

SHORT_RUN_S = 30.0
CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]
COMPARED = ["stats.csv", "stats.json", "evolution.yaml"]


def tiny_doc(**ga: object) -> dict:
    doc = yaml.safe_load(config_path("evolution", "paratopes.yaml").read_text())
    doc["name"] = "tiny"
    doc["training"].update(seeds=[200, 201], timeout=SHORT_RUN_S)
    doc["ga"].update({"population": 4, "generations": 2, "include": ["P1"], "elites": 1,
                      "tournament": 2, "mutation_rate": 0.2, **ga})
    return doc


def write(tmp_path: Path, doc: dict, name: str = "tiny.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def evolve(path: Path, out: Path, *extra: str) -> int:
    return cli_main(["evolve", str(path), "--out", str(out), "--workers", "2", "--no-progress",
                     *extra])


def same_outputs(a: Path, b: Path) -> None:
    """Two output dirs hold the same evolution: checkpoints, stats, best, every run's score."""
    gens_a = sorted((a / "generations").iterdir())
    assert [p.name for p in gens_a] == [p.name for p in sorted((b / "generations").iterdir())]
    for p in gens_a:
        assert json.loads(p.read_text()) == json.loads((b / "generations" / p.name).read_text())
    for name in COMPARED:
        assert (a / name).read_text() == (b / name).read_text(), name
    assert np.array_equal(read_paratope(a / "best.csv"), read_paratope(b / "best.csv"))
    best_a, best_b = (json.loads((d / "best.json").read_text()) for d in (a, b))
    assert {**best_a, "command": None} == {**best_b, "command": None}  # --out differs
    runs_a, runs_b = read_records(a / "evaluations"), read_records(b / "evaluations")
    assert sorted(runs_a) == sorted(runs_b)
    assert {k: r["result"]["score"] for k, r in runs_a.items()} == \
        {k: r["result"]["score"] for k, r in runs_b.items()}


@pytest.fixture(scope="module")
def full(tmp_path_factory) -> dict:
    """One uninterrupted evolution through the CLI (shared by the tests below)."""
    tmp = tmp_path_factory.mktemp("evolve")
    path = write(tmp, tiny_doc(), "tiny.yaml")
    out = tmp / "full"
    code = evolve(path, out)
    return {"path": path, "out": out, "code": code, "tmp": tmp}


def test_two_generations_of_four_end_to_end(full, tmp_path, capsys):
    out = full["out"]
    assert full["code"] == 0
    gens = [json.loads((out / "generations" / f"gen-000{g}.json").read_text()) for g in (0, 1)]
    assert [len(g["population"]) for g in gens] == [4, 4]
    assert np.array_equal(gens[0]["population"][0], read_paratope(config_path("paratope",
                                                                              "P1.csv")))
    records = read_records(out / "evaluations")
    assert all(r["status"] == "ok" for r in records.values())
    assert {r["result"]["t"] for r in records.values()} == {SHORT_RUN_S}
    # generation 1's elite is generation 0's best, not run again (4 + 3 individuals x 2 runs)
    best0 = int(np.argmin(gens[0]["fitness"]))
    assert gens[1]["population"][0] == gens[0]["population"][best0]
    assert gens[1]["fitness"][0] == gens[0]["fitness"][best0]
    assert len(records) == 2 * len(set(gens[0]["ids"]) | set(gens[1]["ids"]))
    for g in gens:  # fitness = mean S of the individual's runs
        for mid, value, ev in zip(g["ids"], g["fitness"], g["evaluations"], strict=True):
            scores = [records[f"{mid}/maze/s{s}"]["result"]["score"] for s in (200, 201)]
            assert value == pytest.approx(np.mean(scores)) and ev["runs"]
    stats = (out / "stats.csv").read_text().splitlines()
    assert stats[0].startswith("generation,best,mean") and len(stats) == 3
    assert (out / "fitness.png").read_bytes()[:4] == b"\x89PNG"
    best = json.loads((out / "best.json").read_text())
    assert best["fitness"] == min(f for g in gens for f in g["fitness"])
    # best.csv is exactly the evaluated matrix, and `idiotypic run --paratope` scores it alike
    assert np.array_equal(read_paratope(out / "best.csv"), np.array(best["matrix"]))
    capsys.readouterr()
    code = cli_main(["run", "--world", str(world_path("maze.yaml")), "--system", "S3", "--paratope",
                     str(out / "best.csv"), "--seed", "200", "--timeout", str(SHORT_RUN_S),
                     "--json"])
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert code == 0 and summary["score"] == best["runs"][f"{best['id']}/maze/s200"]
    # a protocol accepts it as a paratope
    doc = {"name": "check", "defaults": {"world": "maze.yaml", "system": "S3", "seeds": [10],
                                         "paratopes": [str(out / "best.csv"), "P1"]},
           "groups": [{"id": "S3"}]}
    check_inputs(build_protocol(doc, "check.yaml", load_settings()))


def test_resume_after_generation_0_or_mid_generation_is_identical(full, tmp_path):
    path, out = full["path"], full["out"]
    stopped = tmp_path / "stopped"
    assert evolve(path, stopped, "--generations", "1") == 0
    assert sorted(p.name for p in (stopped / "generations").iterdir()) == ["gen-0000.json"]
    assert evolve(path, stopped) == 2  # needs --resume
    assert evolve(path, stopped, "--resume") == 0
    same_outputs(out, stopped)
    # killed mid-generation 1: its checkpoint not written, only 2 of its runs recorded
    cut = tmp_path / "cut"
    shutil.copytree(out, cut)
    (cut / "generations" / "gen-0001.json").unlink()
    gen0 = json.loads((out / "generations" / "gen-0000.json").read_text())
    results = cut / "evaluations" / "results.jsonl"
    lines = results.read_text().splitlines()
    keep = 2 * len(set(gen0["ids"])) + 2
    results.write_text("\n".join(lines[:keep]) + "\n" + lines[keep][:30])  # a torn last line
    assert evolve(path, cut, "--resume") == 0
    same_outputs(out, cut)
    assert len(read_records(cut / "evaluations")) == len(lines)


def test_resume_with_another_file_is_refused(full, tmp_path, capsys):
    other = write(tmp_path, tiny_doc(mutation_rate=0.3), "tiny.yaml")
    capsys.readouterr()
    assert evolve(other, full["out"], "--resume") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "with other contents" in err[0] and "use another --out" in err[0]
    other_world = tiny_doc()
    other_world["training"]["worlds"] = ["mirror.yaml"]
    assert evolve(write(tmp_path, other_world, "w.yaml"), full["out"], "--resume") == 2
    # the description may change (not part of the hash), so may --generations
    described = tiny_doc()
    described["description"] = "another description"
    copy = tmp_path / "copy"
    shutil.copytree(full["out"], copy)
    assert evolve(write(tmp_path, described, "d.yaml"), copy, "--resume", "--generations",
                  "1") == 0


def test_out_dir_not_an_evolution_is_refused(tmp_path, capsys):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "notes.txt").write_text("mine")
    assert evolve(write(tmp_path, tiny_doc()), tmp_path / "out") == 2
    assert "not empty and holds no evolution" in capsys.readouterr().err


@pytest.mark.timeout(300)
@pytest.mark.parametrize("how", ["SIGINT", "SIGKILL"])
def test_stopped_evolution_leaves_no_worker_and_resumes(tmp_path, how):
    doc = tiny_doc(generations=3)
    doc["training"]["timeout"] = 300.0  # runs of about 0.5 s wall: time to stop mid-generation
    path = write(tmp_path, doc)
    out = tmp_path / "out"
    cmd = [*CLI, "evolve", str(path), "--out", str(out), "--workers", "2", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    left, err = stop_when(proc, (out / "generations" / "gen-0000.json").is_file, how, 180)
    assert not left, f"left running after {how}: {sorted(left)}"
    if how == "SIGINT":
        assert proc.returncode == 130 and "stopped by SIGINT" in err and "--resume" in err, err
        assert "Traceback" not in err, err
    gen0 = (out / "generations" / "gen-0000.json").read_text()
    res = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in (out / "generations").iterdir()) == \
        ["gen-0000.json", "gen-0001.json", "gen-0002.json"]
    assert (out / "generations" / "gen-0000.json").read_text() == gen0
    ids = [json.loads(x)["run_id"] for x in
           (out / "evaluations" / "results.jsonl").read_text().splitlines()]
    assert len(ids) == len(set(ids))  # nothing run twice


def test_dask_cluster_gives_the_same_generation(full, tmp_path):
    """--scheduler: the individuals' matrices reach Dask workers; the same fitness results."""
    distributed = pytest.importorskip("distributed")
    from idiotypic_robot.experiments.evolution.plan import load_plan
    from idiotypic_robot.experiments.evolution.search import evolve as evolve_api

    plan = load_plan(str(full["path"]))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0") as cluster:
        outcome = evolve_api(plan, tmp_path / "dask", generations=1, progress=False,
                             scheduler=cluster.scheduler_address)
    assert outcome.generations == 1 and outcome.failed == 0
    name = "generations/gen-0000.json"
    assert json.loads((tmp_path / "dask" / name).read_text()) == \
        json.loads((full["out"] / name).read_text())
    workers = {r["worker"] for r in read_records(tmp_path / "dask" / "evaluations").values()}
    assert len(workers) == 2
