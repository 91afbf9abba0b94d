"""recorder_node on a live graph: counts and values, SIGKILL recovery, start-up errors, play."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from idiotypic_robot.bag.reader import BagReader, recover
from idiotypic_robot.cli.main import main
from idiotypic_robot.sim.params import SimParams

pytestmark = pytest.mark.ros
BIN = Path(sys.executable).parent
N = 150


@contextmanager
def ros_context(name: str) -> Iterator[tuple[Any, Any]]:
    """A private rclpy context + node + executor in this process."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def start_recorder(env: dict[str, str], out: Path, *params: str) -> subprocess.Popen[str]:
    args = [str(BIN / "recorder_node"), "--ros-args", "-p", f"output:={out}"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def wait_for(cond: Callable[[], bool], executor: Any, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        executor.spin_once(timeout_sec=0.05)


def stop(proc: subprocess.Popen[str], sig: int = signal.SIGINT, timeout: float = 20) -> str:
    proc.send_signal(sig)
    out, _ = proc.communicate(timeout=timeout)
    return out


def cdr_string(data: bytes) -> int:
    """The integer in a serialised std_msgs/String (little-endian CDR)."""
    length = int.from_bytes(data[4:8], "little")
    return int(data[8 : 8 + length - 1].decode())


def scan_msg(i: int) -> Any:
    from sensor_msgs.msg import LaserScan

    msg = LaserScan()
    msg.header.frame_id = "laser"
    msg.header.stamp.sec, msg.header.stamp.nanosec = 50 + i, 1234
    msg.angle_min, msg.angle_max = -math.pi / 2, math.pi / 2
    msg.angle_increment = math.pi / 360
    msg.range_max = 8.0
    msg.ranges = [float((i * 7 + k) % 80) / 10.0 for k in range(361)]
    return msg


def odom_msg(i: int) -> Any:
    from nav_msgs.msg import Odometry

    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = "odom", "base_link"
    msg.header.stamp.sec = 50 + i
    msg.pose.pose.position.x = 0.01 * i
    msg.pose.pose.orientation.z = math.sin(0.005 * i)
    msg.pose.pose.orientation.w = math.cos(0.005 * i)
    return msg


def test_record_read_back_info_and_play(
    ros_env: dict[str, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from nav_msgs.msg import Odometry
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import String

    bag = tmp_path / "run.mcap"
    latched_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
    with ros_context("bag_test_pub") as (node, executor):
        pubs = {
            "/chatter": node.create_publisher(String, "/chatter", 10),
            "/scan": node.create_publisher(LaserScan, "/scan", 10),
            "/odom": node.create_publisher(Odometry, "/odom", 10),
            "/latched": node.create_publisher(String, "/latched", latched_qos),
        }
        pubs["/latched"].publish(String(data="published before the recorder started"))
        rec = start_recorder(ros_env, bag)
        try:
            wait_for(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()),
                     executor, 20, "the recorder to subscribe")
            for i in range(N):
                pubs["/chatter"].publish(String(data=f"msg {i}"))
                pubs["/scan"].publish(scan_msg(i))
                pubs["/odom"].publish(odom_msg(i))
                time.sleep(0.004)
            output = stop(rec)
        finally:
            if rec.poll() is None:
                rec.kill()
                rec.wait()
    assert rec.returncode == 0, output

    # rosbags, with types built from the bag's own schemas.
    typestore = get_typestore(Stores.EMPTY)
    with open(bag, "rb") as f:
        reader = make_reader(f)
        header, summary = reader.get_header(), reader.get_summary()
    assert header.profile == "ros2"
    for schema in summary.schemas.values():
        assert schema.encoding == "ros2msg"
        typestore.register(get_types_from_msg(schema.data.decode(), schema.name))
    got: dict[str, list[Any]] = {}
    with AnyReader([bag], default_typestore=typestore) as reader:
        for conn, _stamp, raw in reader.messages():
            got.setdefault(conn.topic, []).append(typestore.deserialize_cdr(raw, conn.msgtype))
    assert [m.data for m in got["/chatter"]] == [f"msg {i}" for i in range(N)]
    assert len(got["/scan"]) == N and len(got["/odom"]) == N  # equal counts: nothing lost
    for i, m in enumerate(got["/scan"]):
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (50 + i, 1234)
        assert list(m.ranges) == pytest.approx(list(scan_msg(i).ranges), abs=1e-6)
    assert [m.data for m in got["/latched"]] == ["published before the recorder started"]
    # /tf from /odom, one per odometry message; the sensor frames on /tf_static.
    assert len(got["/tf"]) == N
    t = got["/tf"][7].transforms[0]
    assert (t.header.frame_id, t.child_frame_id, t.header.stamp.sec) == ("odom", "base_link", 57)
    assert t.transform.translation.x == pytest.approx(0.07)
    (static,) = got["/tf_static"]
    frames = {s.child_frame_id: s for s in static.transforms}
    assert set(frames) == {"laser", "camera", *(f"sonar_rear_{i}" for i in range(8))}
    s0 = frames["sonar_rear_0"].transform
    sim = SimParams.from_yaml()  # the sonar poses of the default profile (sim.yaml)
    assert (s0.translation.x, s0.translation.y) == pytest.approx((sim.sonar_x[0], sim.sonar_y[0]))
    assert 2 * math.atan2(s0.rotation.z, s0.rotation.w) == pytest.approx(-math.pi / 2)

    # mcap_ros2 decoding and channel metadata.
    with open(bag, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = [m.data for _s, _c, _r, m in reader.iter_decoded_messages(["/chatter"])]
        channels = {c.topic: c for c in reader.get_summary().channels.values()}
    assert decoded == [f"msg {i}" for i in range(N)]
    assert channels["/chatter"].metadata["topic_type_hash"].startswith("RIHS01_")
    assert "reliability: reliable" in channels["/chatter"].metadata["offered_qos_profiles"]
    assert "durability: transient_local" in channels["/latched"].metadata["offered_qos_profiles"]

    assert main(["bag", "info", str(bag)]) == 0
    info = capsys.readouterr().out
    assert "Profile:           ros2" in info
    assert f"/chatter   | Type: std_msgs/msg/String | Count: {N} |" in info

    # Play three topics (one remapped; /tf with the tf2_msgs the venv was given) into a fresh
    # subscriber: same counts and values.
    from tf2_msgs.msg import TFMessage

    received: dict[str, list[Any]] = {"/replayed": [], "/scan": [], "/tf": []}
    with ros_context("bag_test_sub") as (node, executor):
        node.create_subscription(String, "/replayed", received["/replayed"].append, 100)
        node.create_subscription(LaserScan, "/scan", received["/scan"].append, 100)
        node.create_subscription(TFMessage, "/tf", received["/tf"].append, 200)
        play = subprocess.Popen(
            [str(BIN / "idiotypic"), "bag", "play", str(bag), "--rate", "4", "--topics",
             "/chatter", "/scan", "/tf", "--remap", "/chatter:=/replayed", "--delay", "1.5",
             "--wait-for-subscribers", "30"],  # discovery takes up to ~3 s here under load
            env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            wait_for(lambda: play.poll() is not None, executor, 60, "bag play to finish")
            wait_for(lambda: all(len(m) >= N for m in received.values()),
                     executor, 15, "the last replayed messages")
        finally:
            if play.poll() is None:
                play.kill()
            _, err = play.communicate()
    assert play.returncode == 0, err
    assert [m.data for m in received["/replayed"]] == [f"msg {i}" for i in range(N)]
    assert len(received["/scan"]) == N
    for i, m in enumerate(received["/scan"]):
        assert list(m.ranges) == pytest.approx(list(scan_msg(i).ranges), abs=1e-6)
    assert [m.transforms[0].transform.translation.x for m in received["/tf"]] == \
        pytest.approx([0.01 * i for i in range(N)])
    assert "not playing" not in err and f"published {3 * N} messages on 3 topics" in err


def test_sigkill_loses_at_most_the_last_second(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    from std_msgs.msg import String

    bag = tmp_path / "killed.mcap"
    rate, kill_after = 200.0, 2.5
    with ros_context("bag_test_kill") as (node, executor):
        pub = node.create_publisher(String, "/chatter", 10)
        rec = start_recorder(ros_env, bag, "flush_period:=0.5")
        try:
            wait_for(lambda: pub.get_subscription_count() > 0, executor, 20, "the recorder")
            sent_at: list[float] = []
            start = time.monotonic()
            while time.monotonic() - start < kill_after:
                pub.publish(String(data=str(len(sent_at))))
                sent_at.append(time.monotonic())
                time.sleep(1.0 / rate)
            killed_at = time.monotonic()
            os.kill(rec.pid, signal.SIGKILL)
            rec.wait(timeout=10)
        finally:
            if rec.poll() is None:
                rec.kill()
                rec.wait()
    must_have = sum(1 for t in sent_at if t <= killed_at - 1.0)
    with BagReader(bag) as reader:
        values = [cdr_string(m.data) for m in reader.messages(["/chatter"])]
        assert reader.recovery is not None and not reader.recovery.complete
    print(f"sent {len(sent_at)}, in bag {len(values)}, required {must_have}")
    assert len(values) >= must_have > 0
    assert values == list(range(len(values)))  # a clean prefix, nothing garbled
    out = tmp_path / "fixed.mcap"
    result = recover(bag, out)
    with open(out, "rb") as f:
        stats = make_reader(f).get_summary().statistics
    assert stats.message_count == result.messages
    assert main(["bag", "recover", str(bag), "-o", str(tmp_path / "again.mcap")]) == 0


@pytest.mark.parametrize("case", ["under_a_file", "disk_full"])
def test_bad_output_is_an_error_at_start(
    case: str, ros_env: dict[str, str], tmp_path: Path
) -> None:
    blocker = tmp_path / "plain_file"
    blocker.write_text("x")
    if case == "under_a_file":
        proc = start_recorder(ros_env, blocker / "x.mcap")
        expected = "cannot create folder"
    else:
        proc = start_recorder(ros_env, tmp_path / "x.mcap", "min_free_mb:=1000000000")
        expected = "MiB free"
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 2, out
    assert expected in out and "Traceback" not in out
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.parametrize("signals", [["SIGINT"], ["SIGTERM"], ["SIGTERM", "SIGTERM"],
                                     ["SIGINT", "SIGTERM"]])
def test_sigint_and_sigterm_both_finalise_the_bag(
    signals: list[str], ros_env: dict[str, str], tmp_path: Path
) -> None:
    """A signal ends the recording with a finalised file; a second one while the recorder
    drains (messages still coming) cuts the drain short but does not kill it mid-write."""
    from std_msgs.msg import String

    bag = tmp_path / "signalled.mcap"
    with ros_context("bag_test_signals") as (node, executor):
        pub = node.create_publisher(String, "/chatter", 10)
        rec = start_recorder(ros_env, bag, "drain_time:=10.0")
        try:
            wait_for(lambda: pub.get_subscription_count() > 0, executor, 30, "the recorder")
            sent = 0
            for _ in range(50):
                pub.publish(String(data=str(sent)))
                sent += 1
                time.sleep(0.01)
            for i, name in enumerate(signals):
                rec.send_signal(getattr(signal, name))
                if i + 1 < len(signals):  # keep it draining, then signal again
                    end = time.monotonic() + 0.5
                    while time.monotonic() < end:
                        pub.publish(String(data=str(sent)))
                        sent += 1
                        time.sleep(0.01)
            out, _ = rec.communicate(timeout=60)
        finally:
            if rec.poll() is None:
                rec.kill()
                rec.communicate()
    assert rec.returncode == 0, out
    with BagReader(bag) as reader:
        values = [cdr_string(m.data) for m in reader.messages(["/chatter"])]
        assert reader.recovery is not None and reader.recovery.complete, \
            reader.recovery.describe()
    assert values[:50] == list(range(50))  # everything sent before the first signal
    assert values == list(range(len(values))) and len(values) <= sent


def test_the_shutdown_drain_knows_when_the_sims_messages_are_all_in() -> None:
    """The recorder's drain ends at once (COMPLETE_QUIET_S, not QUIET_S) only when the sim's
    final /run/status is recorded and every topic it counts has that many messages."""
    from types import SimpleNamespace

    from rclpy.serialization import serialize_message

    from idiotypic_interfaces.msg import RunStatus
    from idiotypic_robot.nodes.recorder_node import RecorderNode

    def complete(status: RunStatus | None, received: dict[str, int]) -> bool:
        last = {} if status is None else {"/run/status": serialize_message(status)}
        node = SimpleNamespace(recorder=SimpleNamespace(last=last, received=received))
        return RecorderNode.run_complete(node)  # type: ignore[arg-type]

    final = RunStatus(finished=True, published_topics=["/odom", "/run/status"],
                      published_counts=[50, 3])
    assert complete(final, {"/odom": 50, "/run/status": 3, "/cmd_vel": 9})
    assert not complete(final, {"/odom": 49, "/run/status": 3})  # one /odom still on its way
    assert not complete(None, {"/odom": 50})  # no status yet
    running = RunStatus(published_topics=["/odom"], published_counts=[1])
    assert not complete(running, {"/odom": 50})  # not the final status
