"""bag.pacing: publication-time order within a receive-time window, answers to wait for."""

from __future__ import annotations

from idiotypic_robot.bag.pacing import Pacer, reorder
from idiotypic_robot.bag.reader_types import RawMessage


def _msg(topic: str, log: int, pub: int) -> RawMessage:
    return RawMessage(topic, log, pub, b"", 0)


def test_reorder_restores_publication_order_within_the_window() -> None:
    # the recorder lagged: the scan of tick 2 was received before the stall flag of tick 1
    msgs = [_msg("/scan", 10, 100), _msg("/scan", 20, 200), _msg("/stall", 20, 150),
            _msg("/scan", 30, 300)]
    out = list(reorder(msgs, window_ns=15))
    assert [m.publish_time_ns for m in out] == [100, 150, 200, 300]


def test_reorder_lets_messages_go_once_the_window_has_passed() -> None:
    # the first scan left when the second (50 ns later, > the window) was read: the late flag
    # can only go before what is still held
    late = _msg("/stall", 100, 50)
    out = list(reorder([_msg("/scan", 0, 60), _msg("/scan", 50, 70), late], window_ns=10))
    assert [m.publish_time_ns for m in out] == [60, 50, 70]


def test_without_publication_times_the_receive_order_is_kept() -> None:
    msgs = [_msg("/a", t, 0) for t in (1, 2, 3)]
    assert [m.log_time_ns for m in reorder(msgs, window_ns=100)] == [1, 2, 3]


def test_pacer_counts_the_answers_recorded_before_a_message() -> None:
    pacer = Pacer([_msg("/arbiter/state", 5, t) for t in (250, 120)])
    assert [pacer.needed(_msg("/scan", 0, t)) for t in (100, 130, 260)] == [0, 1, 2]
