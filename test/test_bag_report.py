"""`idiotypic bag report` on a bag of run topics (written offline, no ROS graph)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from rclpy.serialization import serialize_message

from idiotypic_robot.bag import qos as qosmod
from idiotypic_robot.bag.report import extract_run
from idiotypic_robot.bag.writer import BagWriter
from idiotypic_robot.cli.main import main

# (dominant, stage1_winner, winner, reward of this period's action on its LEARN state;
# None = the run ended before the learning point)
PERIODS = [(3, 0, 0, 1.5), (5, 2, 4, -0.5), (6, 4, 4, -1.0), (5, 4, 9, 2.0), (1, 9, 9, None)]


def write_run_bag(path: Path) -> None:
    from nav_msgs.msg import Odometry
    from visualization_msgs.msg import Marker, MarkerArray

    from idiotypic_interfaces.msg import ArbiterState, RunStatus

    offer = [qosmod.default_profile()]
    with BagWriter(path, run_metadata={"world": "maze", "seed": "7"}) as w:
        w.add_topic("/arbiter/state", "idiotypic_interfaces/msg/ArbiterState", offer)
        w.add_topic("/odom", "nav_msgs/msg/Odometry", offer)
        w.add_topic("/run/status", "idiotypic_interfaces/msg/RunStatus", offer)
        w.add_topic("/world", "visualization_msgs/msg/MarkerArray", offer)
        wall = Marker(type=Marker.CUBE)
        wall.scale.x, wall.scale.y, wall.color.a = 4.0, 0.1, 1.0
        w.write("/world", serialize_message(MarkerArray(markers=[wall])), 10**9)
        for k in range(len(PERIODS) * 10):
            t = 1.0 + 0.1 * k
            ns = round(t * 1e9)
            odom = Odometry()
            odom.header.stamp.sec, odom.header.stamp.nanosec = divmod(ns, 10**9)
            odom.pose.pose.position.x = 0.05 * k
            odom.pose.pose.orientation.w = 1.0
            w.write("/odom", serialize_message(odom), ns)
            p, phase = divmod(k, 10)
            dominant, w1, winner, reward = PERIODS[p]
            if phase == 0 or (phase == 5 and reward is not None):
                state = ArbiterState(system="S3", dominant=dominant, stage1_winner=w1,
                                     winner=winner, period=p, phase=min(phase, 1),
                                     reward=reward if phase else float("nan"))
                state.header.stamp = odom.header.stamp
                state.concentrations = [1.0 + 0.1 * p + 0.01 * i for i in range(16)]
                w.write("/arbiter/state", serialize_message(state), ns)
        status = RunStatus(finished=True, time=5.4, stalls=3, room="F", doorways_passed=5)
        w.write("/run/status", serialize_message(status), round(6.5e9))


def test_extraction_pairs_rewards_with_their_learn_state(tmp_path: Path) -> None:
    bag = tmp_path / "run.mcap"
    write_run_bag(bag)
    data = extract_run(bag)
    assert [s["winner"] for s in data.selections] == [p[2] for p in PERIODS]
    # The LEARN state of period p carries the reward of p's action; the last is unscored.
    assert [s["reward"] for s in data.selections] == [1.5, -0.5, -1.0, 2.0, None]
    assert [s["t"] for s in data.selections] == [0.0, 1.0, 2.0, 3.0, 4.0]
    # Poses after each step (tick 0 is the start pose, as in the headless trajectory).
    assert len(data.trajectory) == 49 and data.trajectory[9][1] == pytest.approx(0.5)
    assert data.trajectory[9][4] == 0 and data.trajectory[10][4] == 4  # winner acting
    assert data.concentrations[2][3] == pytest.approx(1.23)
    assert data.period_s == pytest.approx(1.0)
    assert data.status is not None and data.status.finished


def test_report_writes_summary_and_plots(tmp_path: Path) -> None:
    from idiotypic_robot.headless.metrics import ScoreParams, summarise_selections

    bag = tmp_path / "run.mcap"
    write_run_bag(bag)
    out = tmp_path / "report"
    assert main(["bag", "report", str(bag), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    expected = summarise_selections(extract_run(bag).selections, t=5.4, finished=True,
                                    params=ScoreParams.from_yaml())
    for key in ("stalls", "score", "periods", "rates", "long_stall_sequences"):
        assert summary[key] == expected[key], key
    assert summary["stalls"] == 3 and summary["t"] == 5.4
    assert summary["world"] == "maze" and summary["seed"] == 7 and summary["doorways_passed"] == 5
    for name in ("trajectory.png", "timeline.png", "concentrations.png"):
        data = (out / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 5000


def test_report_without_run_topics_is_an_input_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from std_msgs.msg import String

    bag = tmp_path / "chatter.mcap"
    with BagWriter(bag) as w:
        w.add_topic("/chatter", "std_msgs/msg/String", [])
        w.write("/chatter", serialize_message(String(data="x")), 1)
    assert main(["bag", "report", str(bag), "--out", str(tmp_path / "r")]) == 2
    assert "/arbiter/state" in capsys.readouterr().err
