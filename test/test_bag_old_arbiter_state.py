# ruff: noqa: E501 - OLD_ARBITER_STATE is the 0.1.0 interface file verbatim, long lines and all
"""Bags recorded before idiotypic_interfaces 0.2.0 (ArbiterState without the idiotope) and
bags of variable-idiotope runs: info, report, run summary, replay, explain --idiotope.

The old bag is written here with the 0.1.0 definition of ArbiterState (its text below, as
the interface file stood at 0.1.0) and messages encoded with it; nothing binary is committed.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from idiotypic_robot.bag import qos as qosmod
from idiotypic_robot.bag.compat import decoder_for, encoder_for, transcoder
from idiotypic_robot.bag.foxglove_derived import winner_strength
from idiotypic_robot.bag.msgdefs import MessageDefinition, full_definition, package_share
from idiotypic_robot.bag.report import extract_run
from idiotypic_robot.bag.writer import BagWriter
from idiotypic_robot.cli.main import main

BIN = Path(sys.executable).parent
TYPE = "idiotypic_interfaces/msg/ArbiterState"
# (dominant, stage1_winner, winner, reward of this period's action; None = not scored)
PERIODS = [(3, 0, 0, 1.5), (5, 2, 4, -0.5), (6, 4, 4, -1.0), (5, 4, 9, 2.0), (1, 9, 9, None)]
# idiotypic_interfaces 0.1.0: msg/ArbiterState.msg
OLD_ARBITER_STATE = """# The idiotypic network's state after one arbitration or learning point (eqs. 3-15 of
# Whitbrook et al. 2007). Arrays are indexed by antibody id (config/antibodies.yaml).
# phase ARBITRATE: a selection was made and `linear`/`angular` commanded (lockstep runs take
# the command from here); phase LEARN: the selection of `period` was scored (`reward`).

uint8 NUM_ANTIBODIES=16
uint8 PHASE_ARBITRATE=0    # same values as Antigens.PHASE_*
uint8 PHASE_LEARN=1

std_msgs/Header header
string system              # S1, S2 or S3
bool weak                  # weak learning scheme
float64 k1                 # network parameters in use
float64 b
float64 k2
bool[8] presenting         # antigens presenting at the arbitration point
uint8 dominant             # dominant antigen this period
uint8 stage1_winner        # w1 = argmax T1 (the antigenic winner)
uint8 winner               # the antibody selected to act
float64[16] t1             # antigen stimulation T1
float64[16] t2             # idiotypic suppression T2
float64[16] t3             # idiotypic stimulation T3
float64[16] tg             # total strength Tg = T1 - k1 T2 + T3
float64[16] concentrations # C after this period's update (all 1 for S1 and S2)
float64[16] activations    # A = C Tg (S3)
float64[128] paratope      # P after this point, row-major (16 antibodies x 8 antigens)
float64 reward             # LEARN: r_f given to this period's action; ARBITRATE: the previous one's (NaN if none)
bool penalised             # r_f < 0 (the winner's concentration was restored)
uint32 period              # arbitration period index
uint8 phase                # PHASE_ARBITRATE or PHASE_LEARN
float64 linear             # command issued this period, m/s (base_link)
float64 angular            # rad/s, counter-clockwise positive
string arbiter_id          # the publishing arbiter's identity (node name and a token per process): a lockstep sim accepts states from one arbiter only
"""


def old_definition() -> str:
    """The full (rosbag2-style) definition a 0.1.0 recorder wrote: the old root text, then
    the same dependencies (std_msgs/Header, builtin_interfaces/Time) as today."""
    current = full_definition(TYPE).text
    root = (package_share("idiotypic_interfaces") / "msg" / "ArbiterState.msg").read_text()
    assert current.startswith(root)
    return OLD_ARBITER_STATE + current[len(root):]


def _states() -> list[tuple[int, dict[str, Any]]]:
    out = []
    for p, (dominant, w1, winner, reward) in enumerate(PERIODS):
        for phase in (0, 1):
            if phase == 1 and reward is None:
                continue
            ns = round((1.0 + p + 0.5 * phase) * 1e9)
            sec, nsec = divmod(ns, 10**9)
            out.append((ns, {
                "header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": ""},
                "system": "S3", "weak": False, "k1": 0.625, "b": 80.0, "k2": 0.05,
                "presenting": [i == dominant for i in range(8)], "dominant": dominant,
                "stage1_winner": w1, "winner": winner, "concentrations": [1.0] * 16,
                "paratope": [0.5] * 128, "reward": reward if phase else float("nan"),
                "period": p, "phase": phase, "arbiter_id": "old"}))
    return out


def write_bag(path: Path, *, old: bool, idiotope: np.ndarray | None = None) -> None:
    """A run's topics; ArbiterState in the 0.1.0 layout (`old`) or today's."""
    from nav_msgs.msg import Odometry

    from idiotypic_interfaces.msg import RunStatus

    offer = [qosmod.default_profile()]
    definition = MessageDefinition(TYPE, "ros2msg", old_definition()) if old else None
    encode = encoder_for(TYPE, (definition or full_definition(TYPE)).text)
    with BagWriter(path, run_metadata={"world": "maze", "seed": "7"}) as w:
        w.add_topic("/arbiter/state", TYPE, offer, definition=definition)
        w.add_topic("/odom", "nav_msgs/msg/Odometry", offer)
        w.add_topic("/run/status", "idiotypic_interfaces/msg/RunStatus", offer)
        for k in range(len(PERIODS) * 10):
            ns = round((1.0 + 0.1 * k) * 1e9)
            odom = Odometry()
            odom.header.stamp.sec, odom.header.stamp.nanosec = divmod(ns, 10**9)
            odom.pose.pose.position.x = 0.05 * k
            odom.pose.pose.orientation.w = 1.0
            w.write("/odom", serialize_message(odom), ns)
        for ns, state in _states():
            if idiotope is not None:
                state = {**state, "idiotope_mode": "variable",
                         "idiotope": idiotope.ravel().tolist()}
            w.write("/arbiter/state", encode(state), ns)
        status = RunStatus(finished=True, time=5.4, stalls=3, room="F", doorways_passed=5)
        w.write("/run/status", serialize_message(status), round(6.5e9))


@pytest.fixture()
def old_bag(tmp_path: Path) -> Path:
    path = tmp_path / "old.mcap"
    write_bag(path, old=True)
    return path


def test_the_old_definition_differs_from_today() -> None:
    assert "idiotope" not in OLD_ARBITER_STATE
    assert "idiotope" in full_definition(TYPE).text
    assert transcoder(TYPE, "ros2msg", full_definition(TYPE).text) is None
    assert transcoder(TYPE, "ros2msg", old_definition()) is not None


def test_old_bag_info_and_report(old_bag: Path, tmp_path: Path, capsys) -> None:
    assert main(["bag", "info", str(old_bag)]) == 0
    assert f"Type: {TYPE}" in capsys.readouterr().out
    out = tmp_path / "report"
    assert main(["bag", "report", str(old_bag), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert [s["winner"] for s in summary["selections"]] == [p[2] for p in PERIODS]
    assert [s["reward"] for s in summary["selections"]] == [p[3] for p in PERIODS]
    assert summary["stalls"] == 3 and summary["t"] == 5.4 and summary["system"] == "S3"
    assert "final_idiotope" not in summary and "idiotope" not in summary
    assert summary["final_paratope"] == [[0.5] * 8] * 16


def test_old_bytes_transcode_to_todays_type(old_bag: Path) -> None:
    from idiotypic_interfaces.msg import ArbiterState

    convert = transcoder(TYPE, "ros2msg", old_definition())
    assert convert is not None
    for _ns, state in _states():
        old_bytes = encoder_for(TYPE, old_definition())(state)
        with pytest.raises(Exception):  # noqa: B017 - today's type cannot read the old layout
            deserialize_message(old_bytes, ArbiterState)
        msg = deserialize_message(convert(old_bytes), ArbiterState)
        assert (msg.winner, msg.period, msg.phase) == (state["winner"], state["period"],
                                                        state["phase"])
        assert msg.arbiter_id == "old" and list(msg.paratope) == [0.5] * 128
        assert msg.idiotope_mode == "" and not np.any(msg.idiotope)
        # the Foxglove winner channel decodes with the bag's own definition
        got = json.loads(winner_strength(old_bytes, old_definition()))
        assert got["winner"] == state["winner"]


def test_explain_refuses_an_old_bag_as_idiotope_source(old_bag: Path, capsys) -> None:
    code = main(["explain", "--paratope", "config/paratope/example.csv", "--antigens", "1,3,5",
                 "--system", "S2", "--idiotope", str(old_bag)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "carries no variable idiotope" in err[0]


def test_variable_bag_summary_and_explain_read_its_idiotope(tmp_path: Path, capsys) -> None:
    from idiotypic_robot.core.idiotope import random_idiotope

    idiotope = random_idiotope(5)
    bag = tmp_path / "variable.mcap"
    write_bag(bag, old=False, idiotope=idiotope)
    summary = extract_run(bag).run.summary("maze", 7)
    assert summary["idiotope"] == "variable"
    np.testing.assert_allclose(summary["final_idiotope"], idiotope, atol=1e-6)
    args = ["explain", "--paratope", "config/paratope/example.csv", "--antigens", "1,3,5",
            "--system", "S2", "--json"]
    assert main([*args, "--idiotope", str(bag)]) == 0
    from_bag = json.loads(capsys.readouterr().out)
    csv = tmp_path / "i.csv"
    csv.write_text("\n".join(",".join(f"{v:.17g}" for v in row) for row in idiotope) + "\n")
    assert main([*args, "--idiotope", str(csv)]) == 0
    from_csv = json.loads(capsys.readouterr().out)
    assert from_csv["winner"] == from_bag["winner"]
    assert from_csv["Tg"] == pytest.approx(from_bag["Tg"], abs=1e-9)
    js = tmp_path / "run.json"
    js.write_text(json.dumps(summary))
    assert main([*args, "--idiotope", str(js)]) == 0
    assert json.loads(capsys.readouterr().out)["winner"] == from_bag["winner"]
    assert main([*args]) == 0  # Table IV: the worked example's winner 10
    assert json.loads(capsys.readouterr().out)["winner"] == 10


@pytest.mark.ros
def test_old_bag_replays_as_todays_type(old_bag: Path, ros_env: dict[str, str]) -> None:
    """`bag play` converts the old ArbiterState bytes: a subscriber of today's type gets them."""
    from graph_helpers import close, ros_node, spin_until

    from idiotypic_interfaces.msg import ArbiterState

    received: list[Any] = []
    ctx, node, ex = ros_node("old_bag_sub")
    try:
        node.create_subscription(ArbiterState, "/arbiter/state", received.append,
                                 qosmod.to_rclpy(qosmod.default_profile()))
        play = subprocess.Popen(
            [str(BIN / "idiotypic"), "bag", "play", str(old_bag), "--rate", "10", "--topics",
             "/arbiter/state", "--delay", "1.0", "--wait-for-subscribers", "30",
             "--no-progress"], env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            text=True)
        try:
            spin_until(ex, lambda: play.poll() is not None, 60)
            spin_until(ex, lambda: len(received) >= len(_states()), 5)
        finally:
            if play.poll() is None:
                play.kill()
            _, err = play.communicate()
    finally:
        close(ctx, node, ex)
    assert play.returncode == 0, err
    assert "older definition" in err
    assert [(m.period, m.phase, m.winner) for m in received] == [
        (s["period"], s["phase"], s["winner"]) for _ns, s in _states()]
    assert all(m.idiotope_mode == "" for m in received)


def test_decoder_for_old_definition_reads_old_bytes() -> None:
    state = _states()[0][1]
    msg = decoder_for(TYPE, old_definition())(encoder_for(TYPE, old_definition())(state))
    assert msg.winner == state["winner"] and not hasattr(msg, "idiotope")
