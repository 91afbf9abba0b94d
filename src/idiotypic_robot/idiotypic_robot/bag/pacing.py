"""Replay paced on a node's answers (`bag play --pace TOPIC`), no ROS.

A lockstep run's bag holds the sensors of tick k, then the arbiter's answer to them, then the
sensors of tick k + 1: the sim waited. Replayed by the clock alone, a node that falls behind
(a loaded machine) loses messages from its queue and the replay diverges. Paced replay keeps
the recorded causality instead: a message whose publication followed the n-th recorded
message of TOPIC is held until the live graph has published TOPIC n times.

Order comes from the messages' publication times (the DDS source timestamps the recorder
stores), which follow the sim's causality; the receive-time order of a bag can interleave
neighbouring ticks when the recorder lagged, so messages are re-sorted within a window of
receive time (`reorder`).

The player's own timing. Reading a bag parses a whole chunk at a time (about 20 s of a run:
measured 0.2-0.5 s on a loaded 2-core machine), so the messages are read on a thread of their
own, ahead of the one being played (`ReadAhead`), and that thread may hold the interpreter for
`SWITCH_INTERVAL` at most when the player wakes for a deadline. Python's cyclic garbage
collector (a full collection of the player's heap takes tens of ms) runs only in waits of at
least `GC_MIN_IDLE` before the next message (`collect_if_due`), on the objects made since
playing began (`quiet_interpreter` freezes the rest).
"""

from __future__ import annotations

import bisect
import contextlib
import gc
import heapq
import queue
import sys
import threading
from collections.abc import Callable, Iterable, Iterator

from idiotypic_robot.bag.reader_types import RawMessage

GC_MIN_IDLE = 0.02  # s to the next deadline at least, for a young-generation collection
SWITCH_INTERVAL = 0.0005  # s the reading thread may keep the interpreter from the player
READ_AHEAD = 4096  # messages read ahead of the one being played


def reorder(messages: Iterable[RawMessage], window_ns: int,
            key: Callable[[RawMessage], int] | None = None) -> Iterator[RawMessage]:
    """`messages` (file order) by publication time (or `key`), sorted within `window_ns` of
    log time: a message leaves once one logged more than `window_ns` later is read."""
    order = key or _order_key
    heap: list[tuple[int, int, RawMessage]] = []
    for index, msg in enumerate(messages):
        heapq.heappush(heap, (order(msg), index, msg))
        while heap and msg.log_time_ns - heap[0][2].log_time_ns > window_ns:
            yield heapq.heappop(heap)[2]
    while heap:
        yield heapq.heappop(heap)[2]


def _order_key(msg: RawMessage) -> int:
    # A bag written without source timestamps stores 0 (or the receive time): keep its order.
    return msg.publish_time_ns if msg.publish_time_ns > 0 else msg.log_time_ns


class Pacer:
    """How many answers must have come before a message may be published."""

    def __init__(self, recorded_answers: Iterable[RawMessage]) -> None:
        self.times = sorted(_order_key(m) for m in recorded_answers)

    def needed(self, msg: RawMessage) -> int:
        """Recorded answers published before `msg` was (the live count to wait for)."""
        return bisect.bisect_left(self.times, _order_key(msg))


@contextlib.contextmanager
def quiet_interpreter() -> Iterator[None]:
    """Everything made so far frozen, automatic collection off and a short switch interval
    between threads; restored on exit."""
    enabled, interval = gc.isenabled(), sys.getswitchinterval()
    gc.collect()
    gc.freeze()
    gc.disable()
    sys.setswitchinterval(SWITCH_INTERVAL)
    try:
        yield
    finally:
        sys.setswitchinterval(interval)
        gc.unfreeze()
        if enabled:
            gc.enable()


def collect_if_due(remaining: float) -> None:
    """The young generations' collection the interpreter would have run, if there is time."""
    if remaining > GC_MIN_IDLE and gc.get_count()[0] >= gc.get_threshold()[0]:
        gc.collect(1)


_END = object()


class ReadAhead:
    """`messages` read on a thread of its own, up to `depth` ahead of the consumer; iterate
    it once. An error of the reading (a damaged bag) is raised where the consumer reads."""

    def __init__(self, messages: Iterator[RawMessage], depth: int = READ_AHEAD) -> None:
        self._queue: queue.Queue[object] = queue.Queue(maxsize=depth)
        self._stop = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._fill, args=(messages,), daemon=True,
                                        name="bag-read-ahead")
        self._thread.start()

    def _put(self, item: object) -> bool:
        while not self._stop.is_set():
            try:
                self._queue.put(item, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def _fill(self, messages: Iterator[RawMessage]) -> None:
        try:
            for msg in messages:
                if not self._put(msg):
                    break
        except BaseException as exc:  # handed to the consumer
            self._error = exc
        finally:
            close = getattr(messages, "close", None)
            if close is not None:
                close()
            self._put(_END)

    def __iter__(self) -> Iterator[RawMessage]:
        while True:
            item = self._queue.get()
            if item is _END:
                if self._error is not None:
                    raise self._error
                return
            yield item  # type: ignore[misc]

    def __enter__(self) -> ReadAhead:
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
