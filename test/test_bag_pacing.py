"""bag.pacing: publication-time order within a receive-time window, answers to wait for, a
held message overtaken by what its answer needs."""

from __future__ import annotations

from idiotypic_robot.bag.pacing import Overtaking, Pacer, reorder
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


def _lagged_stream() -> tuple[Pacer, list[RawMessage]]:
    """Answer 1 (pub 150) needs tick 1's /scan and /odom; the recorder wrote /odom of tick 1
    (pub 110) after tick 2 (pub 200, needs answer 1)."""
    pacer = Pacer([_msg("/arbiter/state", 0, t) for t in (50, 150, 250)])
    return pacer, [_msg("/scan", 0, 100), _msg("/scan", 0, 200), _msg("/clock", 0, 210),
                   _msg("/odom", 0, 110), _msg("/odom", 0, 205)]


def test_a_held_message_is_overtaken_by_what_its_answer_needs() -> None:
    pacer, msgs = _lagged_stream()
    stream = Overtaking(iter(msgs), pacer, batch=8)
    assert next(stream).publish_time_ns == 100
    held = next(stream)  # /scan of tick 2: needs 2 answers, the graph has given 1
    assert pacer.needed(held) == 2
    early = stream.overtaking(held, answers=1)
    assert [(m.topic, m.publish_time_ns) for m in early] == [("/odom", 110)]
    assert stream.overtaking(held, answers=1) == []  # nothing else is ready
    # once answered, the rest follows in file order: nothing lost, nothing twice
    assert [m.publish_time_ns for m in stream] == [210, 205]


def test_a_topic_never_overtakes_itself_nor_the_held_topic() -> None:
    pacer = Pacer([_msg("/arbiter/state", 0, 150)])
    msgs = [_msg("/scan", 0, 200), _msg("/odom", 0, 300), _msg("/odom", 0, 100),
            _msg("/scan", 0, 120)]
    stream = Overtaking(iter(msgs), pacer, batch=8)
    held = next(stream)
    # /odom at 100 is ready but follows an /odom that is not; /scan at 120 is the held topic
    assert stream.overtaking(held, answers=0) == []
    assert [m.publish_time_ns for m in stream] == [300, 100, 120]


def test_overtaking_reads_at_most_the_limit_ahead() -> None:
    pacer = Pacer([_msg("/arbiter/state", 0, 150)])
    msgs = [_msg("/scan", 0, 200), *(_msg("/blobs", 0, 300 + i) for i in range(10)),
            _msg("/odom", 0, 100)]
    stream = Overtaking(iter(msgs), pacer, limit=4, batch=8)
    held = next(stream)
    assert stream.overtaking(held, answers=0) == []  # /odom is beyond the limit
    assert [m.topic for m in stream][-1] == "/odom"


# ---- bag.publication_time: log time = simulated time at publication ---------------------------

def _clock_cdr(ns: int) -> bytes:
    import struct

    return b"\x00\x01\x00\x00" + struct.pack("<iI", *divmod(ns, 1_000_000_000))


def test_clock_cdr_is_read() -> None:
    from idiotypic_robot.topics.clock import cdr_stamp_ns

    assert cdr_stamp_ns(_clock_cdr(12_300_000_001)) == 12_300_000_001


def test_messages_take_the_clock_in_force_when_they_were_published() -> None:
    from idiotypic_robot.bag.publication_time import PublicationClock

    pc = PublicationClock(hold_limit=0.5)
    pc.hold("world", source_ns=50, now=0.0)  # before any /clock: the first one's time
    assert list(pc.ready(0.0)) == []
    pc.on_clock(100, 1_000)
    pc.hold("clock 1", 100, 0.0)
    pc.hold("scan 1", 120, 0.0)
    pc.hold("state 1", 180, 0.0)  # the arbiter's answer, another process, same tick
    assert list(pc.ready(0.0)) == [("world", 1_000)]  # the rest wait for the next /clock
    pc.on_clock(200, 1_100)
    pc.hold("clock 2", 200, 0.0)
    pc.hold("odom 1", 110, 0.0)  # arrived late: still in its own tick, in publication order
    assert list(pc.ready(0.0)) == [("clock 1", 1_000), ("odom 1", 1_000), ("scan 1", 1_000),
                                   ("state 1", 1_000)]
    pc.hold("scan 2", 230, 0.0)
    assert list(pc.ready(0.4)) == []
    assert list(pc.ready(0.6)) == [("clock 2", 1_100), ("scan 2", 1_100)]  # held too long
    pc.hold("last", 300, 1.0)
    assert list(pc.drain()) == [("last", 1_100)]


def test_without_any_clock_drain_gives_no_time() -> None:
    from idiotypic_robot.bag.publication_time import PublicationClock

    pc = PublicationClock(hold_limit=0.5)
    pc.hold("a", 10, 0.0)
    assert list(pc.ready(5.0)) == [] and list(pc.drain()) == [("a", None)]


def test_reorder_by_log_time() -> None:
    # a message the recorder took late was written after later ones
    msgs = [_msg("/odom", 100, 0), _msg("/antigens", 90, 0), _msg("/odom", 200, 0)]
    out = list(reorder(msgs, window_ns=50, key=lambda m: m.log_time_ns))
    assert [m.log_time_ns for m in out] == [90, 100, 200]
