"""The suite's ROS domain ids: 1-100 by default, IDIOTYPIC_TEST_DOMAINS=START-END keeps them
to a user's own range; a bad value stops pytest with one line and exit status 2."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import conftest
import pytest

ROOT = Path(__file__).resolve().parents[1]
DOMAINS_ENV = "IDIOTYPIC_TEST_DOMAINS"


@pytest.fixture
def own_locks(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Leases in a private lock folder: other sessions' leases neither block nor see them."""
    monkeypatch.setattr(conftest, "LOCK_DIR", tmp_path / "locks")
    return tmp_path / "locks"


@pytest.mark.parametrize(("text", "expected"), [
    (None, (1, 100)), ("", (1, 100)), ("  ", (1, 100)),  # unset or empty: as before
    ("20-29", (20, 29)), (" 7 - 7 ", (7, 7)), ("0-101", (0, 101)),
])
def test_the_range_is_the_default_or_the_one_given(text: str | None,
                                                   expected: tuple[int, int]) -> None:
    assert conftest.domain_range(text) == expected


@pytest.mark.parametrize("text", ["x", "20", "20-", "29-20", "1-102", "-1-5", "1-2-3",
                                  "a-b", "20..29", "1e1-20"])
def test_a_bad_range_is_one_line_naming_it(text: str) -> None:
    with pytest.raises(ValueError) as exc:
        conftest.domain_range(text)
    message = str(exc.value)
    assert "\n" not in message and message.startswith(f"{DOMAINS_ENV}={text!r}: expected "
                                                      "START-END"), message


def test_leases_stay_inside_the_given_range(own_locks: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(DOMAINS_ENV, "41-43")
    leases = [conftest.DomainLease(start) for start in (0, 0, 5)]
    try:
        assert sorted(lease.domain_id for lease in leases) == [41, 42, 43]
        with pytest.raises(RuntimeError, match=f"ids 41..43 are in use .*{DOMAINS_ENV}"):
            conftest.DomainLease(0)
    finally:
        for lease in leases:
            lease.close()
    explicit = conftest.DomainLease(1, (60, 60))  # a range handed to it wins over the variable
    try:
        assert explicit.domain_id == 60
    finally:
        explicit.close()


@pytest.fixture
def narrow_range(own_locks: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(DOMAINS_ENV, "77-78")


def test_ros_env_leases_from_the_given_range(own_locks: Path, narrow_range: None,
                                             ros_env: dict[str, str]) -> None:
    assert ros_env["ROS_DOMAIN_ID"] in ("77", "78")
    assert (own_locks / f"{ros_env['ROS_DOMAIN_ID']}.lock").is_file()  # the fixture's lease
    assert os.environ["ROS_DOMAIN_ID"] == ros_env["ROS_DOMAIN_ID"]


def test_a_bad_range_stops_pytest_with_one_line_and_exit_2() -> None:
    env = {**os.environ, DOMAINS_ENV: "1-999"}
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          "--collect-only", "test/test_conftest_domains.py"], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=120)
    lines = [ln for ln in (out.stdout + out.stderr).splitlines() if ln.strip()]
    assert out.returncode == 2, out
    assert lines == [f"Exit: {DOMAINS_ENV}='1-999': expected START-END, ROS domain ids with "
                     "0 <= START <= END <= 101 (e.g. 20-29)"], lines
