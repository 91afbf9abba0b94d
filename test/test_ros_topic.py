"""`idiotypic topic` against a small publisher: a String stream and a latched ArbiterState."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from conftest import DomainLease, _start_slot, stop_graph_daemon
from graph_helpers import PARATOPE
from process_helpers import terminate

from idiotypic_robot.cli.main import main
from idiotypic_robot.discovery import default_discovery_range
from idiotypic_robot.nodes.common import TOPICS
from idiotypic_robot.params import table
from idiotypic_robot.paths import world_path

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
    code, out, err = run_cli(capsys, "list", "-t")
    assert code == 0 and not err
    assert out.splitlines() == ["/arbiter/state [idiotypic_interfaces/msg/ArbiterState]",
                                "/chatter [std_msgs/msg/String]",
                                "/parameter_events [rcl_interfaces/msg/ParameterEvent]",
                                "/rosout [rcl_interfaces/msg/Log]"]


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
    # Given the settle time to show a publisher and none came: says so, then waits on.
    settle = table.TOPIC_TOOLS.load()["settle_time"]
    code, out, err = run_cli(capsys, "echo", "/nothing_here", "std_msgs/msg/String",
                             "--timeout", str(settle + 0.5))
    assert code == 1 and not out
    assert err.splitlines() == [
        "idiotypic topic echo: topic /nothing_here does not appear to be published yet; "
        "waiting for a publisher",
        f"idiotypic topic echo: no publisher on /nothing_here within {settle + 0.5} s"]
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
    code, out, _ = run_cli(capsys, "info", "/arbiter/state", "-v")
    assert code == 0
    assert "Type: idiotypic_interfaces/msg/ArbiterState" in out
    assert "Publisher count: 1" in out and "Subscription count: 0" in out
    assert "Node name: test_pub" in out
    assert "Durability: TRANSIENT_LOCAL" in out and "Reliability: RELIABLE" in out
    assert "Topic type hash: RIHS01_" in out
    # A fresh discovery (the daemon the first call started may already answer, settled).
    code, _, err = run_cli(capsys, "info", "/nope", "--spin-time", "0.5", "--no-daemon")
    assert code == 2 and "/nope: not in the graph" in err
    assert "discovery had not settled within --spin-time 0.5 s" in err


def test_entry_point_subprocess(publisher: object, ros_env: dict[str, str]) -> None:
    """The installed console script works the same (fresh process, own bootstrap)."""
    exe = Path(sys.executable).with_name("idiotypic")
    out = subprocess.run([str(exe), "topic", "echo", "/chatter", "--once", "--timeout", "10"],
                         env=ros_env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert documents(out.stdout)[0]["data"].startswith("hello ")  # type: ignore[index]


# ---- a running graph: the answers are the same on every call --------------------------------

LIVE_CALLS = 20


@pytest.fixture(scope="module")
def live_graph() -> Iterator[dict[str, str]]:
    """A real-time `idiotypic launch` (sim, antigen, arbiter, the launcher's monitor) on a
    private domain, running once the sim has published its first /run/status."""
    lease = DomainLease(_start_slot())
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), PYTHONUNBUFFERED="1")
    default_discovery_range(env)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    launch = subprocess.Popen(
        [str(Path(sys.executable).with_name("idiotypic")), "launch", "--world",
         str(world_path("maze.yaml")), "--paratope", PARATOPE, "--real-time-factor", "1",
         "--timeout", "600"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        text=True)
    try:
        started = idiotypic(env, "topic", "echo", "/run/status", "--once", "--timeout", "120")
        if started.returncode != 0:
            launch.terminate()
            pytest.fail(f"the graph did not start: {started.stderr}\n"
                        f"{launch.communicate(timeout=30)[1][-3000:]}")
        yield env
    finally:
        terminate(launch, 20)
        stop_graph_daemon(env)
        lease.close()


def idiotypic(env: dict[str, str], *argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(Path(sys.executable).with_name("idiotypic")), *argv], env=env,
                          capture_output=True, text=True, timeout=120)


def test_a_running_graph_gives_one_answer(live_graph: dict[str, str],
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """LIVE_CALLS `list -t` and `info /scan` calls at once while the graph runs, each with
    its own node and DDS participant (threads of this process, and two `idiotypic`
    processes): every answer the same and right (the topics of nodes.common.TOPICS, the
    launcher's ready signal and the ROS ones; /scan has the sim as its publisher and the
    antigen node as its subscriber)."""
    import threading

    from idiotypic_robot.cli import topic

    monkeypatch.setenv("ROS_DOMAIN_ID", live_graph["ROS_DOMAIN_ID"])
    # The calls' own DDS participants (LIVE_CALLS + 2 joining at once) keep the graph changing
    # for a while, so each call may wait three times the default --spin-time to see it settle.
    spin = 3 * table.TOPIC_TOOLS.load()["spin_time"]
    list_args = argparse.Namespace(spin_time=spin, show_types=True, include_hidden=False)
    info_args = argparse.Namespace(spin_time=spin, topic="/scan", verbose=False)
    exe = str(Path(sys.executable).with_name("idiotypic"))
    procs = [subprocess.Popen([exe, "topic", *argv], env=live_graph, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
             for argv in (["list", "-t", "--spin-time", f"{spin:g}"],
                          ["info", "/scan", "--spin-time", f"{spin:g}"])]
    answers: dict[int, list[str]] = {}

    def call(i: int) -> None:
        answers[i] = (topic.info_lines(info_args) if i % 4 == 0
                      else topic.list_lines(list_args))

    threads = [threading.Thread(target=call, args=(i,)) for i in range(LIVE_CALLS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    outputs = [p.communicate(timeout=120) for p in procs]
    expected_list = sorted([f"{t.name} [{t.type_name}]" for t in TOPICS.values()] + [
        "/launch/ready [std_msgs/msg/Bool]",
        "/parameter_events [rcl_interfaces/msg/ParameterEvent]",
        "/rosout [rcl_interfaces/msg/Log]"])
    expected_info = ["Type: sensor_msgs/msg/LaserScan", "Publisher count: 1",
                     "Subscription count: 1"]
    assert sorted(answers) == list(range(LIVE_CALLS))
    for i, lines in answers.items():
        assert lines == (expected_info if i % 4 == 0 else expected_list), i
    for p, (out, err) in zip(procs, outputs, strict=True):
        assert p.returncode == 0 and not err, err
        assert out.splitlines() in (expected_list, expected_info)
