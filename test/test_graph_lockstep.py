"""A lockstep run through the node graph reproduces the headless run exactly, in both sensor
modes of sim_node (`sensor_rate` tick: sensor topics every tick; decision: only at the
arbitration and learning ticks the antigen node needs, /clock and /odom every tick).

Both runs are made here with the same arguments (no expected numbers: the calibration may
change); the graph's summary must equal `idiotypic run`'s, selections and rewards included.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from graph_helpers import finishing_run_args

from idiotypic_robot.nodes.graph import SENSOR_RATES

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]
# A full Maze World run, start to finish (graph_helpers.FINISHING_RUN; the test checks that it
# does finish).
ARGS = ["--world", str(ROOT / "worlds" / "maze.yaml"), *finishing_run_args(), "--json"]


def _json(cmd: list[str], env: dict[str, str], timeout: float) -> dict:
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0, out.stderr[-2000:]
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    assert len(lines) == 1, out.stdout[-2000:]
    return json.loads(lines[0])


@pytest.fixture(scope="module")
def headless() -> dict:
    summary = _json([*CLI, "run", *ARGS], dict(os.environ), 60)
    assert summary["finished"], "pick a run that reaches the goal: this test is about whole runs"
    return summary


@pytest.mark.timeout(180)
@pytest.mark.parametrize("sensor_rate", SENSOR_RATES)
def test_lockstep_graph_equals_headless(ros_env: dict[str, str], tmp_path: Path,
                                        headless: dict, sensor_rate: str) -> None:
    saved = tmp_path / "final.csv"
    graph = _json([*CLI, "launch", *ARGS, "--lockstep", "--real-time-factor", "0",
                   "--sensor-rate", sensor_rate, "--save-paratope", str(saved)], ros_env, 150)
    got = [s["period"] for s in graph["selections"]]
    missing = sorted(set(range(headless["periods"])) - set(got))
    assert not missing, f"graph missed periods {missing[:10]}... of {headless['periods']}"
    assert graph["periods"] == headless["periods"] > 0
    keys = ("period", "dominant", "stage1_winner", "winner", "reward", "t", "presenting")
    for g, h in zip(graph["selections"], headless["selections"], strict=True):
        assert {k: g[k] for k in keys} == {k: h[k] for k in keys}
    assert graph["t"] == headless["t"]
    assert graph["stalls"] == headless["stalls"]
    assert graph["finished"] == headless["finished"]
    # Trajectory: same length; poses equal to the 4 decimals kept (yaw goes through a
    # quaternion, so allow one unit in the last place).
    assert len(graph["trajectory"]) == len(headless["trajectory"])
    for g, h in zip(graph["trajectory"], headless["trajectory"], strict=True):
        assert g[0] == h[0] and g[4] == h[4]
        assert all(abs(a - b) <= 1.01e-4 for a, b in zip(g[1:4], h[1:4], strict=True))
    rest = {k: v for k, v in graph.items() if k != "trajectory"}
    assert rest == {k: v for k, v in headless.items() if k != "trajectory"}
    assert list(graph) == list(headless)  # same keys, same order
    assert saved.read_text().count("\n") >= 16


def test_decision_sensor_rate_needs_lockstep(ros_env: dict[str, str]) -> None:
    out = subprocess.run([*CLI, "launch", *ARGS, "--sensor-rate", "decision"], env=ros_env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "idiotypic launch: error: --sensor-rate decision: needs --lockstep"]


@pytest.mark.timeout(180)
def test_lockstep_graph_equals_headless_with_a_variable_idiotope(
        ros_env: dict[str, str]) -> None:
    """`--idiotope variable` reaches arbiter_node (-p idiotope:=variable, seed): the graph's
    summary, final idiotope included, equals the headless run's."""
    args = ["--world", str(ROOT / "worlds" / "maze.yaml"), "--system", "S3", "--paratope",
            str(ROOT / "config" / "paratope" / "P2.csv"), "--seed", "12", "--idiotope",
            "variable", "--timeout", "120", "--json"]
    headless = _json([*CLI, "run", *args], dict(os.environ), 60)
    graph = _json([*CLI, "launch", *args, "--lockstep", "--real-time-factor", "0"], ros_env, 150)
    assert headless["idiotope"] == "variable" and len(headless["final_idiotope"]) == 16
    rest = {k: v for k, v in graph.items() if k != "trajectory"}
    assert rest == {k: v for k, v in headless.items() if k != "trajectory"}
    assert list(graph) == list(headless)


@pytest.mark.timeout(120)
def test_a_run_ending_after_a_learning_point_waits_for_its_score(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    """The sim runs on after a learning tick (its state changes no command) but not past the
    run's end: ended between a learning tick and the next arbitration, its final /run/status
    is published after the arbiter's state for that learning point (DDS source times in the
    bag), and the summary, that reward included, equals the headless run's."""
    from idiotypic_interfaces.msg import ArbiterState
    from idiotypic_robot.bag.reader import BagReader
    from idiotypic_robot.params.table import default

    every, learn_at = default("arbitration_every"), default("learning_offset")
    last_tick = 2 * every + learn_at + 2  # two ticks after the third learning point
    timeout = repr(last_tick / default("control_rate"))
    args = ["--world", str(ROOT / "worlds" / "maze.yaml"), *finishing_run_args(), "--json",
            "--timeout", timeout]
    headless = _json([*CLI, "run", *args], dict(os.environ), 60)
    bag = tmp_path / "end.mcap"
    graph = _json([*CLI, "launch", *args, "--lockstep", "--real-time-factor", "0",
                   "--sensor-rate", "decision", "--record", str(bag)], ros_env, 90)
    rest = {k: v for k, v in graph.items() if k != "trajectory"}
    assert rest == {k: v for k, v in headless.items() if k != "trajectory"}
    assert rest["selections"][-1]["reward"] is not None  # the last learning point's score
    with BagReader(bag) as reader:
        learned = [raw.publish_time_ns for raw, m in reader.decoded(["/arbiter/state"])
                   if m.phase == ArbiterState.PHASE_LEARN and m.period == 2]
        final = [raw.publish_time_ns for raw, m in reader.decoded(["/run/status"])
                 if m.timed_out]
    assert len(learned) == 1 and len(final) == 1
    assert final[0] > learned[0]
