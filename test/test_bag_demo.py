"""`idiotypic demo` (the `make demo` job), shortened with --timeout: all three steps run."""

from __future__ import annotations

from pathlib import Path

import pytest

from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.cli.main import main


def test_demo_explains_runs_records_and_shows_the_bag(
    ros_env: dict[str, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bags = tmp_path / "bags"
    assert main(["demo", "--timeout", "20", "--bags", str(bags)]) == 0
    out = capsys.readouterr().out
    # 1. the SPEC worked example: S2 with antigens 1, 3, 5
    assert "system S2, presenting [1, 3, 5]" in out and "<- WINNER" in out
    # 2. the graph run's human summary (not JSON)
    assert "S3 in maze: NOT finished (timeout) at t = 20.0 s" in out
    # 3. bag info of the recording the demo made
    recorded = list(bags.glob("demo-*.mcap"))
    assert len(recorded) == 1
    assert f"Files:             {recorded[0]}" in out and "Profile:           ros2" in out
    with BagReader(recorded[0]) as reader:
        info = reader.info()
    assert info.recovery.complete and info.topics["/scan"].count == 200


def test_demo_rejects_a_bad_timeout(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--timeout", "-1", "--no-record"]) == 2
    assert "--timeout" in capsys.readouterr().err
