"""Helpers shared by the graph tests: an in-test rclpy node with its own context."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PARATOPE = str(ROOT / "config" / "paratope" / "P1.csv")


def ros_node(name: str) -> tuple[Any, Any, Any]:
    """(context, node, executor) for a node of the test process, own context each time."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=[])
    node = rclpy.create_node(name, context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    return ctx, node, ex


def close(ctx: Any, node: Any, ex: Any) -> None:
    ex.shutdown()
    node.destroy_node()
    ctx.try_shutdown()


def spin_until(ex: Any, cond: Callable[[], bool], timeout: float) -> bool:
    """Spin until `cond()` holds or `timeout` wall seconds pass; the final `cond()`."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and not cond():
        ex.spin_once(timeout_sec=0.02)
    return cond()


# One whole Maze World run that reaches the goal under the calibrated values, shared by every
# test that needs a whole run through the graph (lockstep = headless, recording, the Foxglove
# bridge). S1 on a seed outside every evaluation protocol; the tests check it finishes. If a
# calibration changes that, pick another S1 run that reaches the goal (S1 only: never choose
# it by looking at S2/S3).
FINISHING_RUN = {"system": "S1", "paratope": "P2", "seed": 150}  # goal at 470.3 s


def finishing_run_args() -> list[str]:
    """`--system --paratope --seed` of FINISHING_RUN."""
    r = FINISHING_RUN
    return ["--system", r["system"], "--paratope",
            str(ROOT / "config" / "paratope" / f"{r['paratope']}.csv"), "--seed", str(r["seed"])]


class FakeSim:
    """An antigen_node under test fed by a node of the test process standing in for sim_node:
    publishers of every sensor topic (the topic table's QoS) and the /antigens it answers.

    Use as a context manager; `stderr` holds the node's error output after the block."""

    def __init__(self, env: dict[str, str], ros_args: list[str] | None = None) -> None:
        import subprocess

        from idiotypic_robot.cli.child_commands import node_command

        self.proc = subprocess.Popen(node_command("antigen_node", ros_args=ros_args or []),
                                     env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True)
        self.stderr = ""
        self.got: list[Any] = []

    def __enter__(self) -> FakeSim:
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import LaserScan, Range
        from std_msgs.msg import Bool

        from idiotypic_interfaces.msg import Antigens, BlobArray
        from idiotypic_robot.nodes.common import qos_for

        self.ctx, self.node, self.ex = ros_node("fake_sim")
        topics = [("/scan", LaserScan), *((f"/sonar/rear_{i}", Range) for i in range(8)),
                  ("/blobs", BlobArray), ("/odom", Odometry), ("/stall", Bool)]
        self.pubs = {t: self.node.create_publisher(m, t, qos_for(t)) for t, m in topics}
        self.node.create_subscription(Antigens, "/antigens", self.got.append, 10)
        assert spin_until(self.ex, lambda: all(p.get_subscription_count()
                                               for p in self.pubs.values()), 30), \
            "antigen_node did not subscribe"
        assert spin_until(self.ex, lambda: self.node.count_publishers("/antigens") > 0, 10)
        return self

    def publish_tick(self, sec: int, nanosec: int, ranges: list[float],
                     sonars: list[float], odom_x: float = 0.0) -> None:
        """One tick of every sensor topic, all stamped (sec, nanosec)."""
        import math

        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import LaserScan, Range
        from std_msgs.msg import Bool

        from idiotypic_interfaces.msg import BlobArray

        scan = LaserScan(range_min=0.0, range_max=8.0, angle_min=-math.pi / 2,
                         angle_max=math.pi / 2, angle_increment=math.pi / 360, ranges=ranges)
        scan.header.stamp.sec, scan.header.stamp.nanosec = sec, nanosec
        self.pubs["/scan"].publish(scan)
        for i, value in enumerate(sonars):
            r = Range(max_range=5.0, range=value)
            r.header.stamp = scan.header.stamp
            self.pubs[f"/sonar/rear_{i}"].publish(r)
        blobs = BlobArray(image_width=80, image_height=60)
        blobs.header.stamp = scan.header.stamp
        self.pubs["/blobs"].publish(blobs)
        odom = Odometry()
        odom.header.stamp = scan.header.stamp
        odom.pose.pose.position.x = odom_x
        odom.pose.pose.orientation.w = 1.0
        self.pubs["/odom"].publish(odom)
        self.pubs["/stall"].publish(Bool(data=False))

    def __exit__(self, *exc: object) -> None:
        import signal
        import subprocess

        close(self.ctx, self.node, self.ex)
        self.proc.send_signal(signal.SIGINT)
        try:
            _, self.stderr = self.proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, self.stderr = self.proc.communicate()
