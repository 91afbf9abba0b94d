"""Faults: NaN/inf sensor values, dead nodes (watchdogs stop the robot), launch naming the dead."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from graph_helpers import PARATOPE, ROOT, FakeSim, close, ros_node, spin_until

from idiotypic_robot.cli.child_commands import node_command
from idiotypic_robot.cli.supervisor import ProcessGroup, ProcessSpec


def test_nan_and_inf_readings_do_not_crash_antigen_node(ros_env: dict[str, str]) -> None:
    specials = [math.nan, math.inf, -math.inf, 0.0]
    with FakeSim(ros_env) as sim:
        for k in range(4):
            ranges = [specials[(i + k) % 4] if i % 7 == 0 else 3.0 for i in range(361)]
            if k == 3:
                ranges = [math.nan] * 361  # nothing valid at all
            sim.publish_tick(1 + k // 10, (k % 10) * 100_000_000, ranges,
                             [specials[(i + k) % 4] for i in range(8)],
                             odom_x=math.nan if k == 2 else 1.0)
        got = sim.got
        assert spin_until(sim.ex, lambda: len(got) == 4, 20), f"got {len(got)} /antigens"
        assert [m.period for m in got] == [0, 0, 0, 0]
        assert [m.phase for m in got] == [0, 2, 2, 2]  # tick 0 arbitrates
        for m in got:
            assert math.isfinite(m.min_range) and math.isfinite(m.average)
            assert math.isfinite(m.rear_mean)
            assert m.presenting[3] != m.presenting[4]  # open space xor enclosed
        assert got[3].min_range == 8.0 and got[3].average == 8.0  # all NaN = maximum range
        assert sim.proc.poll() is None, "antigen_node died"
    assert "Traceback" not in sim.stderr, sim.stderr


def _graph(extra_sim: list[str]) -> list[ProcessSpec]:
    sim = ["-p", f"world:={ROOT / 'worlds' / 'maze.yaml'}", "-p", "real_time_factor:=1.0",
           "-p", "start_subscribers:=/odom:2", *extra_sim]
    return [
        ProcessSpec("sim_node", node_command("sim_node", ros_args=sim)),
        ProcessSpec("antigen_node", node_command("antigen_node",
                                                 ros_args=["-p", "use_sim_time:=true"])),
        ProcessSpec("arbiter_node", node_command("arbiter_node", ros_args=[
            "-p", "use_sim_time:=true", "-p", f"paratope_file:={PARATOPE}"])),
    ]


@pytest.mark.parametrize("victim", ["arbiter_node", "antigen_node"])
def test_killing_a_node_stops_the_robot_within_half_a_second(
    ros_env: dict[str, str], victim: str
) -> None:
    from nav_msgs.msg import Odometry

    devnull = open(os.devnull, "w")  # noqa: SIM115
    # (actuation noise stays on: a zero command gets none, so the robot does come to rest)
    group = ProcessGroup(_graph([]), env=ros_env, stdout=devnull, stderr=devnull)
    group.start()
    ctx, node, ex = ros_node("watch")
    odom: list[tuple[float, float, float]] = []

    def on_odom(m: Odometry) -> None:
        t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        odom.append((t, m.twist.twist.linear.x, m.twist.twist.angular.z))

    node.create_subscription(Odometry, "/odom", on_odom, 1000)
    try:
        moving = lambda: len(odom) > 20 and any(abs(v) > 0.05 for _, v, _ in odom[-3:])  # noqa: E731
        assert spin_until(ex, moving, 60), "the robot never moved"
        group.procs[victim].send_signal(signal.SIGKILL)
        killed_at, v0, w0 = odom[-1]  # the state the robot had reached when the node died
        assert spin_until(ex, lambda: odom[-1][0] > killed_at + 1.5, 20)
        assert group.procs["sim_node"].poll() is None
        after = [o for o in odom if o[0] >= killed_at]
        stopped = next(t for t, v, w in after if abs(v) < 1e-3 and abs(w) < 1e-3)
        # The watchdog zeroes the command (0.15 s) and a commanded stop brakes at the
        # stop deceleration (sim.yaml: 20 m/s^2): at rest within 0.5 simulated s.
        assert stopped - killed_at <= 0.5 + 1e-6, (
            f"stopped {stopped - killed_at:.2f} s after (v {v0:.2f}, w {w0:.2f})")
        print(f"{victim}: stopped {stopped - killed_at:.2f} s after the kill "
              f"(v {v0:.2f}, w {w0:.2f})")
        assert all(abs(v) < 1e-3 for t, v, _ in after if t >= stopped)
    finally:
        close(ctx, node, ex)
        group.stop()
        devnull.close()


def test_launch_reports_the_dead_node(ros_env: dict[str, str]) -> None:
    cmd = [sys.executable, "-m", "idiotypic_robot.cli.main", "launch", "--world",
           str(ROOT / "worlds" / "maze.yaml"), "--paratope", PARATOPE, "--timeout", "300"]
    proc = subprocess.Popen(cmd, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        victim = None
        end = time.monotonic() + 30
        while victim is None and time.monotonic() < end:
            time.sleep(0.5)
            for child in Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split():
                cmdline = Path(f"/proc/{child}/cmdline").read_bytes()
                if b"nodes.arbiter_node" in cmdline:
                    victim = int(child)
        assert victim is not None, "arbiter_node not started"
        time.sleep(2.0)
        os.kill(victim, signal.SIGKILL)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode != 0
    assert "arbiter_node" in err and "died" in err, err[-2000:]
