"""Where a launch's wall time goes: a timeline of its processes (a developer aid).

With IDIOTYPIC_TIMELINE=FILE in the environment, every process of a launch (the launcher, its
domain look, each node) appends its events to FILE, one `clock pid who event` line each, on
one clock: CLOCK_BOOTTIME on Linux, the clock /proc/PID/stat counts a process's start on (so
"process start", taken from there, sits on the same axis as the events; 10 ms resolution),
else the monotonic clock. `idiotypic launch --timeline` sets FILE to a temporary file and
prints the timeline on stderr when it returns, as offsets from the launcher's start
(`render`). Without the variable `mark` costs one environment look-up.

No ROS here: the nodes, the launcher and the benchmarks all use it.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

TIMELINE_ENV = "IDIOTYPIC_TIMELINE"
START = "process start"  # the event each process's start (from /proc) is recorded under
_BOOTTIME: int | None = getattr(time, "CLOCK_BOOTTIME", None)  # Linux
_CLOCK = time.CLOCK_MONOTONIC if _BOOTTIME is None else _BOOTTIME


@dataclass(frozen=True)
class Event:
    at: float  # s on the timeline's clock
    pid: int
    who: str
    what: str


def now() -> float:
    return time.clock_gettime(_CLOCK)


def process_start(pid: int | None = None) -> float | None:
    """When process `pid` (default this one) started, on the timeline's clock (Linux only)."""
    if _BOOTTIME is None:
        return None
    try:
        stat = Path(f"/proc/{pid or os.getpid()}/stat").read_text()
    except OSError:
        return None
    fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) ": state is field 3
    return int(fields[19]) / os.sysconf("SC_CLK_TCK")  # field 22: starttime, clock ticks


def enabled() -> bool:
    return bool(os.environ.get(TIMELINE_ENV))


def mark(who: str, what: str, at: float | None = None) -> None:
    """Append one event of this process to the timeline file, if there is one."""
    path = os.environ.get(TIMELINE_ENV)
    if not path:
        return
    line = f"{now() if at is None else at:.6f}\t{os.getpid()}\t{who}\t{what}\n"
    with contextlib.suppress(OSError):  # a developer aid never fails the run
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o600)
        try:
            os.write(fd, line.encode())  # one short O_APPEND write: lines never interleave
        finally:
            os.close(fd)


def mark_start(who: str, what: str = "imports done") -> None:
    """This process's start (from /proc, the exec) and now, as `what`."""
    if not enabled():
        return
    start = process_start()
    if start is not None:
        mark(who, START, at=start)
    mark(who, what)


def parse(lines: Iterable[str]) -> list[Event]:
    """Events of timeline lines (malformed lines skipped), in time order."""
    out = []
    for line in lines:
        parts = line.rstrip("\n").split("\t", 3)
        if len(parts) != 4:
            continue
        try:
            out.append(Event(float(parts[0]), int(parts[1]), parts[2], parts[3]))
        except ValueError:
            continue
    return sorted(out, key=lambda e: e.at)


def read(path: str | Path) -> list[Event]:
    try:
        return parse(Path(path).read_text().splitlines())
    except OSError:
        return []


def render(events: Sequence[Event], origin: float | None = None) -> list[str]:
    """One line per event: offset from `origin` (default the first event), the gap since the
    previous event, who and what."""
    if not events:
        return ["timeline: no events"]
    zero = events[0].at if origin is None else origin
    width = max(len(e.who) for e in events)
    lines = [f"{'t (s)':>7} {'+ (s)':>6}  {'who':<{width}}  event"]
    previous = zero
    for e in events:
        lines.append(f"{e.at - zero:7.3f} {e.at - previous:6.3f}  {e.who:<{width}}  {e.what}")
        previous = e.at
    return lines


def print_file(path: str | Path, who: str) -> None:
    """The timeline in `path` on stderr, from the start of `who`'s process (the launcher)."""
    events = read(path)
    origin = next((e.at for e in events if e.who == who and e.what == START), None)
    print("\n".join(["timeline (seconds from the launcher's start):", *render(events, origin)]),
          file=sys.stderr, flush=True)
