"""Lockstep flow control, its plain parts by hand-made values: the sim's Pacer (how far ahead
of its slowest paced reader a tick may be, and the line that names a reader that never caught
up), the pace_topics parser, and the recorder tap's progress reports (one per
progress_period of /clock taken), and the periodic jobs of the recorder's loop. The whole
graph under a paused recorder is in test_launch_reliability.py."""

from __future__ import annotations

import struct
import time
from pathlib import Path
from typing import Any

import pytest

from idiotypic_robot.bag.qos import default_profile
from idiotypic_robot.bag.tap import Recorder, RecorderOptions
from idiotypic_robot.bag.writer import BagWriter
from idiotypic_robot.errors import InputError
from idiotypic_robot.nodes.sim_support import Pacer, parse_pace_topics

S = 1_000_000_000
REC, FOX = "/launch/_progress/recorder_node", "/launch/_progress/foxglove_node"


def test_a_tick_waits_only_when_the_slowest_reader_is_more_than_the_window_behind() -> None:
    pacer = Pacer([REC, FOX], window_ns=5 * S)
    assert pacer.behind(5 * S) == ""  # nothing said yet counts as time 0
    assert pacer.behind(5 * S + 1) == REC  # the first of those that said nothing
    pacer.on_progress(REC, 9 * S)
    assert pacer.behind(6 * S) == FOX  # now the bridge is the slowest
    pacer.on_progress(FOX, 8 * S)
    assert pacer.behind(13 * S) == ""
    assert pacer.behind(13 * S + 1) == FOX
    pacer.on_progress(FOX, 2 * S)  # a late (reordered) report never moves it back
    assert pacer.taken[FOX] == 8 * S


def test_no_paced_reader_never_waits() -> None:
    assert Pacer([], window_ns=S).behind(10**15) == ""


def test_the_line_of_a_reader_that_never_caught_up_names_it() -> None:
    pacer = Pacer([REC], window_ns=5 * S)
    pacer.on_progress(REC, 31 * S)
    line = pacer.message(REC, 37 * S, 3.0, lambda _t: ["recorder_node"])
    assert line == ("lockstep paced: recorder_node has taken /clock up to 31.0 s, the sim is at "
                    "37.0 s (pace_window 5.0 s) and it did not catch up within sync_timeout = "
                    "3.0 s")
    silent = Pacer([FOX], window_ns=5 * S).message(FOX, 6 * S, 3.0, lambda _t: [])
    assert f"the reader on {FOX} has said nothing" in silent


def test_pace_topics_parse_and_a_relative_name_is_refused() -> None:
    assert parse_pace_topics("") == []
    assert parse_pace_topics(f" {REC} , {FOX},") == [REC, FOX]
    with pytest.raises(InputError, match="parameter 'pace_topics': 'rec' is not a topic name"):
        parse_pace_topics("rec")


class _Clock:
    def now(self) -> Any:
        return type("Now", (), {"nanoseconds": 0})()


class _Node:
    """What the tap asks of its node, no ROS."""

    def get_clock(self) -> _Clock:
        return _Clock()

    def has_parameter(self, _name: str) -> bool:
        return False


def _clock(ns: int) -> bytes:
    return b"\x00\x01\x00\x00" + struct.pack("<iI", *divmod(ns, S))


def test_the_tap_reports_its_progress_once_per_period_of_clock_taken(tmp_path: Path) -> None:
    tap = Recorder(_Node(), BagWriter(tmp_path / "p.mcap"),
                   RecorderOptions(tf_from_odom=False, progress_period=1.0))
    tap.writer.add_topic("/clock", "rosgraph_msgs/msg/Clock", [default_profile(10)])
    tap.received["/clock"] = 0
    reports: list[int] = []
    tap.on_progress = reports.append
    for tick in range(10, 36):  # 1.0 s .. 3.5 s at 10 Hz
        tap.on_message("/clock", _clock(tick * S // 10), 0)
    assert reports == [1 * S, 2 * S, 3 * S]
    tap.close()
    assert tap.writer.message_count == 26  # reporting takes nothing from the recording


def test_periodic_jobs_run_when_due_and_say_when_the_next_is() -> None:
    """graph.Periodic, which the recorder's loop runs its discovery, flush and ready check
    from: a job runs once its period has passed, not before; a cancelled one never again."""
    from idiotypic_robot.nodes.graph import Periodic

    calls: list[str] = []
    jobs = Periodic()
    jobs.add(0.05, lambda: calls.append("fast"))

    def slow() -> None:
        calls.append("slow")

    jobs.add(0.2, slow)
    wait = jobs.run_due()
    assert calls == [] and 0.0 < wait <= 0.05
    time.sleep(0.06)
    assert jobs.run_due() <= 0.05 and calls == ["fast"]
    time.sleep(0.16)
    jobs.run_due()
    assert calls.count("slow") == 1 and calls.count("fast") == 2
    jobs.cancel(slow)
    time.sleep(0.21)
    jobs.run_due()
    assert calls.count("slow") == 1 and calls.count("fast") == 3


def test_lockstep_sync_waits_at_arbitrations_and_for_the_last_learning_point() -> None:
    """LockstepSync (sim_node's lockstep bookkeeping): the sim stands still at an arbitration
    point until its answer, runs on after a learning point, takes an early arbitration answer
    without waiting, and at the run's end waits for a learning answer still to come."""
    from idiotypic_robot.nodes.sim_support import LockstepSync

    sync = LockstepSync(sync_timeout=3.0)
    assert sync.published((0, 0), learning=False) and sync.waiting == (0, 0)
    assert 2.0 < sync.deadline - time.monotonic() <= 3.0
    assert not sync.answered((7, 0), learning=False)  # not the one waited for: kept as early
    assert sync.answered((0, 0), learning=False) and sync.waiting is None
    assert not sync.published((0, 1), learning=True) and sync.waiting is None  # runs on
    assert not sync.answered((0, 1), learning=True) and sync.learning is None
    assert not sync.ended()  # every learning point answered: no wait at the end
    assert not sync.published((7, 0), learning=False)  # answered early: no wait
    assert not sync.published((7, 1), learning=True)
    assert sync.ended() and sync.finishing and sync.waiting == (7, 1)
    assert sync.answered((7, 1), learning=True) and sync.waiting is None
