"""Bad parameters stop a node at start with exit status 2 and one line naming the parameter."""

from __future__ import annotations

import math
import signal
import subprocess
import sys

import pytest
from graph_helpers import close, ros_node, spin_until

from idiotypic_robot.cli.supervisor import node_command

CASES = [
    ("sim_node", ["-p", "real_time_factor:=-1.0"], "real_time_factor"),
    ("sim_node", ["-p", "lockstep:=maybe"], "lockstep"),
    ("sim_node", ["-p", "world:=/no/such/world.yaml"], "world"),
    ("sim_node", ["-p", "laser_beams:=2.5"], "laser_beams"),
    ("sim_node", ["-p", "sensor_rate:=sometimes"], "sensor_rate"),
    ("sim_node", ["-p", "sensor_rate:=decision"], "sensor_rate"),  # needs lockstep:=true
    ("antigen_node", ["-p", "object_distance:=-0.5"], "object_distance"),
    ("antigen_node", ["-p", "learning_offset:=12"], "learning_offset"),
    ("antigen_node", ["-p", "rear_sonars:=[3, 3]"], "rear_sonars"),
    ("antigen_node", ["-p", "rear_sonars:=[2, 8]"], "rear_sonars"),
    ("sim_node", ["-p", "contact_model:=bullet"], "contact_model"),
    ("arbiter_node", ["-p", "slow_penalty_fraction:=1.0"], "slow_penalty_fraction"),
    ("arbiter_node", ["-p", "system:=S9"], "system"),
    ("arbiter_node", ["-p", "k1:=high"], "k1"),
    ("arbiter_node", ["-p", "paratope_file:=/no/such.csv"], "/no/such.csv"),
    ("arbiter_node", ["-p", "no_such_parameter:=1"], "no_such_parameter"),
    ("arbiter_node", ["-p", "idiotope:=sometimes"], "idiotope"),
    ("arbiter_node", ["-p", "system:=S1", "-p", "idiotope:=variable"], "S1 has no network"),
    ("arbiter_node", ["-p", "idiotope_decay:=1.0"], "idiotope_decay"),
]


@pytest.mark.parametrize(("node", "args", "named"), CASES)
def test_bad_parameter_exits_2_naming_it(
    ros_env: dict[str, str], node: str, args: list[str], named: str
) -> None:
    cmd = [sys.executable, "-m", f"idiotypic_robot.nodes.{node}", "--ros-args", *args]
    out = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, out.stderr
    assert named in lines[0] and "Traceback" not in out.stderr


def test_launch_bad_input_exits_2(ros_env: dict[str, str]) -> None:
    cmd = [sys.executable, "-m", "idiotypic_robot.cli.main", "launch", "--world",
           "/no/such/world.yaml", "--paratope", "config/paratope/P1.csv"]
    out = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "world.yaml" in lines[0], out.stderr


def test_launch_refuses_a_variable_idiotope_with_s1(ros_env: dict[str, str]) -> None:
    cmd = [sys.executable, "-m", "idiotypic_robot.cli.main", "launch", "--world",
           "worlds/maze.yaml", "--paratope", "config/paratope/P1.csv", "--system", "S1",
           "--idiotope", "variable"]
    out = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert out.returncode == 2 and len(lines) == 1 and "S1 has no network" in lines[0], out.stderr


def test_rear_sonars_parameter_selects_the_blocked_behind_mean(ros_env: dict[str, str]) -> None:
    """antigen_node's rear_sonars (a ROS int[] over the antigens.yaml default) is the one the
    'blocked behind' mean is taken over."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan, Range
    from std_msgs.msg import Bool

    from idiotypic_interfaces.msg import Antigens, BlobArray
    from idiotypic_robot.nodes.common import qos_for

    proc = subprocess.Popen(node_command("antigen_node", ros_args=["-p", "rear_sonars:=[3, 4]"]),
                            env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    ctx, node, ex = ros_node("fake_sim")
    try:
        pubs = {t: node.create_publisher(m, t, qos_for(t)) for t, m in [
            ("/scan", LaserScan), *((f"/sonar/rear_{i}", Range) for i in range(8)),
            ("/blobs", BlobArray), ("/odom", Odometry), ("/stall", Bool)]}
        got: list = []
        node.create_subscription(Antigens, "/antigens", got.append, 10)
        assert spin_until(ex, lambda: all(p.get_subscription_count() for p in pubs.values()),
                          30), "antigen_node did not subscribe"
        assert spin_until(ex, lambda: node.count_publishers("/antigens") > 0, 10)
        scan = LaserScan(range_min=0.0, range_max=8.0, angle_min=-math.pi / 2,
                         angle_max=math.pi / 2, angle_increment=math.pi / 360,
                         ranges=[3.0] * 361)
        scan.header.stamp.sec = 1
        pubs["/scan"].publish(scan)
        for i in range(8):
            r = Range(max_range=5.0, range=0.1 if i in (3, 4) else 4.0)
            r.header.stamp = scan.header.stamp
            pubs[f"/sonar/rear_{i}"].publish(r)
        blobs = BlobArray(image_width=80, image_height=60)
        blobs.header.stamp = scan.header.stamp
        pubs["/blobs"].publish(blobs)
        odom = Odometry()
        odom.header.stamp = scan.header.stamp
        odom.pose.pose.orientation.w = 1.0
        pubs["/odom"].publish(odom)
        pubs["/stall"].publish(Bool(data=False))
        assert spin_until(ex, lambda: len(got) == 1, 20), "no /antigens"
        assert got[0].rear_mean == pytest.approx(0.1, abs=1e-6)  # sonars 3 and 4 only
        assert got[0].presenting[6] and got[0].dominant == 6
    finally:
        close(ctx, node, ex)
        proc.send_signal(signal.SIGINT)
        try:
            proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
