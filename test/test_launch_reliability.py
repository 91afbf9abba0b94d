"""`idiotypic launch` under interference and faults: a second graph on the same domain, a stray
publisher, `--domain-id auto`, a silent arbiter in lockstep, a recorder stopped or paused
mid-run (a paused one holds a lockstep sim, pace_topics, until sync_timeout).

Every run here is short (tens of simulated seconds) and each test waits on conditions (a node
appearing, a log line) with generous limits: the machine is shared.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from graph_helpers import FINISHING_RUN, ROOT, close, finishing_run_args, ros_node, spin_until

from idiotypic_robot.bag.reader import BagReader

pytestmark = pytest.mark.ros
CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]
RUN = ["--world", str(ROOT / "worlds" / "maze.yaml"), *finishing_run_args(), "--json"]


def headless_run(timeout: float) -> dict:
    """`idiotypic run` of RUN, stopped at `timeout` simulated s."""
    from idiotypic_robot.headless.runner import run_headless

    return run_headless({"world": RUN[1], "system": FINISHING_RUN["system"],
                         "paratope": RUN[RUN.index("--paratope") + 1],
                         "seed": FINISHING_RUN["seed"], "timeout": timeout})


class Launch:
    """`idiotypic launch` in a child process, its stderr collected line by line."""

    def __init__(self, args: list[str], env: dict[str, str]) -> None:
        self.proc = subprocess.Popen([*CLI, "launch", *args], env=env, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        self.lines: list[str] = []  # stderr
        self.out: list[str] = []  # stdout
        self._readers = [threading.Thread(target=self._read, args=(pipe, into), daemon=True)
                         for pipe, into in ((self.proc.stderr, self.lines),
                                            (self.proc.stdout, self.out))]
        for reader in self._readers:
            reader.start()

    @staticmethod
    def _read(pipe: object, into: list[str]) -> None:
        for line in pipe:  # type: ignore[attr-defined]
            into.append(line.rstrip("\n"))

    def wait_line(self, text: str, timeout: float) -> str:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            found = next((ln for ln in self.lines if text in ln), None)
            if found is not None:
                return found
            if self.proc.poll() is not None and not self._readers[0].is_alive():
                break
            time.sleep(0.05)
        raise AssertionError(f"no line with {text!r}; last lines: {self.lines[-15:]}")

    def finish(self, timeout: float) -> tuple[int, str, str]:
        """Wait for the launch to end (killed after `timeout`): status, stdout, stderr."""
        try:
            self.proc.wait(timeout=timeout)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
        for reader in self._readers:
            reader.join(timeout=10)
        return self.proc.returncode, "\n".join(self.out), "\n".join(self.lines)

    def child(self, module: str, timeout: float = 60) -> int:
        """pid of the launch's child running idiotypic_robot.nodes.<module>."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            path = Path(f"/proc/{self.proc.pid}/task/{self.proc.pid}/children")
            for pid in path.read_text().split() if path.exists() else []:
                try:
                    if f"nodes.{module}".encode() in Path(f"/proc/{pid}/cmdline").read_bytes():
                        return int(pid)
                except OSError:
                    continue
            time.sleep(0.1)
        raise AssertionError(f"{module} was not started")


def _summary(out: str) -> dict:
    return json.loads(next(ln for ln in out.splitlines() if ln.startswith("{")))


@contextlib.contextmanager
def _watched_clock(name: str) -> Iterator[tuple[Any, list[float]]]:
    """A node of the test reading the graph's /clock: its executor and [latest ROS time, s]."""
    from rosgraph_msgs.msg import Clock

    ctx, node, ex = ros_node(name)
    latest = [0.0]

    def on_clock(m: Clock) -> None:
        latest[0] = m.clock.sec + m.clock.nanosec * 1e-9

    node.create_subscription(Clock, "/clock", on_clock, 10)
    try:
        yield ex, latest
    finally:
        close(ctx, node, ex)


def _wait_for_sim_time(launch: Launch, seconds: float, timeout: float) -> None:
    """Until the graph's /clock has passed `seconds` of simulated time (the run is going)."""
    with _watched_clock("clock_watch") as (ex, latest):
        going = spin_until(ex, lambda: latest[0] > 1.0 + seconds or launch.proc.poll()
                           is not None, timeout) and launch.proc.poll() is None
        assert going, f"the run never went: {launch.lines[-20:]}"


@pytest.mark.timeout(240)
def test_a_second_launch_on_the_same_domain_is_refused_and_the_first_is_undisturbed(
    ros_env: dict[str, str]
) -> None:
    from nav_msgs.msg import Odometry

    ctx, node, ex = ros_node("welcome_listener")  # a subscriber: welcome, never a conflict
    node.create_subscription(Odometry, "/odom", lambda _m: None, 10)
    first = Launch([*RUN, "--lockstep", "--real-time-factor", "2", "--timeout", "25"], ros_env)
    try:
        assert spin_until(ex, lambda: node.count_publishers("/odom") > 0, 90), "no graph"
        second = subprocess.run([*CLI, "launch", *RUN, "--lockstep", "--timeout", "25"],
                                env=ros_env, capture_output=True, text=True, timeout=120)
        assert first.proc.poll() is None, "the first run should still be going"
    finally:
        close(ctx, node, ex)
    err = second.stderr.strip()
    assert second.returncode == 2 and err.count("\n") == 0, err
    domain = ros_env["ROS_DOMAIN_ID"]
    assert f"ROS_DOMAIN_ID {domain} is in use by another graph" in err, err
    assert any(f"/{n}" in err for n in ("sim_node", "antigen_node", "arbiter_node",
                                          "launch_monitor")), err
    assert "--domain-id auto" in err, err
    code, out, log = first.finish(timeout=150)
    assert code == 0, log[-3000:]
    graph = _summary(out)
    headless = headless_run(25.0)
    for key in ("selections", "t", "stalls", "score", "final_paratope"):
        assert graph[key] == headless[key], key


@pytest.mark.timeout(240)
def test_a_stray_publisher_on_cmd_vel_ends_the_run_with_an_error(
    ros_env: dict[str, str]
) -> None:
    from geometry_msgs.msg import Twist

    launch = Launch([*RUN, "--lockstep", "--real-time-factor", "1", "--timeout", "120"],
                    ros_env)
    ctx, node, ex = ros_node("teleop")
    try:
        assert spin_until(ex, lambda: node.count_publishers("/cmd_vel") > 0, 90), "no graph"
        pub = node.create_publisher(Twist, "/cmd_vel", 10)
        end = time.monotonic() + 60
        while launch.proc.poll() is None and time.monotonic() < end:
            pub.publish(Twist())
            ex.spin_once(timeout_sec=0.1)
        code, out, log = launch.finish(timeout=60)
    finally:
        close(ctx, node, ex)
    assert code == 1, log[-3000:]
    assert not out.strip(), "no summary for a run that is not valid"
    line = next(ln for ln in log.splitlines() if "[launch] error" in ln)
    # (the monitor may see teleop before it sees the arbiter: 1 or 2 publishers)
    assert "/cmd_vel has " in line and "teleop" in line, line


@pytest.mark.timeout(240)
def test_domain_auto_picks_a_free_domain_and_records_it(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    taken = ros_env["ROS_DOMAIN_ID"]  # held by this test's lease: auto must not pick it
    bag = tmp_path / "auto.mcap"
    launch = Launch([*RUN, "--lockstep", "--real-time-factor", "0", "--timeout", "10",
                     "--domain-id", "auto", "--record", str(bag)], ros_env)
    code, out, log = launch.finish(timeout=180)
    assert code == 0, log[-3000:]
    chosen = next((ln for ln in log.splitlines() if "using ROS_DOMAIN_ID" in ln), log[-3000:])
    domain = chosen.split("ROS_DOMAIN_ID ")[1].split()[0]
    assert domain != taken and 1 <= int(domain) <= 100
    assert "every message the sim published is in it" in log
    with BagReader(bag) as reader:
        info = reader.info()
    assert info.recovery.complete
    assert info.metadata["idiotypic_run"]["ros_domain_id"] == domain
    assert _summary(out)["t"] == pytest.approx(10.0)


@pytest.mark.timeout(240)
@pytest.mark.parametrize("victim", ["arbiter_node", "antigen_node"])
def test_a_silent_node_in_lockstep_ends_the_run_naming_it(
    ros_env: dict[str, str], tmp_path: Path, victim: str
) -> None:
    params = tmp_path / "sync.yaml"
    params.write_text("sim_node:\n  ros__parameters:\n    sync_timeout: 3.0\n")
    bag = tmp_path / "frozen.mcap"
    launch = Launch([*RUN, "--lockstep", "--real-time-factor", "1", "--timeout", "120",
                     "--params", str(params), "--record", str(bag)], ros_env)
    frozen = launch.child(victim)
    try:
        _wait_for_sim_time(launch, 3.0, 120)  # a few simulated seconds into the run
        os.kill(frozen, signal.SIGSTOP)
        line = launch.wait_line("lockstep lost", 60)
    finally:
        os.kill(frozen, signal.SIGCONT)
    code, out, log = launch.finish(timeout=90)
    assert f"{victim} is silent" in line and "sync_timeout = 3.0 s" in line, line
    assert code == 1 and not out.strip(), log[-3000:]
    assert "[launch] error: the run is not valid: lockstep lost" in log
    with BagReader(bag) as reader:  # the bag says so too
        statuses = [m for _r, m in reader.decoded(["/run/status"])]
    assert statuses[-1].error.startswith("lockstep lost") and not statuses[-1].timed_out


@pytest.mark.timeout(240)
def test_a_recorder_stopped_mid_run_is_reported_incomplete(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    bag = tmp_path / "stopped.mcap"
    launch = Launch([*RUN, "--lockstep", "--real-time-factor", "1", "--timeout", "120",
                     "--record", str(bag)], ros_env)
    recorder = launch.child("recorder_node")
    _wait_for_sim_time(launch, 3.0, 120)
    os.kill(recorder, signal.SIGTERM)
    code, _out, log = launch.finish(timeout=90)
    assert code != 0, log[-3000:]
    assert "launch: recorded" not in log
    line = next(ln for ln in log.splitlines() if f"the bag {bag} is incomplete" in ln)
    assert "the run did not end while it recorded" in line, line
    with BagReader(bag) as reader:  # what it holds is finalised (SIGTERM as SIGINT)
        assert reader.info().recovery.complete


@pytest.mark.timeout(240)
def test_two_launches_started_together_never_both_report_a_run(
    ros_env: dict[str, str]
) -> None:
    """Started at the same moment, neither sees the other in its domain check: the run-time
    guards (publisher identity, foreign publishers) must still stop a mixed run. Each launch
    either fails (non-zero, no summary) or reports exactly the run it was asked for."""
    args = [*RUN, "--lockstep", "--real-time-factor", "2", "--timeout", "20"]
    launches = [Launch(args, ros_env), Launch(args, ros_env)]
    results = [launch.finish(timeout=180) for launch in launches]
    headless = headless_run(20.0)
    for code, out, log in results:
        if code == 0:
            graph = _summary(out)
            for key in ("selections", "t", "stalls", "score"):
                assert graph[key] == headless[key], (key, log[-2000:])
        else:
            assert not out.strip() and ("error" in log), log[-2000:]
    print("exit statuses:", [code for code, _, _ in results], "; errors:",
          [next((ln for ln in log.splitlines() if "error" in ln), "") for _, _, log in results])
    assert any(code != 0 for code, _, _ in results), "two graphs ran on one domain unnoticed"


@pytest.mark.timeout(120)
def test_sim_refuses_a_state_from_another_arbiter(ros_env: dict[str, str]) -> None:
    """Publisher identity in the sim itself: a lockstep sim expecting arbiter 'ours' ends the
    run at the first /arbiter/state from another arbiter, with the error in /run/status."""
    from idiotypic_interfaces.msg import ArbiterState, RunStatus
    from idiotypic_robot.cli.child_commands import node_command
    from idiotypic_robot.nodes.common import qos_for

    sim = subprocess.Popen(node_command("sim_node", ros_args=[
        "-p", f"world:={RUN[1]}", "-p", "lockstep:=true", "-p", "real_time_factor:=0.0",
        "-p", "arbiter_id:=ours", "-p", "start_timeout:=1.0"]), env=ros_env,
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    ctx, node, ex = ros_node("stranger")
    statuses: list[RunStatus] = []
    node.create_subscription(RunStatus, "/run/status", statuses.append, qos_for("/run/status"))
    pub = node.create_publisher(ArbiterState, "/arbiter/state", qos_for("/arbiter/state"))
    try:
        assert spin_until(ex, lambda: pub.get_subscription_count() > 0, 60), "no sim"
        ended = lambda: any(s.error for s in statuses)  # noqa: E731
        end = time.monotonic() + 60
        while not ended() and time.monotonic() < end:
            pub.publish(ArbiterState(period=0, phase=0, arbiter_id="theirs"))
            spin_until(ex, ended, 0.5)
        assert sim.poll() is None
    finally:
        close(ctx, node, ex)
        sim.send_signal(signal.SIGINT)
        _, err = sim.communicate(timeout=30)
    final = next(s for s in statuses if s.error)
    assert "foreign arbiter ('theirs', expected 'ours')" in final.error, final.error
    assert not final.finished and not final.timed_out and final.time == 0.0
    assert dict(zip(final.published_topics, final.published_counts, strict=True))[
        "/run/status"] >= 1
    assert "Traceback" not in err


@pytest.mark.timeout(300)
def test_a_recorder_paused_mid_run_holds_the_lockstep_sim_and_misses_nothing(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """SIGSTOP the recorder of a fast lockstep run for a few seconds: unpaced, the sim would
    run on by a hundred simulated seconds and more, and the recorder's readers (keep-last 1000)
    would lose the oldest; paced, the sim waits within pace_window and every stream is whole.
    A stopped process also stops its DDS threads, which acknowledge what arrives, so the
    latched /run/status (the writer keeps the latest one only) may lose the statuses published
    while it was stopped; a recorder that is merely slow loses none (the other tests)."""
    from idiotypic_robot.params import table

    window = table.default("pace_window", table.SIM_NODE)
    bag = tmp_path / "paused.mcap"
    launch = Launch([*RUN, "--lockstep", "--real-time-factor", "0", "--timeout", "600",
                     "--sensor-rate", "decision", "--record", str(bag)], ros_env)
    recorder = launch.child("recorder_node")
    with _watched_clock("pace_watch") as (ex, latest):
        assert spin_until(ex, lambda: latest[0] > 30.0 or launch.proc.poll() is not None, 120)
        os.kill(recorder, signal.SIGSTOP)
        try:
            spin_until(ex, lambda: False, 0.5)  # what was already on its way arrives
            paused_at = latest[0]
            spin_until(ex, lambda: False, 3.0)
            ran_on = latest[0] - paused_at
        finally:
            os.kill(recorder, signal.SIGCONT)
    code, _out, log = launch.finish(timeout=180)
    assert ran_on <= 2 * window, (paused_at, ran_on)
    short = [ln for ln in log.splitlines() if "is incomplete" in ln]
    assert code == 0 or (len(short) == 1 and short[0].count(" of the ") == 1
                         and ": /run/status: " in short[0]), log[-3000:]


@pytest.mark.timeout(240)
def test_a_recorder_that_never_catches_up_ends_the_run_naming_it(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    params = tmp_path / "sync.yaml"
    params.write_text("sim_node:\n  ros__parameters:\n    sync_timeout: 3.0\n")
    bag = tmp_path / "behind.mcap"
    launch = Launch([*RUN, "--lockstep", "--real-time-factor", "0", "--timeout", "600",
                     "--params", str(params), "--record", str(bag)], ros_env)
    recorder = launch.child("recorder_node")
    try:
        _wait_for_sim_time(launch, 10.0, 120)
        os.kill(recorder, signal.SIGSTOP)
        line = launch.wait_line("lockstep paced", 60)
    finally:
        os.kill(recorder, signal.SIGCONT)
    code, _out, log = launch.finish(timeout=90)
    assert "recorder_node has taken /clock up to" in line and "sync_timeout = 3.0 s" in line, line
    assert code == 1, log[-3000:]
    assert "[launch] error: the run is not valid: lockstep paced" in log, log[-3000:]
