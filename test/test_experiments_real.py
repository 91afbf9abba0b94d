"""The real headless runner through `idiotypic experiment` (local pool and Dask) and the report.

Skipped only while the runner cannot be imported or Maze World is missing (it is being
written); from then on it runs the tiny protocol for real.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from idiotypic_robot.cli.main import main as cli_main
from idiotypic_robot.paths import config_path, world_path

pytestmark = pytest.mark.slow


@pytest.fixture()
def tiny(tmp_path: Path) -> Path:
    try:
        import idiotypic_robot.headless.runner  # noqa: F401
    except ImportError as exc:
        pytest.skip(f"headless runner not importable yet: {exc}")
    if not world_path("maze.yaml").is_file():
        pytest.skip("worlds/maze.yaml not there yet")
    mirror = world_path("mirror.yaml").is_file()
    doc = {
        "name": "tiny-real",
        "phi": 9.08,
        "defaults": {"world": "maze.yaml", "paratopes": [str(config_path("paratope", "P1.csv"))],
                     "seeds": 1, "timeout": 8.0},
        "groups": [{"id": "S1", "system": "S1", **({"mirror": "mirror.yaml"} if mirror else {})},
                   {"id": "S3", "system": "S3"}],
        "report": ["summary", "main"],
    }
    path = tmp_path / "tiny-real.yaml"
    path.write_text(json.dumps(doc))
    return path


def _check(out: Path) -> None:
    lines = [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines()]
    assert lines and all(x["status"] == "ok" for x in lines), [x.get("error") for x in lines]
    for x in lines:
        r = x["result"]
        assert "trajectory" not in r and len(r["final_paratope"]) == 16
        assert r["t"] > 0 and r["stalls"] >= 0
    assert cli_main(["report", str(out)]) == 0
    assert "Table VII" in (out / "report.md").read_text()


def test_real_runs_local_pool(tiny, tmp_path):
    out = tmp_path / "res"
    assert cli_main(["experiment", str(tiny), "--out", str(out), "--workers", "2",
                     "--no-progress"]) == 0
    _check(out)


def test_real_runs_dask_local_cluster(tiny, tmp_path):
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "res"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0") as cluster:
        code = cli_main(["experiment", str(tiny), "--out", str(out), "--scheduler",
                         cluster.scheduler_address, "--no-progress"])
    assert code == 0
    _check(out)
