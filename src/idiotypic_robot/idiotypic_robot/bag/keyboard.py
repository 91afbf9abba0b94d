"""Single keys from a terminal while a bag plays (`bag play`: space pauses and resumes)."""

from __future__ import annotations

import os
import select
import sys
from typing import Any


class Keyboard:
    """Non-blocking single-key reads from a terminal stdin (cbreak mode, restored on exit)."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self._saved: Any = None

    def __enter__(self) -> Keyboard:
        if self.enabled:
            import termios
            import tty

            fd = sys.stdin.fileno()
            self._saved = termios.tcgetattr(fd)
            tty.setcbreak(fd)
        return self

    def key(self) -> str | None:
        if not self.enabled:
            return None
        ready, _, _ = select.select([sys.stdin], [], [], 0)
        return os.read(sys.stdin.fileno(), 1).decode(errors="ignore") if ready else None

    def __exit__(self, *exc: object) -> None:
        if self._saved is not None:
            import termios

            termios.tcsetattr(sys.stdin.fileno(), termios.TCSADRAIN, self._saved)
