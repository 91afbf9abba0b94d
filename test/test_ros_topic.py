"""`idiotypic topic` against a small publisher: a String stream and a latched ArbiterState."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from idiotypic_robot.cli.main import main

pytestmark = pytest.mark.ros

PUBLISHER = textwrap.dedent(
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from std_msgs.msg import String
    from idiotypic_interfaces.msg import ArbiterState
    from idiotypic_robot.nodes.common import QOS_LATCHED, QOS_STREAM

    rclpy.init()
    node = rclpy.create_node("test_pub")
    chatter = node.create_publisher(String, "/chatter", QOS_STREAM)
    state = node.create_publisher(ArbiterState, "/arbiter/state", QOS_LATCHED)
    msg = ArbiterState(system="S3", dominant=5, stage1_winner=14, winner=10)
    msg.t1[14] = 1.7825
    state.publish(msg)  # once, before anyone listens: only TRANSIENT_LOCAL delivers it
    count = [0]

    def tick():
        count[0] += 1
        chatter.publish(String(data=f"hello {count[0]}"))

    node.create_timer(0.05, tick)  # 20 Hz
    print("publishing", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    """
)


@pytest.fixture
def publisher(ros_env: dict[str, str], tmp_path: Path) -> Iterator[subprocess.Popen[str]]:
    script = tmp_path / "pub.py"
    script.write_text(PUBLISHER)
    proc = subprocess.Popen([sys.executable, str(script)], env=ros_env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "publishing"
    yield proc
    proc.terminate()
    proc.wait(timeout=10)


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["topic", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def documents(text: str) -> list[object]:
    return [d for d in yaml.safe_load_all(text) if d is not None]


def test_list_with_types(publisher: object, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "list", "-t", "--spin-time", "5")
    assert code == 0
    lines = out.splitlines()
    assert "/chatter [std_msgs/msg/String]" in lines
    assert "/arbiter/state [idiotypic_interfaces/msg/ArbiterState]" in lines
    code, out, _ = run_cli(capsys, "list", "--spin-time", "5")
    assert "/chatter" in out.splitlines()


def test_echo_stream_yaml(publisher: object, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "echo", "/chatter", "--count", "3", "--timeout", "10")
    assert code == 0
    assert out.count("---\n") == 3
    docs = documents(out)
    numbers = [int(d["data"].split()[1]) for d in docs]  # type: ignore[index]
    assert numbers == sorted(numbers) and len(set(numbers)) == 3


def test_echo_latched_custom_type(publisher: object, capsys: pytest.CaptureFixture[str]) -> None:
    """The publisher published once before we subscribed: the echo only gets it by adopting
    TRANSIENT_LOCAL from the publisher's QoS."""
    code, out, _ = run_cli(capsys, "echo", "/arbiter/state", "--once", "--timeout", "10")
    assert code == 0
    (doc,) = documents(out)
    assert doc["system"] == "S3" and doc["winner"] == 10 and doc["stage1_winner"] == 14
    assert doc["t1"][14] == pytest.approx(1.7825) and len(doc["t1"]) == 16
    assert "t1: [0.0, " in out  # arrays of numbers print on one line
    code, out, _ = run_cli(capsys, "echo", "arbiter/state", "--once", "--field", "winner")
    assert code == 0 and out == "10\n---\n"
    code, out, _ = run_cli(capsys, "echo", "/arbiter/state", "--once", "--field", "header.stamp")
    assert documents(out) == [{"sec": 0, "nanosec": 0}]


def test_echo_errors(publisher: object, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(capsys, "echo", "/nothing_here", "--timeout", "0.5")
    assert code == 1 and "no publisher on /nothing_here" in err
    code, _, err = run_cli(capsys, "echo", "/arbiter/state", "--once", "--field", "bogus")
    assert code == 2 and "no field 'bogus'" in err and len(err.strip().splitlines()) == 1
    code, _, err = run_cli(capsys, "echo", "/chatter", "nosuchpkg/msg/X", "--once")
    assert code == 2 and "package 'nosuchpkg' is not installed" in err


def test_hz(publisher: object, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "hz", "/chatter", "--duration", "2.5", "--timeout", "10")
    assert code == 0
    rates = [float(line.split(":")[1]) for line in out.splitlines()
             if line.startswith("average rate:")]
    assert rates, out
    assert 15.0 < rates[-1] < 25.0  # published at 20 Hz
    assert "window:" in out


def test_info_verbose(publisher: object, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "info", "/arbiter/state", "-v", "--spin-time", "5")
    assert code == 0
    assert "Type: idiotypic_interfaces/msg/ArbiterState" in out
    assert "Publisher count: 1" in out and "Subscription count: 0" in out
    assert "Node name: test_pub" in out
    assert "Durability: TRANSIENT_LOCAL" in out and "Reliability: RELIABLE" in out
    assert "Topic type hash: RIHS01_" in out
    code, out, _ = run_cli(capsys, "info", "/chatter", "--spin-time", "5")
    assert "Durability" not in out and "Publisher count: 1" in out
    code, _, err = run_cli(capsys, "info", "/nope", "--spin-time", "0.5")
    assert code == 2 and "/nope: not in the graph" in err


def test_entry_point_subprocess(publisher: object, ros_env: dict[str, str]) -> None:
    """The installed console script works the same (fresh process, own bootstrap)."""
    exe = Path(sys.executable).with_name("idiotypic")
    out = subprocess.run([str(exe), "topic", "echo", "/chatter", "--once", "--timeout", "10"],
                         env=ros_env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert documents(out.stdout)[0]["data"].startswith("hello ")  # type: ignore[index]
