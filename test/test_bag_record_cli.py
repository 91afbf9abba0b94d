"""`idiotypic bag record [-a] [-o NAME] [TOPICS...]` (issue 27 friction 10c): a running graph
recorded as `ros2 bag record -a -o NAME` records it, until Ctrl-C, into a complete bag that
`bag info` reads; bad input is one line, exit 2, nothing started or created.

The graph is a real-time `idiotypic launch` on a private domain, recorded for a few seconds.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import DomainLease, _start_slot
from graph_helpers import PARATOPE
from process_helpers import terminate

from idiotypic_robot.cli.main import main
from idiotypic_robot.discovery import default_discovery_range
from idiotypic_robot.nodes.common import TOPICS
from idiotypic_robot.paths import world_path

pytestmark = pytest.mark.ros
IDIOTYPIC = str(Path(sys.executable).with_name("idiotypic"))
RECORD_S = 3.0  # wall s of graph recorded once every graph topic is subscribed


@pytest.fixture(scope="module")
def graph() -> Iterator[dict[str, str]]:
    """A real-time launch (sim, antigen, arbiter, the launcher's monitor) on its own domain,
    running once the sim has published its first /run/status."""
    lease = DomainLease(_start_slot())
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), PYTHONUNBUFFERED="1")
    default_discovery_range(env)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    launch = subprocess.Popen(
        [IDIOTYPIC, "launch", "--world", str(world_path("maze.yaml")), "--paratope", PARATOPE,
         "--real-time-factor", "1", "--timeout", "600"], env=env, stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE, text=True)
    try:
        started = subprocess.run([IDIOTYPIC, "topic", "echo", "/run/status", "--once",
                                  "--timeout", "120"], env=env, capture_output=True, text=True,
                                 timeout=180)
        if started.returncode != 0:
            launch.terminate()
            pytest.fail(f"the graph did not start: {started.stderr}\n"
                        f"{launch.communicate(timeout=30)[1][-3000:]}")
        yield env
    finally:
        terminate(launch, 20)
        lease.close()


def _record(env: dict[str, str], *argv: str) -> tuple[int, list[str]]:
    """`bag record ARGV` in its own process group, stopped by Ctrl-C (SIGINT to the group)
    RECORD_S after it has subscribed to every graph topic; its status and stderr lines."""
    proc = subprocess.Popen([IDIOTYPIC, "bag", "record", *argv], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    lines: list[str] = []
    assert proc.stderr is not None
    reader = threading.Thread(target=lambda: lines.extend(proc.stderr), daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + 60
        while not all(any(f"recording {t} [" in line for line in lines) for t in TOPICS):
            assert proc.poll() is None, "".join(lines)
            assert time.monotonic() < deadline, "".join(lines)
            time.sleep(0.1)
        time.sleep(RECORD_S)
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=60)
        reader.join(timeout=10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, [line.rstrip("\n") for line in lines]


def test_record_a_running_graph_until_ctrl_c(graph: dict[str, str], tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run1"
    code, lines = _record(graph, "-a", "-o", str(out))
    err = "\n".join(lines)
    assert code == 0, err
    assert "Traceback" not in err
    assert lines[-1].startswith(f"bag record: {out}: ") and lines[-1].endswith("; complete")
    assert sorted(p.name for p in out.iterdir()) == ["metadata.yaml", "run1_0.mcap"]
    assert "relative_file_paths:\n  - run1_0.mcap" in (out / "metadata.yaml").read_text()

    assert main(["bag", "info", str(out)]) == 0  # the folder, as ros2 bag info takes it
    info = capsys.readouterr().out
    assert f"Files:             {out / 'run1_0.mcap'}" in info
    assert "State:             complete" in info
    counts = {}
    for line in info.splitlines():
        if "Topic: /" in line:
            fields = [f.strip() for f in line.split("|")]
            counts[fields[0].removeprefix("Topic: ")] = int(fields[2].removeprefix("Count: "))
    for topic in ("/tf", "/tf_static", *TOPICS):
        assert counts.get(topic, 0) > 0, (topic, info)
    assert counts["/odom"] >= RECORD_S * 10 * 0.5  # about 10 Hz in real time


def test_named_topics_into_one_file(graph: dict[str, str], tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    """TOPICS alone (relative names resolve to /NAME), into NAME.mcap; a topic nobody
    publishes is named in a warning."""
    out = tmp_path / "two.mcap"
    proc = subprocess.Popen([IDIOTYPIC, "bag", "record", "-o", str(out), "odom", "/run/status",
                             "/nobody"], env=graph, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while not out.is_file() or out.stat().st_size < 2000:  # a flushed chunk of data
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.2)
        os.kill(proc.pid, signal.SIGINT)  # the process alone this time
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 0, err
    assert "idiotypic bag record: warning: /nobody: not recorded (no publisher seen)" in err
    assert main(["bag", "info", str(out)]) == 0
    topics = [line.split("|")[0].split("Topic:")[1].strip()
              for line in capsys.readouterr().out.splitlines() if "Topic: /" in line]
    assert topics == ["/odom", "/run/status"]


@pytest.mark.parametrize(("argv", "expected"), [
    ([], "nothing to record: give the topics to record, or -a for all"),
    (["-a", "/odom"], "-a records every topic: give -a or topics (/odom, ...), not both"),
    (["/a//b"], "topic '/a//b': not a valid topic name"),
    (["-a", "-o", "EXISTS"], "already exists"),
    (["-a", "-o", "/proc/idiotypic"], "bag output /proc/idiotypic: cannot create the folder"),
    (["-a", "-o", "A_FILE/x.mcap"], "x.mcap: cannot create folder"),
])
def test_bad_input_is_one_line(argv: list[str], expected: str, tmp_path: Path,
                               capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "EXISTS").mkdir()
    (tmp_path / "A_FILE").write_text("")
    before = sorted(tmp_path.rglob("*"))
    argv = [str(tmp_path / a) if a.startswith(("EXISTS", "A_FILE")) else a for a in argv]
    assert main(["bag", "record", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("idiotypic bag: error: "), err
    assert expected in err[0], err
    assert sorted(tmp_path.rglob("*")) == before


def test_a_bag_folder_is_read_through_its_one_mcap_file(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    from idiotypic_robot.bag.reader import bag_file

    folder = tmp_path / "b"
    folder.mkdir()
    assert main(["bag", "info", str(folder)]) == 2
    assert capsys.readouterr().err.strip() == (f"idiotypic bag: error: bag {folder}: a folder "
                                               "with no .mcap file in it")
    (folder / "b_0.mcap").write_bytes(b"")
    assert bag_file(folder) == folder / "b_0.mcap"
    (folder / "b_1.mcap").write_bytes(b"")
    assert main(["bag", "info", str(folder)]) == 2
    assert "a folder of 2 .mcap files (a split bag): give one of them" in capsys.readouterr().err
