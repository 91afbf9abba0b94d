"""Shared fixtures: an isolated ROS 2 graph per test.

Every test that starts ROS nodes takes `ros_env`: a private ROS_DOMAIN_ID (held with a file
lock for the test's duration, so pytest-xdist workers and concurrent pytest sessions on the
same machine never share one) and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless the caller
set it. The fixture also sets both in os.environ, so in-process rclpy contexts join the same
private graph as the subprocesses started with the returned env.

The ids are leased from 1-100, or from the range IDIOTYPIC_TEST_DOMAINS=START-END gives
(e.g. 20-29: on a shared machine a user keeps the suite to their own ids).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import signal
import subprocess
import sys
import tempfile
import zlib
from collections.abc import Iterator
from pathlib import Path

import pytest

# A suite started in the background (`nohup make test &`, a non-interactive shell's `&`)
# inherits SIGINT ignored, and so would every command a test starts: the tests that stop a
# command with SIGINT need it delivered. A Python handler is reset to the default at exec, so
# the children get the default disposition (pytest and its workers load this file).
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# Domain ids 1..100: every id maps to its own UDP port range; above ~101 ports collide with
# the ephemeral range on Linux (RTPS port formula), so stay well inside.
DOMAIN_MIN, DOMAIN_MAX = 1, 100
DOMAINS_ENV = "IDIOTYPIC_TEST_DOMAINS"  # START-END, inclusive; unset or empty: the default
DOMAIN_LIMIT = 101  # the highest id a range may hold (ROS's advice for Linux: 0-101)
LOCK_DIR = Path(tempfile.gettempdir()) / "idiotypic-ros-domains"
VENV_BIN = Path(sys.executable).parent


def domain_range(text: str | None) -> tuple[int, int]:
    """The ids the suite leases from: START-END of `text` (IDIOTYPIC_TEST_DOMAINS), or
    DOMAIN_MIN-DOMAIN_MAX when it is unset or empty; ValueError (one line) otherwise."""
    if text is None or not text.strip():
        return DOMAIN_MIN, DOMAIN_MAX
    match = re.fullmatch(r"\s*(\d+)\s*-\s*(\d+)\s*", text)
    first, last = (int(match[1]), int(match[2])) if match else (-1, -1)
    if not 0 <= first <= last <= DOMAIN_LIMIT:
        raise ValueError(f"{DOMAINS_ENV}={text!r}: expected START-END, ROS domain ids with "
                         f"0 <= START <= END <= {DOMAIN_LIMIT} (e.g. 20-29)")
    return first, last


def pytest_configure(config: pytest.Config) -> None:
    """A bad IDIOTYPIC_TEST_DOMAINS stops the session before any test: one line, exit 2."""
    try:
        domain_range(os.environ.get(DOMAINS_ENV))
    except ValueError as exc:
        pytest.exit(str(exc), returncode=2)


class DomainLease:
    """An exclusive claim on one ROS_DOMAIN_ID of `domains` (default: `domain_range` of
    IDIOTYPIC_TEST_DOMAINS), released on close."""

    def __init__(self, start: int, domains: tuple[int, int] | None = None) -> None:
        first, last = domains or domain_range(os.environ.get(DOMAINS_ENV))
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        span = last - first + 1
        for step in range(span):
            domain = first + (start + step) % span
            handle = open(LOCK_DIR / f"{domain}.lock", "w")  # noqa: SIM115 - held until close()
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                handle.close()
                continue
            self.domain_id = domain
            self._handle = handle
            return
        raise RuntimeError(f"all ROS domain ids {first}..{last} are in use "
                           f"({DOMAINS_ENV}=START-END gives the range)")

    def close(self) -> None:
        self._handle.close()


_counter = 0


def _start_slot() -> int:
    """Where this worker starts looking: spread workers apart, then advance per test."""
    global _counter
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    index = int(worker[2:]) if worker[2:].isdigit() else 0
    # The pid term spreads concurrent pytest sessions; the locks make collisions impossible.
    start = index * 17 + zlib.crc32(str(os.getppid()).encode()) % 7 + _counter
    _counter += 1
    return start


@pytest.fixture
def ros_env(monkeypatch: pytest.MonkeyPatch) -> Iterator[dict[str, str]]:
    """Environment for ROS processes of this test (also applied to os.environ)."""
    lease = DomainLease(_start_slot())
    try:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(lease.domain_id))
        if not os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE"):
            monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        env = dict(os.environ)
        # Children re-exec through the wheel bootstrapper themselves; never inherit the flag
        # that would make them skip it with a different interpreter's library path.
        env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
        env["PYTHONUNBUFFERED"] = "1"
        yield env
    finally:
        stop_graph_daemon({**os.environ, "ROS_DOMAIN_ID": str(lease.domain_id)})
        lease.close()


def stop_graph_daemon(env: dict[str, str]) -> None:
    """The graph daemon a test's `idiotypic topic` calls started on its domain ends with the
    test (the next test leasing the domain must not find it); nothing to do when none runs."""
    from idiotypic_robot.cli import daemon_client

    with contextlib.suppress(Exception):
        daemon_client.stop(env)


def fastdds_shm_clean() -> None:
    """Remove Fast DDS shared-memory segments left by killed processes."""
    tool = VENV_BIN / "fastdds"
    command = [str(tool)] if tool.exists() else ["fastdds"]
    with contextlib.suppress(OSError, subprocess.SubprocessError):
        subprocess.run(
            [*command, "shm", "clean"], capture_output=True, timeout=30, check=False
        )


def pytest_sessionfinish(session: pytest.Session) -> None:
    """Tests SIGKILL nodes, whose shared memory stays behind: it is removed once, when no test
    is running. Never during the suite: `fastdds shm clean` beside a graph that is starting
    can take a segment the graph has just made (another worker's sim then lost every /clock
    reader's data at tick 0: reproduced by running it in a loop beside
    test_graph_topics.py)."""
    if not hasattr(session.config, "workerinput"):  # the xdist controller, or a plain run
        fastdds_shm_clean()
