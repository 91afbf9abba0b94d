"""`idiotypic topic hz`'s report each second (`RateStats.report`, no ROS graph): the rate
while messages arrive, "no new messages" once they stop, as `ros2 topic hz` says it."""

from __future__ import annotations

import subprocess
import sys

from idiotypic_robot.cli import topic
from idiotypic_robot.cli.topic import RateStats

NO_NEW_MESSAGES = "no new messages"  # ros2 topic hz's words


def _arrivals(stats: RateStats, start: float, n: int, period: float = 0.1) -> float:
    for i in range(n):
        stats.add(start + i * period)
    return start + n * period


def test_a_topic_that_stops_reports_no_new_messages_not_its_old_rate() -> None:
    stats = RateStats(window=10000)
    assert stats.report() is None  # nothing yet: nothing printed
    stats.add(0.0)
    assert stats.report() is None  # one arrival, no interval yet
    t = _arrivals(stats, 0.1, 10)  # 10 Hz
    first = stats.report()
    assert first is not None and first.startswith("average rate: 10.000"), first
    assert "window: 10" in first
    # The publisher is gone: every later report says so instead of repeating 10.000.
    assert [stats.report() for _ in range(3)] == [NO_NEW_MESSAGES] * 3
    _arrivals(stats, t, 5)  # it comes back
    again = stats.report()
    assert again is not None and again.startswith("average rate:") and "window: 15" in again
    assert stats.report() == NO_NEW_MESSAGES
    assert topic.NO_NEW_MESSAGES == NO_NEW_MESSAGES  # also the words of a run with none


def test_a_single_new_message_gives_the_statistics_again() -> None:
    stats = RateStats(window=3)
    t = _arrivals(stats, 0.0, 4, period=0.5)
    assert stats.report() == stats.line()
    stats.add(t)
    line = stats.report()
    assert line is not None and line.startswith("average rate: 2.000") and "window: 3" in line


def test_the_report_logic_imports_no_ros() -> None:
    code = "import sys, idiotypic_robot.cli.topic; print(sorted(m for m in sys.modules " \
           "if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py', 'rmw')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=60).stdout.strip()
    assert out == "[]", out
