"""Stopping a long job (`experiment`, `calibrate`, `evolve`) by a signal, and saying what it kept.

Within `stop_signals()` SIGINT (Ctrl-C) and SIGTERM raise `Stopped` in the main thread, also
when the process was started with SIGINT ignored (a shell's background job: `cmd &`, `setsid
cmd &`, where a plain Python program would never see it). After the first of them both are
ignored, so the clean-up (terminating the workers, closing the stores) runs whole. Inside
`held()` a signal waits until the block is over: a record, a trial's verdict or a generation
and its outputs are written whole or not at all.

Pool workers never act on SIGINT (the parent decides, and terminates them): Ctrl-C signals the
whole foreground process group, workers included. `workers_deaf()` blocks SIGINT in the main
thread while a worker is started, so the worker begins with it blocked (the signal mask
survives fork and exec), and `ignore_interrupts()`, its initializer, then ignores it for good;
a SIGINT that reaches the parent meanwhile waits and is delivered at the end of the block.
"""

from __future__ import annotations

import contextlib
import signal
import sys
from collections.abc import Iterator
from typing import Any

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_MASKABLE = hasattr(signal, "pthread_sigmask")


class Stopped(KeyboardInterrupt):
    """The job was stopped by a signal (raised by the handler `stop_signals` installs)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


class _State:
    holding = 0  # depth of held() blocks
    pending: int | None = None  # a signal that arrived inside one


def _handler(signum: int, _frame: Any) -> None:
    for s in STOP_SIGNALS:  # once: the clean-up must not be interrupted
        signal.signal(s, signal.SIG_IGN)
    if _State.holding:
        _State.pending = signum
        return
    raise Stopped(signum)


@contextlib.contextmanager
def stop_signals() -> Iterator[None]:
    """Within the block SIGINT and SIGTERM raise Stopped; then the old handlers are back."""
    previous = {s: signal.signal(s, _handler) for s in STOP_SIGNALS}
    _State.holding, _State.pending = 0, None
    try:
        yield
    finally:
        for s, old in previous.items():
            signal.signal(s, old)
        _State.holding, _State.pending = 0, None


@contextlib.contextmanager
def held() -> Iterator[None]:
    """A stop signal arriving inside the block raises Stopped when the block is done."""
    _State.holding += 1
    try:
        yield
    finally:
        _State.holding -= 1
    if not _State.holding and _State.pending is not None:
        signum, _State.pending = _State.pending, None
        raise Stopped(signum)


@contextlib.contextmanager
def workers_deaf() -> Iterator[None]:
    """Start pool workers inside this block: they begin with SIGINT blocked."""
    if not _MASKABLE:
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def ignore_interrupts() -> None:
    """In a pool worker: ignore SIGINT (a pending one is dropped), then unblock it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if _MASKABLE:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def stopped_status(stop: KeyboardInterrupt, name: str, kept: str, resume: str) -> int:
    """Say in one line what a stopped job kept and how to go on; its exit status (128 +
    signal). `stop`: Stopped, or a plain KeyboardInterrupt (SIGINT)."""
    signum = stop.signum if isinstance(stop, Stopped) else int(signal.SIGINT)
    print(f"{name}: stopped by {signal.Signals(signum).name}: kept {kept}; workers stopped; "
          f"continue with {resume}", file=sys.stderr)
    return 128 + signum
