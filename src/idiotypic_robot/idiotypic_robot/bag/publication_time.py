"""Log times in simulated time of publication, for recordings of a graph that runs on /clock.

A recorder stamping each message with its node clock on arrival gives, in a fast lockstep run,
log times that lag the messages' own stamps by up to a second and come in bursts, so a replay
by log time (Foxglove, `idiotypic bag play`) jumps. Every message also carries its DDS source
timestamp (the wall time it was published, from the one system clock all local processes
share), and so does each /clock message; the simulated time at which a message was published is
the value of the last /clock published before it.

`PublicationClock` holds messages until that /clock is known (a /clock published after the
message has arrived; /clock messages arrive in order) or for `hold_limit` wall seconds at most
(a graph that stopped publishing /clock), then hands them out in publication order with that
log time. Before the first /clock, messages take the first /clock's value. No ROS import.
"""

from __future__ import annotations

import bisect
import heapq
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

NS = 1_000_000_000
KEEP_NS = 10 * NS  # wall ns of /clock history kept for messages that arrive late


@dataclass(order=True)
class _Held:
    source_ns: int
    seq: int
    received: float = field(compare=False)
    item: Any = field(compare=False)


class PublicationClock:
    """Map publication (source) wall times to the simulated time then in force."""

    def __init__(self, hold_limit: float) -> None:
        self.hold_limit = hold_limit
        self._sources: list[int] = []  # wall ns each /clock was published, ascending
        self._values: list[int] = []  # its simulated time
        self._held: list[_Held] = []
        self._seq = 0

    @property
    def started(self) -> bool:
        return bool(self._values)

    def on_clock(self, source_ns: int, sim_ns: int) -> None:
        if self._sources and source_ns < self._sources[-1]:
            return  # a second /clock publisher out of step: keep the first one's order
        self._sources.append(source_ns)
        self._values.append(sim_ns)
        drop = bisect.bisect_left(self._sources, source_ns - KEEP_NS)
        if drop > len(self._sources) // 2:
            del self._sources[:drop], self._values[:drop]

    def sim_time(self, source_ns: int) -> int:
        """The simulated time of the last /clock published at or before `source_ns`."""
        i = bisect.bisect_right(self._sources, source_ns)
        return self._values[max(0, i - 1)]

    def hold(self, item: Any, source_ns: int, now: float) -> None:
        heapq.heappush(self._held, _Held(source_ns, self._seq, now, item))
        self._seq += 1

    def ready(self, now: float) -> Iterator[tuple[Any, int]]:
        """(item, log time) of the held messages whose /clock is known (or held too long),
        in publication order."""
        if not self._values:
            return
        while self._held:
            first = self._held[0]
            if first.source_ns >= self._sources[-1] and now - first.received < self.hold_limit:
                return
            heapq.heappop(self._held)
            yield first.item, self.sim_time(first.source_ns)

    def drain(self) -> Iterator[tuple[Any, int | None]]:
        """Everything still held, in publication order (log time None if no /clock came)."""
        while self._held:
            first = heapq.heappop(self._held)
            yield first.item, self.sim_time(first.source_ns) if self._values else None
