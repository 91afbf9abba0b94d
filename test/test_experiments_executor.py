"""Executor, results store and `idiotypic experiment`, against a test double of run_headless.

The double (`fake_run`, importable by spawn workers and Dask workers as
`test_experiments_executor:fake_run`) follows the runner's contract: it reads the paratope CSV
or takes `paratope_matrix`, and returns a summary whose final_paratope encodes its input, so a
Mirror run can be checked to start from its Maze run's final matrix.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from idiotypic_robot.cli.main import main as cli_main
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.executor import run_protocol
from idiotypic_robot.experiments.protocol import build_protocol, load_protocol, load_settings
from idiotypic_robot.experiments.store import ResultsStore, read_records
from idiotypic_robot.paths import world_path

HERE = Path(__file__).parent


def fake_run(config: dict) -> dict:
    """Deterministic stand-in for run_headless (contract of the lead's runner)."""
    if "paratope_matrix" in config:
        matrix = config["paratope_matrix"]
    else:
        rows = [ln for ln in Path(config["paratope"]).read_text().splitlines()
                if ln.strip() and not ln.startswith("#")]
        matrix = [[float(v) for v in ln.split(",")] for ln in rows]
    assert len(matrix) == 16 and all(len(r) == 8 for r in matrix)
    if config["system"] == "S2" and config["seed"] == 1:
        raise RuntimeError("boom (fake failure)")
    if os.environ.get("FAKE_RUN_CRASH") and config["system"] == "S3" and config["seed"] == 2:
        os._exit(3)  # the worker process dies (a segfault in a real run)
    delay = float(os.environ.get("FAKE_RUN_DELAY", "0"))
    if delay:
        time.sleep(delay)
    stalls = 10 + 3 * config["seed"] + {"S1": 5, "S2": 2, "S3": 0}[config["system"]]
    t = 200.0 + 7.0 * config["seed"] + 20.0 * ("mirror" in config["world"])
    final = [[v + 0.001 for v in row] for row in matrix]
    rate = {"reinforcement_success": 50.0, "change": 60.0, "idiotypic_difference": 20.0,
            "difference_success": None}
    return {
        "finished": True, "t": t, "stalls": stalls, "score": (config["phi"] * stalls + t) / 2,
        "phi": config["phi"], "rates": {"overall": rate, "stalls": rate},
        "stall_selections": [[1, 3]], "long_stall_sequences": [], "long_stall_summary": {},
        "selections": [{"period": i} for i in range(5)], "trajectory": [[0.0, 0.0, 0.0]] * 50,
        "final_paratope": final, "input_sum": sum(map(sum, matrix)),
    }


FAKE = fake_run  # module level: pickled by reference, so workers import this file


@pytest.fixture()
def workspace(tmp_path: Path) -> dict:
    """A protocol file with its own copies of the world files and a paratope file (the CLI
    loads them before any run; the tests' runners then ignore them)."""
    for name in ("maze", "mirror"):
        shutil.copy(world_path(f"{name}.yaml"), tmp_path / f"{name}.yaml")
    par = tmp_path / "P1.csv"
    par.write_text("# test paratope\n" + "\n".join(",".join(["0.625"] * 8) for _ in range(16)))
    doc = {
        "name": "tiny",
        "phi": 9.0,
        "defaults": {"world": str(tmp_path / "maze.yaml"), "paratopes": [str(par)],
                     "seeds": 3, "timeout": 10.0},
        "groups": [
            {"id": "S1", "system": "S1", "mirror": str(tmp_path / "mirror.yaml")},
            {"id": "S2", "system": "S2"},
            {"id": "S3", "system": "S3", "mirror": str(tmp_path / "mirror.yaml")},
        ],
        "report": ["summary", "main"],
    }
    path = tmp_path / "tiny.yaml"
    path.write_text(json.dumps(doc))  # JSON is YAML
    return {"dir": tmp_path, "protocol": str(path), "doc": doc}


def _run(ws: dict, out: Path, **kw) -> object:
    settings = load_settings()
    proto = load_protocol(ws["protocol"], settings)
    meta = {"protocol": proto.name, "protocol_hash": proto.hash, "report": proto.report,
            "phi": proto.phi}
    store = ResultsStore(out, meta, resume=kw.pop("resume", False))
    try:
        return run_protocol(proto, store, settings=settings, runner=FAKE, progress=False,
                            **{"workers": 2, **kw})
    finally:
        store.close()


def _lines(out: Path) -> list[dict]:
    return [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines()]


def test_every_run_recorded_once_failures_recorded_and_mirror_uses_maze_matrix(workspace, tmp_path):
    out = tmp_path / "res"
    outcome = _run(workspace, out)
    lines = _lines(out)
    ids = [x["run_id"] for x in lines]
    proto = load_protocol(workspace["protocol"])
    assert sorted(ids) == sorted(r.run_id for r in proto.runs)  # 15 runs, each exactly once
    assert len(ids) == 15 and outcome.ok == 14 and outcome.failed == 1
    failed = [x for x in lines if x["status"] == "failed"]
    assert failed[0]["run_id"].startswith("S2/") and "boom" in failed[0]["error"]
    by_id = {x["run_id"]: x for x in lines}
    for x in lines:
        assert "trajectory" not in (x["result"] or {}) and "selections" not in (x["result"] or {})
        parent = x["spec"]["depends_on"]
        if parent:
            assert ids.index(parent) < ids.index(x["run_id"])  # scheduled after its Maze run
            expected = sum(map(sum, by_id[parent]["result"]["final_paratope"]))
            assert x["result"]["input_sum"] == pytest.approx(expected)
            assert x["result"]["input_sum"] != pytest.approx(by_id[parent]["result"]["input_sum"])


def test_worker_death_is_pinned_on_the_run_that_causes_it(workspace, tmp_path, monkeypatch):
    monkeypatch.setenv("FAKE_RUN_CRASH", "1")
    monkeypatch.setenv("FAKE_RUN_DELAY", "0.05")
    outcome = _run(workspace, tmp_path / "res")
    lines = _lines(tmp_path / "res")
    failed = {x["run_id"]: x["error"] for x in lines if x["status"] == "failed"}
    assert len(lines) == len({x["run_id"] for x in lines}) == 15
    crashed = "S3/maze/P1/s2/k1=0.625/b=80"
    assert "worker process died" in failed[crashed] and "run alone" in failed[crashed]
    assert "which failed" in failed["S3/mirror/P1/s2/k1=0.625/b=80"]
    assert set(failed) == {crashed, "S3/mirror/P1/s2/k1=0.625/b=80",
                           "S2/maze/P1/s1/k1=0.625/b=80"}
    assert outcome.ok == 12


def test_keep_trajectories_keeps_them(workspace, tmp_path):
    _run(workspace, tmp_path / "res", keep_trajectories=True, max_runs=2)
    ok = [x for x in _lines(tmp_path / "res") if x["status"] == "ok"]
    assert ok and all("trajectory" in x["result"] for x in ok)


def test_resume_after_run_limit_repeats_nothing(workspace, tmp_path):
    out = tmp_path / "res"
    first = _run(workspace, out, max_runs=4)
    assert first.stopped_early and len(_lines(out)) == 4
    with pytest.raises(InputError, match="--resume"):
        _run(workspace, out)
    second = _run(workspace, out, resume=True)
    ids = [x["run_id"] for x in _lines(out)]
    assert len(ids) == len(set(ids)) == 15 and second.skipped == 4 and not second.stopped_early
    third = _run(workspace, out, resume=True, retry_failed=True)
    assert third.failed == 1 and third.ok == 0  # only the failed run was retried
    assert len(read_records(out)) == 15


def test_results_dir_of_other_protocol_refused_exit_2(workspace, tmp_path, capsys):
    out = tmp_path / "res"
    _run(workspace, out, max_runs=1)
    doc = dict(workspace["doc"], groups=workspace["doc"]["groups"][:1])
    other = tmp_path / "other.yaml"
    other.write_text(json.dumps(doc))
    code = cli_main(["experiment", str(other), "--out", str(out), "--resume", "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "holds results of protocol" in err[0]


def test_torn_last_line_is_dropped_and_rerun(workspace, tmp_path):
    out = tmp_path / "res"
    _run(workspace, out, max_runs=3)
    path = out / "results.jsonl"
    path.write_bytes(path.read_bytes() + b'{"run_id": "S1/ma')  # killed mid-write
    assert len(read_records(out)) == 3
    _run(workspace, out, resume=True)
    ids = [x["run_id"] for x in _lines(out)]
    assert len(ids) == len(set(ids)) == 15


def _cli_args(protocol: str, out: Path, *extra: str) -> list[str]:
    return ["experiment", protocol, "--out", str(out), "--no-progress", *extra]


def test_cli_kill_then_resume(workspace, tmp_path):
    """SIGKILL the whole experiment (parent and workers) mid-way; --resume completes it."""
    out = tmp_path / "res"
    script = (
        f"import sys; sys.path.insert(0, {str(HERE)!r})\n"
        "from idiotypic_robot.cli.main import build_parser\n"
        "from idiotypic_robot.cli import experiment\n"
        "args = build_parser().parse_args(sys.argv[1:])\n"
        "from test_experiments_executor import fake_run\n"
        "raise SystemExit(experiment.run(args, runner=fake_run))\n"
    )
    env = {**os.environ, "FAKE_RUN_DELAY": "0.3"}
    cmd = [sys.executable, "-c", script, *_cli_args(workspace["protocol"], out, "--workers", "2")]
    proc = subprocess.Popen(cmd, env=env, start_new_session=True, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    while time.time() < deadline:
        path = out / "results.jsonl"
        if path.is_file() and len(path.read_text().splitlines()) >= 4:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(read_records(out))
    assert 4 <= done < 15
    env["FAKE_RUN_DELAY"] = "0"
    cmd_resume = [*cmd, "--resume"]
    res = subprocess.run(cmd_resume, env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 1, res.stderr  # 1: one run (S2 seed 1) failed, as recorded
    ids = [x["run_id"] for x in _lines(out)]
    assert len(ids) == len(set(ids)) == 15
    assert f"{done} already recorded" in res.stderr


def test_unreachable_scheduler_exit_2_one_line(workspace, tmp_path, capsys):
    code = cli_main(_cli_args(workspace["protocol"], tmp_path / "res", "--scheduler",
                              "tcp://127.0.0.1:9"))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "cannot reach the scheduler" in err[0]


def test_dask_local_cluster_runs_the_smoke_shaped_protocol(workspace, tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH",
                                                                                 "")]))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0") as cluster:
        outcome = _run(workspace, tmp_path / "res", scheduler=cluster.scheduler_address)
    lines = _lines(tmp_path / "res")
    assert outcome.ok == 14 and outcome.failed == 1 and len({x["run_id"] for x in lines}) == 15
    workers = {x["worker"] for x in lines if x["status"] == "ok"}
    assert len(workers) == 2  # both cluster workers took runs (pids differ)


def test_protocols_in_config_expand_to_the_paper_counts():
    counts = {"main": 180, "k1-sweep": 30 + 11 * 6 + 3 * 11 * 6, "b-sweep": 11 * 5 * 6,
              "params": 60, "weak": 60, "pretrials": 30, "s1-eval": 30}
    for name, n in counts.items():
        proto = load_protocol(name)
        assert len(proto.runs) == n, name
        assert len({r.run_id for r in proto.runs}) == n
        assert load_protocol(name).hash == proto.hash  # deterministic
    main = load_protocol("main")
    mirrors = [r for r in main.runs if r.stage == "mirror"]
    assert len(mirrors) == 90 and all(r.depends_on for r in mirrors)
    assert {r.paratope for r in main.runs} == {"P1", "P2", "P3", "P4", "P5"}
    # s1-eval: main's S1 Maze runs, no more and no fewer
    def key(r):
        return (r.world, r.system, r.paratope, r.seed, r.timeout, r.k1, r.b, r.weak)
    s1 = sorted(key(r) for r in main.runs if r.system == "S1" and r.stage != "mirror")
    assert sorted(key(r) for r in load_protocol("s1-eval").runs) == s1
    weak = load_protocol("weak")
    assert all(r.weak and r.k1 == 0.8 and r.b == 80 for r in weak.runs)
    smoke = load_protocol("smoke")
    assert 3 <= len(smoke.runs) <= 12 and smoke.phi == 9.08


BAD = [
    ({"bogus": 1}, "unknown key 'bogus'"),
    ({"groups": [{"id": "x", "system": "S4"}]}, "'system' = 'S4' is not one of S1, S2, S3"),
    ({"groups": [{"id": "x", "system": "S3", "k1": 1.5}]}, "'k1' = 1.5 is out of range"),
    ({"groups": [{"id": "x", "system": "S3", "k1": [0.5, -0.1]}]}, "'k1' = -0.1 is out of"),
    ({"groups": [{"id": "x", "system": "S3", "b": 0}]}, r"'b' = 0.0 is out of range \(0.0, inf\)"),
    ({"groups": [{"id": "x", "system": "S3", "k2": 1.0}]}, r"'k2' = 1.0 is out of range \[0.0, 1"),
    ({"groups": [{"id": "x", "system": "S3", "seeds": [-1]}]}, "'seed' = -1 is out of range"),
    ({"groups": [{"id": "x", "system": "S3", "colour": 1}]}, "unknown key 'colour'"),
    ({"groups": [{"id": "x", "system": "S3", "seeds": [1, 1]}]}, "repeat a seed"),
    ({"groups": [{"id": "x", "system": "S3"}, {"id": "x", "system": "S1"}]}, "duplicate group"),
    ({"phi": -1}, "phi -1"),
    ({"report": ["figs"]}, "report 'figs' unknown"),
    ({"groups": [{"id": "x", "system": "S3", "weak": "yes"}]}, "weak 'yes'"),
    # run counts above config/limits.yaml are refused before anything is expanded
    ({"groups": [{"id": "x", "system": "S3", "seeds": 10**12}]},
     r"expands to 1000000000000 runs, above the limit"),
    ({"groups": [{"id": "x", "system": "S3", "seeds": 60_000},
                 {"id": "y", "system": "S1", "seeds": 60_000, "mirror": "mirror.yaml"}]},
     r"group 'y': expands to 120000 runs \(\+ 60000 in the groups before it\)"),
]


@pytest.mark.parametrize(("patch", "message"), BAD)
def test_bad_protocols_raise_one_line_naming_file_and_key(patch, message, tmp_path):
    doc = {"name": "bad", "phi": 9.0,
           "defaults": {"world": "maze.yaml", "paratopes": ["P1"], "seeds": 2, "timeout": 5.0},
           "groups": [{"id": "S1", "system": "S1"}], **patch}
    path = tmp_path / "bad.yaml"
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=message) as info:
        load_protocol(str(path))
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_protocol_file_above_the_size_limit_is_refused(tmp_path):
    from idiotypic_robot.core.files import limits

    path = tmp_path / "huge.yaml"
    path.write_text("name: huge\n" + "# padding\n" * (limits()["protocol_file_bytes"] // 10))
    with pytest.raises(InputError, match=r"huge\.yaml: protocol file of \d+ bytes is above"):
        load_protocol(str(path))


def test_unknown_protocol_name_and_cli_exit_2(tmp_path, capsys):
    with pytest.raises(InputError, match=r"x\.yaml: groups must be a non-empty list"):
        build_protocol({"name": "x"}, "x.yaml", load_settings())
    code = cli_main(["experiment", "no-such-protocol", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no-such-protocol" in err[0]


def test_cli_experiment_parser_registered():
    from idiotypic_robot.cli.main import build_parser

    args = build_parser().parse_args(["experiment", "smoke", "--out", "r", "--workers", "3"])
    assert isinstance(args, argparse.Namespace) and args.workers == 3 and callable(args.func)
