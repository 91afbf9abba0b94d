"""The launcher's progress line: simulated time, real-time factor, room, doorways, stalls.

`Progress.update` takes the latest /run/status (any object with time, room, doorways_passed
and stalls) and the wall time. On a terminal it rewrites one line in place (through `show`,
which the process supervisor keeps below the nodes' log lines); otherwise it writes a plain
line (through `write`) each time the run has advanced `every` simulated seconds
(`progress_every` of config/params/graph.yaml, section idiotypic_launch). No ROS import.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

RATE_WINDOW = 5.0  # wall s of (wall, simulated) samples the real-time factor is taken over
REDRAW = 0.25  # wall s between redraws of the in-place line


def status_text(status: Any, rtf: float | None) -> str:
    """One line: `t = 12.0 s | x1.00 real time | room A | doorways 0 | stalls 0`."""
    factor = "x- real time" if rtf is None else f"x{rtf:.2f} real time"
    return (f"t = {float(status.time):.1f} s | {factor} | room {status.room or '-'} | "
            f"doorways {int(status.doorways_passed)} | stalls {int(status.stalls)}")


class Progress:
    def __init__(self, every: float, tty: bool, show: Callable[[str], None],
                 write: Callable[[str], None]) -> None:
        self.every = every
        self.tty = tty
        self.show = show
        self.write = write
        self._samples: deque[tuple[float, float]] = deque()
        self._last_status: Any = None
        self._next_line = every  # simulated s of the next plain line
        self._next_redraw = 0.0

    def rtf(self) -> float | None:
        """Simulated s per wall s over the last RATE_WINDOW wall seconds (None: too early)."""
        if len(self._samples) < 2:
            return None
        (w0, s0), (w1, s1) = self._samples[0], self._samples[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else None

    def update(self, status: Any, wall: float) -> None:
        if status is None:
            return
        if status is not self._last_status:
            self._last_status = status
            self._samples.append((wall, float(status.time)))
            while len(self._samples) > 2 and wall - self._samples[0][0] > RATE_WINDOW:
                self._samples.popleft()
        if self.tty:
            if wall >= self._next_redraw:
                self._next_redraw = wall + REDRAW
                self.show(status_text(status, self.rtf()))
        elif float(status.time) >= self._next_line:
            while self._next_line <= float(status.time):
                self._next_line += self.every
            self.write("[launch] " + status_text(status, self.rtf()))


def for_group(group: Any) -> Progress:
    """The progress line of a launch on a supervisor's stderr (cli/supervisor.ProcessGroup):
    in place on a terminal (its show_status), else as its log lines."""
    from idiotypic_robot.params.table import LAUNCH

    tty = bool(getattr(group.err, "isatty", lambda: False)())
    return Progress(LAUNCH.load()["progress_every"], tty, group.show_status,
                    lambda line: group.log(line, error=True))
