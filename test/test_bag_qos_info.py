"""`bag info` shows each topic's recorded durability (issue 27 friction 10b).

The bag is written by the recorder's tap (bag/tap.py, what recorder_node and `launch --record`
use) from publishers in another process, as a graph's are: DDS discovery gives their
reliability and durability but no history or depth (rmw: `unknown`, 0; rosbag2 records the
same). `bag info` printed `reliable, volatile, unknown`, which read as an unknown durability.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from idiotypic_robot.bag import qos as qosmod
from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.cli.main import main

pytestmark = pytest.mark.ros

PUBLISHER = textwrap.dedent(
    """
    import time
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import String
    rclpy.init()
    node = rclpy.create_node("qos_publisher")
    plain = node.create_publisher(String, "/plain", 10)
    latched = node.create_publisher(
        String, "/latched", QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    latched.publish(String(data="latched"))
    for i in range(600):
        plain.publish(String(data=str(i)))
        time.sleep(0.05)
    """
)


def test_bag_info_shows_the_durability_each_publisher_offered(
    ros_env: dict[str, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from idiotypic_robot.bag.tap import Recorder, RecorderOptions
    from idiotypic_robot.bag.writer import BagWriter

    bag = tmp_path / "qos.mcap"
    publisher = subprocess.Popen([sys.executable, "-c", PUBLISHER], env=ros_env)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("qos_recorder", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    recorder = Recorder(node, BagWriter(bag), RecorderOptions(
        all_topics=False, topics=["/plain", "/latched"], tf_from_odom=False))
    try:
        deadline = time.monotonic() + 60
        while (recorder.received.get("/plain", 0) < 3 or not recorder.received.get("/latched")):
            assert time.monotonic() < deadline, f"recorded only {recorder.received}"
            assert publisher.poll() is None, "the publisher ended"
            recorder.discover()
            executor.spin_once(timeout_sec=0.05)
        recorder.close()
    finally:
        publisher.kill()
        publisher.wait()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    with BagReader(bag) as reader:  # what the recorder wrote: rosbag2's offered profiles
        topics = reader.info().topics
    offers = {name: t.qos_profiles for name, t in topics.items()}
    assert [(p["history"], p["durability"]) for p in offers["/plain"]] == [("unknown", "volatile")]
    assert [p["durability"] for p in offers["/latched"]] == ["transient_local"]

    assert main(["bag", "info", str(bag)]) == 0
    lines = {line.split("|")[0].split("Topic:")[1].strip(): line
             for line in capsys.readouterr().out.splitlines() if "Topic: /" in line}
    assert lines["/plain"].endswith("| QoS: reliable, durability volatile"), lines["/plain"]
    assert lines["/latched"].endswith("| QoS: reliable, durability transient_local")


def test_short_and_offered_forms() -> None:
    known = qosmod.default_profile(100)
    assert qosmod.short(known) == "reliable, durability volatile, keep_last(100)"
    discovered = {**qosmod.default_profile(), "history": "unknown", "depth": 0}
    assert qosmod.short(discovered) == "reliable, durability volatile"
    latched = {**discovered, "durability": "transient_local"}
    assert qosmod.offered([]) == "none recorded"
    assert qosmod.offered([latched, latched]) == ("reliable, durability transient_local "
                                                  "(+1 more publishers)")
    assert qosmod.offered([latched, discovered]) == (
        "reliable, durability transient_local (+1 more publishers, durability differing)")
