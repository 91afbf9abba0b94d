"""The running graph offers every documented topic with its type and QoS; /clock is never 0;
antigen_node and arbiter_node run on simulated time."""

from __future__ import annotations

import contextlib
import math
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from graph_helpers import PARATOPE, ROOT, ros_node, spin_until

from idiotypic_robot.cli.child_commands import node_command
from idiotypic_robot.cli.supervisor import ProcessGroup, ProcessSpec
from idiotypic_robot.nodes.common import TOPICS


def test_topics_types_qos_and_clock(ros_env: dict[str, str], tmp_path: Path) -> None:
    from rosgraph_msgs.msg import Clock

    sim = ["-p", f"world:={ROOT / 'worlds' / 'maze.yaml'}", "-p", "real_time_factor:=5.0",
           "-p", "lockstep:=true", "-p", "timeout:=60.0", "-p", "start_subscribers:=/clock:3"]
    specs = [
        ProcessSpec("sim_node", node_command("sim_node", ros_args=sim)),
        ProcessSpec("antigen_node", node_command("antigen_node",
                                                 ros_args=["-p", "use_sim_time:=true"])),
        ProcessSpec("arbiter_node", node_command("arbiter_node", ros_args=[
            "-p", "use_sim_time:=true", "-p", f"paratope_file:={PARATOPE}"])),
    ]
    # Subscribed before the nodes start: the sim's gate then cannot open before this
    # subscriber exists, whichever three /clock readers it counts first.
    ctx, node, ex = ros_node("inspect")
    clocks: list[int] = []
    node.create_subscription(Clock, "/clock", lambda m: clocks.append(
        m.clock.sec * 10**9 + m.clock.nanosec), 1000)
    log_path = tmp_path / "nodes.log"
    log = log_path.open("w")
    group = ProcessGroup(specs, env=ros_env, stdout=log, stderr=log)
    group.start()
    try:
        want = set(TOPICS)
        have = lambda: {n for n, _ in node.get_topic_names_and_types()}  # noqa: E731
        unpublished = lambda: sorted(t for t in want if not node.count_publishers(t))  # noqa: E731
        ok = spin_until(ex, lambda: want <= have() and not unpublished() and len(clocks) > 20, 60)
        log.flush()  # the group's reader threads write through this file object
        assert ok, (f"missing {sorted(want - have())}, no publisher {unpublished()}, "
                    f"{len(clocks)} /clock received; nodes' log:\n{log_path.read_text()[-3000:]}")
        types = dict(node.get_topic_names_and_types())
        for name, spec in TOPICS.items():
            assert types[name] == [spec.type_name], name
            pubs = node.get_publishers_info_by_topic(name)
            assert pubs, name
            for info in pubs:
                q = info.qos_profile
                assert (q.reliability, q.durability) == (spec.qos.reliability,
                                                         spec.qos.durability), name
        assert min(clocks) > 0 and clocks == sorted(clocks)
        assert clocks[0] == 10**9  # clock_offset: simulated time 0 is published as 1 s
    finally:
        ex.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
        group.stop()
        log.close()


@contextlib.contextmanager
def arbiter_under_test(env: dict[str, str], ros_args: list[str], name: str) -> Iterator[Any]:
    """An arbiter_node process (`ros_args` besides the paratope) and a node of this test that
    reads its /cmd_vel and publishes /antigens: (node, executor, commands, antigens writer)."""
    from geometry_msgs.msg import Twist

    from idiotypic_interfaces.msg import Antigens

    specs = [ProcessSpec("arbiter_node", node_command("arbiter_node", ros_args=[
        *ros_args, "-p", f"paratope_file:={PARATOPE}"]))]
    devnull = open(os.devnull, "w")  # noqa: SIM115
    group = ProcessGroup(specs, env=env, stdout=devnull, stderr=devnull)
    group.start()
    ctx, node, ex = ros_node(name)
    cmds: list[Twist] = []
    node.create_subscription(Twist, "/cmd_vel", cmds.append, 100)
    antigens = node.create_publisher(Antigens, "/antigens", 10)
    try:
        yield node, ex, cmds, antigens
    finally:
        ex.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
        group.stop()
        devnull.close()


def presenting_antigens() -> Any:
    """An arbitration point's /antigens (antigen 3 presenting, stamped 10 s)."""
    from idiotypic_interfaces.msg import Antigens

    msg = Antigens(dominant=3, min_range=5.0, min_sector=3, max_sector=4, average=5.0,
                   rear_mean=5.0, image_width=80, image_height=60, period=0,
                   phase=Antigens.PHASE_ARBITRATE)
    msg.presenting = [False, False, False, True, False, False, False, False]
    msg.header.stamp.sec = 10
    return msg


def test_arbiter_honours_sim_time(ros_env: dict[str, str]) -> None:
    """The stale-/antigens stop runs on /clock time: wall time alone never triggers it."""
    from rosgraph_msgs.msg import Clock

    with arbiter_under_test(ros_env, ["-p", "use_sim_time:=true"], "fake_graph") as (
            node, ex, cmds, antigens):
        clock = node.create_publisher(Clock, "/clock", 10)

        def set_clock(seconds: float) -> None:
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = int(seconds), round((seconds % 1) * 1e9)
            clock.publish(msg)

        assert spin_until(ex, lambda: antigens.get_subscription_count() > 0
                           and clock.get_subscription_count() > 0, 30)
        msg = presenting_antigens()
        # Sent again until answered: the first /clock (best effort) or /antigens can be lost
        # while the arbiter's readers are still matching this node's writers (seen in-suite).
        deadline = time.monotonic() + 10
        while not cmds and time.monotonic() < deadline:
            set_clock(10.0)
            ex.spin_once(timeout_sec=0.05)
            antigens.publish(msg)
            spin_until(ex, lambda: len(cmds) >= 1, 0.5)
        assert cmds, "no /cmd_vel for /antigens"
        assert math.hypot(cmds[0].linear.x, cmds[0].angular.z) > 0  # antibody acting
        spin_until(ex, lambda: False, 0.3)  # answers to a repeated /antigens, if any
        answered = len(cmds)
        for t in (10.5, 11.0, 11.5, 11.9):  # < 2 periods of sim time: no stop
            set_clock(t)
            spin_until(ex, lambda: False, 0.3)
        assert len(cmds) == answered, "stopped on wall time"
        for t in (12.5, 13.0, 13.0, 13.0):
            set_clock(t)
            if spin_until(ex, lambda: len(cmds) > answered, 0.3):
                break
        assert len(cmds) > answered and cmds[-1].linear.x == 0.0 and cmds[-1].angular.z == 0.0


def test_an_arbiter_with_stale_periods_0_never_stops_the_robot(ros_env: dict[str, str]) -> None:
    """stale_periods 0 (a lockstep launch's arbiter, without use_sim_time): no stale stop, so
    no clock is read; with the stop on, this wall-clock arbiter stops within a timer period."""
    from idiotypic_robot.params.table import STALE_OFF

    with arbiter_under_test(ros_env, ["-p", f"stale_periods:={STALE_OFF}"],
                            "fake_lockstep_graph") as (_node, ex, cmds, antigens):
        assert spin_until(ex, lambda: antigens.get_subscription_count() > 0, 30)
        msg = presenting_antigens()
        deadline = time.monotonic() + 10
        while not cmds and time.monotonic() < deadline:  # until matched both ways
            antigens.publish(msg)
            spin_until(ex, lambda: len(cmds) >= 1, 0.5)
        assert cmds and math.hypot(cmds[0].linear.x, cmds[0].angular.z) > 0
        spin_until(ex, lambda: False, 1.5)  # 3 timer periods of a stop that is on
        assert all(math.hypot(c.linear.x, c.angular.z) > 0 for c in cmds), "stopped"


@pytest.mark.parametrize(("settle", "lo", "hi"), [(3.0, 2.0, 10.0), (0.0, 0.0, 1.5)])
def test_tick_0_waits_for_the_start_settle(ros_env: dict[str, str], settle: float, lo: float,
                                           hi: float) -> None:
    """The first /clock comes `start_settle` wall s after the sim's start conditions hold (here:
    this node reading every sensor stream), give or take discovery's asymmetry."""
    from idiotypic_robot.bag.msgdefs import resolve_message_type

    ctx, node, ex = ros_node("settle_probe")
    first: list[float] = []
    subs = [node.create_subscription(
        resolve_message_type(spec.type_name), name,
        (lambda _m: first.append(time.monotonic())) if name == "/clock" else (lambda _m: None),
        spec.qos) for name, spec in TOPICS.items() if spec.publisher == "sim_node"]
    sim = ["-p", f"world:={ROOT / 'worlds' / 'maze.yaml'}", "-p", "timeout:=5.0",
           "-p", f"start_settle:={settle}"]
    devnull = open(os.devnull, "w")  # noqa: SIM115
    group = ProcessGroup([ProcessSpec("sim_node", node_command("sim_node", ros_args=sim))],
                         env=ros_env, stdout=devnull, stderr=devnull)
    group.start()
    try:
        assert spin_until(ex, lambda: all(s.get_publisher_count() > 0 for s in subs), 30)
        matched = time.monotonic()
        assert spin_until(ex, lambda: bool(first), 30)
        print(f"first /clock {first[0] - matched:.2f} s after this node saw the sim's writers")
        assert lo <= first[0] - matched <= hi, first[0] - matched
    finally:
        ex.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
        group.stop()
        devnull.close()
