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
"""

from __future__ import annotations

import bisect
import heapq
from collections.abc import Callable, Iterable, Iterator

from idiotypic_robot.bag.reader_types import RawMessage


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
