"""The launch process manager: prefixed logs, signal forwarding, a dead node stops the rest."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from idiotypic_robot.cli.child_commands import BOOTSTRAP_FLAG, child_environment
from idiotypic_robot.cli.supervisor import ProcessGroup, ProcessSpec, run_group, wait_exits

# A child that logs on both streams, then waits; on SIGINT it says so and exits 0.
WAITER = textwrap.dedent(
    """
    import signal, sys, time
    name = sys.argv[1]
    def bye(signum, frame):
        print(f"{name} got {signal.Signals(signum).name}", flush=True)
        sys.exit(0)
    signal.signal(signal.SIGINT, bye)
    signal.signal(signal.SIGTERM, bye)
    print(f"{name} out line", flush=True)
    print(f"{name} err line", file=sys.stderr, flush=True)
    while True:
        time.sleep(0.05)
    """
)
CRASHER = "import sys, time; print('about to fail', flush=True); time.sleep(0.5); sys.exit(3)"
STUBBORN = textwrap.dedent(
    """
    import signal, sys, time
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    print("ignoring SIGINT", flush=True)
    while True:
        time.sleep(0.05)
    """
)


@pytest.fixture
def scripts(tmp_path: Path) -> dict[str, Path]:
    out = {}
    for name, text in (("waiter", WAITER), ("crasher", CRASHER), ("stubborn", STUBBORN)):
        path = tmp_path / f"{name}.py"
        path.write_text(text)
        out[name] = path
    return out


def _wait_for(predicate, timeout: float = 10.0) -> bool:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return False


def test_dead_node_stops_the_rest(scripts: dict[str, Path]) -> None:
    out, err = io.StringIO(), io.StringIO()
    specs = [
        ProcessSpec("alpha", [sys.executable, str(scripts["waiter"]), "alpha"]),
        ProcessSpec("beta", [sys.executable, str(scripts["crasher"])]),
    ]
    group = ProcessGroup(specs, stdout=out, stderr=err, stop_timeout=5)
    with group:
        outcome = group.wait(timeout=30)
    assert outcome.reason == "died" and outcome.node == "beta" and outcome.returncode == 3
    assert outcome.exit_status() != 0
    assert outcome.describe() == "node 'beta' died (exit status 3)"
    lines = out.getvalue().splitlines()
    assert "[alpha] alpha out line" in lines
    assert "[beta] about to fail" in lines
    assert "[alpha] alpha got SIGINT" in lines  # stopped politely
    assert "[alpha] alpha err line" in err.getvalue().splitlines()
    assert group.returncodes() == {"alpha": 0, "beta": 3}


def test_run_group_reports_the_dead_node(
    scripts: dict[str, Path], capfd: pytest.CaptureFixture[str]
) -> None:
    outcome = run_group([
        ProcessSpec("alpha", [sys.executable, str(scripts["waiter"]), "alpha"]),
        ProcessSpec("beta", [sys.executable, str(scripts["crasher"])]),
    ], timeout=30)
    assert outcome.exit_status() == 1
    assert "[launch] node 'beta' died (exit status 3); stopping the other nodes" in (
        capfd.readouterr().err
    )


def test_finishing_node_ends_the_run(scripts: dict[str, Path]) -> None:
    quick = [sys.executable, "-c", "print('done')"]
    out = io.StringIO()
    group = ProcessGroup([
        ProcessSpec("sim", quick, ends_run=True),
        ProcessSpec("alpha", [sys.executable, str(scripts["waiter"]), "alpha"]),
    ], stdout=out, stderr=io.StringIO())
    with group:
        outcome = group.wait(timeout=30)
    assert (outcome.reason, outcome.node, outcome.exit_status()) == ("finished", "sim", 0)
    assert "[sim] done" in out.getvalue().splitlines()


def test_condition_and_timeout(scripts: dict[str, Path]) -> None:
    spec = ProcessSpec("alpha", [sys.executable, str(scripts["waiter"]), "alpha"])
    out = io.StringIO()
    group = ProcessGroup([spec], stdout=out, stderr=io.StringIO())
    with group:
        outcome = group.wait(until=lambda: "[alpha] alpha out line" in out.getvalue(),
                             timeout=30)
    assert outcome.reason == "condition"
    group = ProcessGroup([spec], stdout=io.StringIO(), stderr=io.StringIO())
    with group:
        started = time.monotonic()
        outcome = group.wait(timeout=0.3)
    assert outcome.reason == "timeout" and outcome.exit_status() == 3
    assert time.monotonic() - started < 10


def test_wait_with_a_condition_sleeps_between_polls(scripts: dict[str, Path]) -> None:
    """`until` is polled once per poll interval, not in a busy loop (the launcher passes the
    monitor's `ended`; spinning on it held a core for the whole run)."""
    spec = ProcessSpec("alpha", [sys.executable, str(scripts["waiter"]), "alpha"])
    group = ProcessGroup([spec], stdout=io.StringIO(), stderr=io.StringIO(), poll_interval=0.02)
    window = 1.0
    calls = 0

    def until() -> bool:
        nonlocal calls
        calls += 1
        return False

    with group:
        cpu = time.thread_time()
        outcome = group.wait(until=until, timeout=window)
        cpu = time.thread_time() - cpu
    assert outcome.reason == "timeout"
    assert 5 <= calls <= window / group.poll_interval + 5, calls
    assert cpu < 0.2 * window, f"the waiting thread used {cpu:.2f} s CPU in {window} s"


def test_wait_exits_returns_the_processes_still_running() -> None:
    """wait_exits: [] once all have exited (well before the timeout), the live ones at the
    timeout or when stop_early says so; a process that exited before it is not waited on."""
    quick = [subprocess.Popen([sys.executable, "-c", "pass"]) for _ in range(2)]
    slow = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        started = time.monotonic()
        assert wait_exits(quick, 20.0) == []
        assert time.monotonic() - started < 15.0 and all(p.returncode == 0 for p in quick)
        assert wait_exits([*quick, slow], 0.3) == [slow]
        assert wait_exits([slow], 20.0, stop_early=lambda: True) == [slow]
        calls: list[int] = []  # looked at between waits, not only at the start
        assert wait_exits([slow], 20.0, lambda: len(calls.append(1) or calls) > 2) == [slow]
        assert len(calls) == 3
    finally:
        slow.kill()
        slow.wait()
    assert wait_exits([slow], 5.0) == []


def test_status_line_stays_below_the_log_lines() -> None:
    """On a terminal the progress line is rewritten in place; a log line clears it, is
    written, and the status is drawn again under it."""
    err = io.StringIO()
    group = ProcessGroup([], stdout=err, stderr=err)
    group.show_status("t = 1.0 s")
    group.show_status("t = 2.0 s")
    group.log("[sim_node] a log line", error=True)
    group.show_status("")
    assert err.getvalue() == ("\rt = 1.0 s\x1b[K\rt = 2.0 s\x1b[K" "\r\x1b[K"
                              "[sim_node] a log line\nt = 2.0 s" "\n")


def _status(t: float, room: str = "A", doorways: int = 0, stalls: int = 0) -> object:
    from types import SimpleNamespace

    return SimpleNamespace(time=t, room=room, doorways_passed=doorways, stalls=stalls)


def test_progress_line_in_place_on_a_terminal() -> None:
    from idiotypic_robot.cli.progress import REDRAW, Progress

    shown: list[str] = []
    progress = Progress(every=30.0, tty=True, show=shown.append, write=pytest.fail)
    progress.update(None, 0.0)  # no status yet: nothing
    progress.update(_status(1.0), 0.0)
    progress.update(_status(2.0, "B", 1, 2), REDRAW / 2)  # too soon to redraw
    progress.update(_status(5.0, "B", 1, 2), 2.0)
    assert shown == ["t = 1.0 s | x- real time | room A | doorways 0 | stalls 0",
                     "t = 5.0 s | x2.00 real time | room B | doorways 1 | stalls 2"]


def test_progress_lines_every_n_simulated_seconds_otherwise() -> None:
    from idiotypic_robot.cli.progress import Progress
    from idiotypic_robot.params.table import LAUNCH

    every = LAUNCH.load()["progress_every"]
    lines: list[str] = []
    progress = Progress(every=every, tty=False, show=pytest.fail, write=lines.append)
    for k in range(int(3.5 * every) + 1):  # one status per simulated second, 10x real time
        progress.update(_status(float(k)), k / 10)
    assert [line.split(" | ")[0] for line in lines] == [
        f"[launch] t = {n * every:.1f} s" for n in (1, 2, 3)]
    assert all(" | x10.00 real time | " in line for line in lines)


def test_stubborn_child_gets_sigterm(scripts: dict[str, Path]) -> None:
    out, err = io.StringIO(), io.StringIO()
    group = ProcessGroup([ProcessSpec("mule", [sys.executable, str(scripts["stubborn"])])],
                         stdout=out, stderr=err, stop_timeout=0.5)
    group.start()
    assert _wait_for(lambda: "ignoring" in out.getvalue())
    codes = group.stop()
    assert codes == {"mule": -signal.SIGTERM}
    assert "mule still running after SIGINT; sending SIGTERM" in err.getvalue()


LAUNCHER = textwrap.dedent(
    """
    import sys
    from idiotypic_robot.cli.supervisor import ProcessSpec, run_group
    waiter = sys.argv[1]
    outcome = run_group([ProcessSpec(n, [sys.executable, waiter, n]) for n in ("a", "b")])
    print("outcome", outcome.reason, outcome.returncodes, flush=True)
    sys.exit(outcome.exit_status())
    """
)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_launcher_forwards_signals(
    scripts: dict[str, Path], tmp_path: Path, signum: int
) -> None:
    launcher = tmp_path / "launcher.py"
    launcher.write_text(LAUNCHER)
    proc = subprocess.Popen([sys.executable, str(launcher), str(scripts["waiter"])],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    seen = []
    while len([s for s in seen if "out line" in s]) < 2:
        line = proc.stdout.readline()
        assert line, "launcher ended early"
        seen.append(line.strip())
    proc.send_signal(signum)
    rest, _ = proc.communicate(timeout=30)
    lines = seen + rest.splitlines()
    # The children see the signal once (they are in their own process group): SIGINT.
    assert "[a] a got SIGINT" in lines and "[b] b got SIGINT" in lines
    assert "outcome signal {'a': 0, 'b': 0}" in lines
    assert proc.returncode == 128 + signum


def test_children_die_with_a_killed_launcher(scripts: dict[str, Path], tmp_path: Path) -> None:
    launcher = tmp_path / "launcher.py"
    launcher.write_text(LAUNCHER.replace(
        'print("outcome"', 'print("never", flush=True); print("outcome"'))
    proc = subprocess.Popen([sys.executable, str(launcher), str(scripts["waiter"])],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert proc.stdout is not None
    for _ in range(2):
        assert "out line" in proc.stdout.readline()
    children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True)
    pids = [int(p) for p in children.stdout.split()]
    assert len(pids) == 2
    proc.kill()
    proc.wait(timeout=10)

    def gone() -> bool:
        for pid in pids:
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                continue
            return False
        return True

    assert _wait_for(gone, timeout=10)


def test_child_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    base = {BOOTSTRAP_FLAG: "1", "PATH": os.environ["PATH"]}
    same = child_environment([sys.executable, "-c", "pass"], base)
    assert same[BOOTSTRAP_FLAG] == "1"
    assert same["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert same["PYTHONUNBUFFERED"] == "1"
    other = child_environment(["/usr/bin/python3", "-c", "pass"], base)
    assert BOOTSTRAP_FLAG not in other
    script = Path(sys.executable).with_name("idiotypic")  # a console script of this venv
    assert child_environment([str(script)], base)[BOOTSTRAP_FLAG] == "1"
    user = child_environment([sys.executable], {**base, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
    assert user["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"


ROS_NODE = textwrap.dedent(
    """
    import sys
    from idiotypic_robot.nodes.common import ManagedNode, run_node

    class Quiet(ManagedNode):
        def __init__(self):
            super().__init__("quiet", [])
            self.get_logger().info("node up")

        def on_stop(self):
            print("on_stop ran", flush=True)

    sys.exit(run_node(Quiet))
    """
)


@pytest.mark.ros
def test_real_ros_nodes_under_the_manager(ros_env: dict[str, str], tmp_path: Path) -> None:
    """Two rclpy nodes (run_node) start, log with prefixes, and stop cleanly on SIGINT."""
    script = tmp_path / "quiet.py"
    script.write_text(ROS_NODE)
    out, err = io.StringIO(), io.StringIO()
    specs = [ProcessSpec(n, [sys.executable, str(script), "--ros-args", "-r", f"__node:={n}"])
             for n in ("one", "two")]
    group = ProcessGroup(specs, env=ros_env, stdout=out, stderr=err, stop_timeout=10)
    with group:
        outcome = group.wait(until=lambda: err.getvalue().count("node up") == 2, timeout=30)
    assert outcome.reason == "condition", err.getvalue()
    assert group.returncodes() == {"one": 0, "two": 0}
    assert "[one] on_stop ran" in out.getvalue().splitlines()
    assert any(line.startswith("[two] [INFO]") and "node up" in line
               for line in err.getvalue().splitlines())


# A gated child: says it is up, waits at its start gate, then says whether it may go.
GATED = "\n".join([
    "from idiotypic_robot.lifetime import wait_for_start",
    "print('up', flush=True)",
    "print('go' if wait_for_start() else 'called off', flush=True)",
])


def test_gated_children_wait_for_release() -> None:
    out = io.StringIO()
    spec = ProcessSpec("gated", [sys.executable, "-c", GATED], ends_run=True)
    group = ProcessGroup([spec], stdout=out, stderr=io.StringIO(), gated=True)
    with group:
        assert _wait_for(lambda: "[gated] up" in out.getvalue(), 60)
        time.sleep(0.3)
        assert group.returncodes() == {"gated": None}, "it went before the release"
        assert "go" not in out.getvalue()
        group.release()
        outcome = group.wait(timeout=30)
    assert outcome.reason == "finished"
    assert out.getvalue().splitlines() == ["[gated] up", "[gated] go"]


def test_called_off_children_end_without_going() -> None:
    out = io.StringIO()
    specs = [ProcessSpec(name, [sys.executable, "-c", GATED]) for name in ("a", "b")]
    group = ProcessGroup(specs, stdout=out, stderr=io.StringIO(), gated=True)
    group.start()
    assert _wait_for(lambda: "[a] up" in out.getvalue(), 60)
    group.call_off()
    assert all(code is not None for code in group.returncodes().values())
    assert "go" not in out.getvalue().replace("called off", "")


def test_an_ungated_child_goes_at_once_and_the_gate_is_not_inherited(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from idiotypic_robot.lifetime import START_GATE_ENV

    monkeypatch.delenv(START_GATE_ENV, raising=False)
    quick = subprocess.run([sys.executable, "-c", GATED], capture_output=True, text=True,
                           timeout=60, stdin=subprocess.DEVNULL)
    assert quick.stdout.split() == ["up", "go"]
    code = ("import os\nfrom idiotypic_robot.lifetime import START_GATE_ENV, wait_for_start\n"
            "print(wait_for_start(), START_GATE_ENV in os.environ)")
    gated = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           timeout=60, input="go\n", env={**os.environ, START_GATE_ENV: "stdin"})
    assert gated.stdout.split() == ["True", "False"]
