"""Replay paced on a node's answers (`bag play --pace TOPIC`), no ROS.

A lockstep run's bag holds the sensors of tick k, then the arbiter's answer to them, then the
sensors of tick k + 1: the sim waited. Replayed by the clock alone, a node that falls behind
(a loaded machine) loses messages from its queue and the replay diverges. Paced replay keeps
the recorded causality instead: a message whose publication followed the n-th recorded
message of TOPIC is held until the live graph has published TOPIC n times.

Order comes from the messages' publication times (the DDS source timestamps the recorder
stores), which follow the sim's causality; the receive-time order of a bag can interleave
neighbouring ticks when the recorder lagged, so messages are re-sorted within a window of
receive time (`reorder`). A recorder can lag on one topic further than that window (its
queues hold 1000 messages a topic; a lockstep recording's /odom was seen written 4.1 s of run
time after later messages), and a message held for an answer would then wait for ever on
messages behind it in the file that the answer needs: while a message is held, later ones that
were recorded before the answers already given overtake it (`Overtaking`), each topic in its
own order.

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
from collections import deque
from collections.abc import Callable, Iterable, Iterator

from idiotypic_robot.bag.reader_types import RawMessage

GC_MIN_IDLE = 0.02  # s to the next deadline at least, for a young-generation collection
SWITCH_INTERVAL = 0.0005  # s the reading thread may keep the interpreter from the player
READ_AHEAD = 4096  # messages read ahead of the one being played
# Messages a held one may be overtaken from: more than a recorder's backlog (1000 a topic, 13
# topics of a lockstep run); read OVERTAKE_BATCH at a time once it has been held OVERTAKE_AFTER
# wall s (an answer normally comes within ms: the stream is read ahead only when it may not).
OVERTAKE_LIMIT = 16384
OVERTAKE_BATCH = 1024
OVERTAKE_AFTER = 0.05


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


class Overtaking:
    """`messages` in their order, but a message held for answers may be overtaken by later
    ones that were recorded before the answers the graph has given (`overtaking`): a topic's
    messages never overtake one another, nor the held message's topic."""

    def __init__(self, messages: Iterator[RawMessage], pacer: Pacer,
                 limit: int = OVERTAKE_LIMIT, batch: int = OVERTAKE_BATCH) -> None:
        self._source = messages
        self._pacer = pacer
        self._limit, self._batch = limit, batch
        self._buffer: deque[RawMessage] = deque()  # read past a held message, in order
        self._scanned = 0  # buffer entries already found not ready at `_answers`
        self._answers = -1
        self._blocked: set[str] = set()  # topics with a message in the scanned part
        self._exhausted = False

    def __iter__(self) -> Iterator[RawMessage]:
        return self

    def __next__(self) -> RawMessage:
        if self._buffer:
            self._scanned = max(0, self._scanned - 1)
            msg = self._buffer.popleft()
            if not self._scanned:
                self._blocked.clear()
            return msg
        return next(self._source)

    def overtaking(self, held: RawMessage, answers: int, read: bool = True
                   ) -> list[RawMessage]:
        """The messages after `held` that may go before it with `answers` answers given,
        taken out of the stream (in order) from what has been read past it; with `read`, up
        to `batch` more of the stream are read first."""
        for _ in range(self._batch if read else 0):
            if self._exhausted or len(self._buffer) >= self._limit:
                break
            try:
                self._buffer.append(next(self._source))
            except StopIteration:
                self._exhausted = True
        if answers != self._answers:  # what was not ready may be now
            self._answers, self._scanned = answers, 0
            self._blocked.clear()
        self._blocked.add(held.topic)
        buffer, ready = self._buffer, []
        unscanned = [buffer.pop() for _ in range(len(buffer) - self._scanned)]
        for msg in reversed(unscanned):
            if msg.topic not in self._blocked and self._pacer.needed(msg) <= answers:
                ready.append(msg)
            else:
                self._blocked.add(msg.topic)
                buffer.append(msg)
        self._scanned = len(buffer)
        return ready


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
