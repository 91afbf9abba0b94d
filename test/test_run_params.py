"""`idiotypic run --params F`: the graph's params files, read as `idiotypic launch --params F`
hands them to the nodes (later files win, a node's own section over `/**`, options over files).

The graph test runs `run` and `launch` (lockstep, as fast as it goes) with one params file and
compares their whole summaries; the headless tests check that the file changes the run as it
says, and that bad files are refused with one line.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from idiotypic_robot.cli.main import main
from idiotypic_robot.params import table
from idiotypic_robot.params.overlay import run_overlay

CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]
ARGS = ["--world", "maze", "--paratope", "P2", "--seed", "3", "--json"]
# Every value differs from the project's (config/params/), so each one shows in the summary.
PARAMS = """\
/**:
  ros__parameters:
    timeout: 40.0
arbiter_node:
  ros__parameters:
    system: S2
    k1: 0.45
    b: 80.0
    learning: weak
"""


def _summary(capsys, *args: str) -> dict:
    assert main(["run", *ARGS, *args]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture
def params(tmp_path: Path) -> Path:
    path = tmp_path / "variant.yaml"
    path.write_text(PARAMS)
    return path


def test_the_params_file_changes_the_run_as_it_says(capsys, params: Path) -> None:
    assert table.default("system") != "S2" and table.default("timeout") != 40.0
    plain = _summary(capsys)
    got = _summary(capsys, "--params", str(params))
    assert (got["system"], got["k1"], got["b"], got["weak"]) == ("S2", 0.45, 80.0, True)
    assert got["t"] == pytest.approx(40.0) and plain["t"] > 40.0
    assert got["selections"] != plain["selections"][:len(got["selections"])]


def test_options_win_over_files_and_later_files_win(capsys, params: Path,
                                                    tmp_path: Path) -> None:
    later = tmp_path / "later.yaml"
    later.write_text("arbiter_node:\n  ros__parameters:\n    k1: 0.2\n")
    got = _summary(capsys, "--params", str(params), "--params", str(later), "--system", "S3",
                   "--timeout", "20")
    assert (got["system"], got["k1"], got["b"]) == ("S3", 0.2, 80.0)
    assert got["t"] == pytest.approx(20.0)


def test_simulator_and_nested_values_reach_the_run(tmp_path: Path) -> None:
    path = tmp_path / "sim.yaml"
    path.write_text("sim_node:\n  ros__parameters:\n    max_linear_speed: 0.1\n"
                    "    colors: {cyan: '#00FFFE'}\n")
    sim = run_overlay([path]).documents["params/sim.yaml"]["sim_node"]["ros__parameters"]
    assert sim["max_linear_speed"] == 0.1
    assert sim["colors"]["cyan"] == "#00FFFE"
    assert set(sim["colors"]) == set(table.default("colors"))  # the other colours kept
    assert set(sim) == set(table.SIM.names)


@pytest.mark.parametrize(("text", "expected"), [
    ("arbiter_node:\n  ros__parameters:\n    sytem: S1\n",
     "arbiter_node: unknown parameter 'sytem'"),
    ("arbiter_node:\n  ros__parameters:\n    k1: 2.0\n", "k1"),
    ("[1, 2]\n", "expected a mapping"),
])
def test_bad_params_files_are_one_line(capsys, tmp_path: Path, text: str, expected: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert main(["run", *ARGS, "--params", str(path)]) == 2
    err = capsys.readouterr().err
    assert expected in err and str(path) in err and err.count("\n") == 1


def _json(cmd: list[str], env: dict[str, str]) -> dict:
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=150)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads([ln for ln in out.stdout.splitlines() if ln.startswith("{")][-1])


@pytest.mark.timeout(180)
def test_run_and_launch_give_the_same_summary_with_the_same_params_file(
        ros_env: dict[str, str], params: Path) -> None:
    headless = _json([*CLI, "run", *ARGS, "--params", str(params)], ros_env)
    graph = _json([*CLI, "launch", *ARGS, "--params", str(params), "--lockstep",
                   "--real-time-factor", "0"], ros_env)
    assert headless["system"] == "S2" and headless["t"] == pytest.approx(40.0)
    assert len(graph["trajectory"]) == len(headless["trajectory"]) > 0
    for g, h in zip(graph["trajectory"], headless["trajectory"], strict=True):
        assert g[0] == h[0] and g[4] == h[4]  # yaw goes through a quaternion: 1 unit
        assert all(abs(a - b) <= 1.01e-4 for a, b in zip(g[1:4], h[1:4], strict=True))
    assert {k: v for k, v in graph.items() if k != "trajectory"} == \
        {k: v for k, v in headless.items() if k != "trajectory"}
