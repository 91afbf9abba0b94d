"""A general process supervisor: run ROS nodes (or any commands) as one group of OS processes.

`ProcessGroup` starts each process, prefixes every line of its stdout/stderr with `[name]`,
forwards Ctrl-C/SIGTERM, and when a process dies unexpectedly stops the others and reports
which one died; `run_group` is start-wait-stop in one call. A node's command line and
environment come from cli/child_commands.py (`node_command`, `child_environment`).
`idiotypic launch` (cli/launch.py) starts the node graph through it; the graph tests and
benchmarks use it too.
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import IO, Any

from idiotypic_robot.cli.child_commands import child_environment
from idiotypic_robot.lifetime import GATE_STDIN, PARENT_ENV, START_GATE_ENV, die_with_parent


@dataclass(frozen=True)
class ProcessSpec:
    """One child: the name its log lines carry and the command that starts it."""

    name: str
    argv: Sequence[str]
    env: Mapping[str, str] = field(default_factory=dict)  # added to the group's environment
    ends_run: bool = False  # exiting with status 0 ends the group normally (not a failure)


@dataclass
class Outcome:
    """How a group ended; `exit_status()` maps it to the launcher's exit status."""

    reason: str  # "finished" | "died" | "signal" | "timeout" | "condition"
    node: str | None = None  # the child that died or finished
    returncode: int | None = None
    signum: int | None = None
    returncodes: dict[str, int | None] = field(default_factory=dict)

    def exit_status(self) -> int:
        if self.reason == "died":
            return 1
        if self.reason == "signal":
            return 128 + (self.signum or signal.SIGINT)
        if self.reason == "timeout":
            return 3
        return 0

    def describe(self) -> str:
        if self.reason == "died":
            return f"node '{self.node}' died ({describe_returncode(self.returncode)})"
        if self.reason == "signal":
            name = signal.Signals(self.signum).name if self.signum else "signal"
            return f"stopped by {name}"
        if self.reason == "timeout":
            return "timed out"
        if self.reason == "finished":
            return f"node '{self.node}' finished"
        return "run complete"


def describe_returncode(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


EXIT_SLICE_S = 0.1  # wall s wait_exits waits at most between looks at `stop_early`


def wait_exits(procs: Sequence[subprocess.Popen], timeout: float,
               stop_early: Callable[[], bool] = lambda: False) -> list[subprocess.Popen]:
    """Wait until every process has exited, `timeout` wall s have passed or `stop_early()`
    says so; the processes still running. Woken by each exit itself (a Linux pidfd per
    process), not by polling: Popen.wait(timeout) sleeps up to 50 ms between looks."""
    deadline = time.monotonic() + timeout
    live = [p for p in procs if p.poll() is None]
    fds: dict[int, int] = {}
    try:
        with contextlib.suppress(AttributeError, OSError):  # no pidfd: short sleeps instead
            for p in live:
                fds[p.pid] = os.pidfd_open(p.pid)
        while live and not stop_early():
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                break
            if all(p.pid in fds for p in live):
                select.select([fds[p.pid] for p in live], [], [], min(remaining, EXIT_SLICE_S))
            else:
                time.sleep(min(remaining, 0.005))
            live = [p for p in live if p.poll() is None]
    finally:
        for fd in fds.values():
            os.close(fd)
    return live


def _die_with_parent() -> None:
    """In the child before exec: get SIGTERM if the launcher dies (Linux), own group."""
    os.setpgid(0, 0)  # a terminal's Ctrl-C reaches only the launcher, which forwards it once
    die_with_parent(watchdog=False)


class ProcessGroup:
    """Start, watch, and stop a set of child processes with prefixed log lines.

    Use as a context manager (stops everything on exit) or call `start`, `wait`, `stop`.
    Children run in their own process group so a terminal's Ctrl-C is forwarded exactly once.
    """

    def __init__(
        self,
        specs: Sequence[ProcessSpec],
        *,
        env: Mapping[str, str] | None = None,
        stdout: IO[str] | None = None,
        stderr: IO[str] | None = None,
        stop_timeout: float = 5.0,
        poll_interval: float = 0.02,
        gated: bool = False,
    ) -> None:
        """`gated`: the children wait at their start gate (lifetime.wait_for_start) until
        `release()` (or `call_off()`)."""
        names = [s.name for s in specs]
        if len(set(names)) != len(names):
            raise ValueError(f"process names must be unique: {names}")
        self.specs = list(specs)
        self.base_env = env
        self.out = stdout or sys.stdout
        self.err = stderr or sys.stderr
        self.stop_timeout = stop_timeout
        self.poll_interval = poll_interval
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        self._readers: list[threading.Thread] = []
        self._write_lock = threading.Lock()
        self._signal: int | None = None
        self._escalate = False
        self.gated = gated
        self._status = ""  # a line kept below the output on a terminal stderr (show_status)

    # -- output ---------------------------------------------------------------------------

    def log(self, line: str, *, error: bool = False) -> None:
        """A line of the launcher's own, written under the same lock as the children's."""
        self._write(self.err if error else self.out, line.rstrip("\n"))

    def _write(self, stream: IO[str], text: str) -> None:
        with self._write_lock:
            if self._status:  # clear the status line, write, draw it again below
                self.err.write("\r\x1b[K")
                self.err.flush()
            stream.write(text + "\n")
            stream.flush()
            if self._status:
                self.err.write(self._status)
                self.err.flush()

    def show_status(self, text: str) -> None:
        """Show `text` as a status line rewritten in place at the bottom of a terminal's
        stderr, below every log line ('' ends it with a newline). Only for a terminal."""
        with self._write_lock:
            if text:
                self.err.write("\r" + text + "\x1b[K")
            elif self._status:
                self.err.write("\n")
            self.err.flush()
            self._status = text

    def _pump(self, name: str, pipe: IO[bytes], stream: IO[str]) -> None:
        prefix = f"[{name}] "
        with pipe:
            for raw in iter(pipe.readline, b""):
                self._write(stream, prefix + raw.decode(errors="replace").rstrip("\r\n"))

    # -- life cycle -------------------------------------------------------------------------

    def start(self) -> None:
        """Start every child, then the threads that read their output.

        Ungated children are armed to die with this process before exec (preexec_fn), so
        they are all forked before any reader thread exists (preexec_fn is only safe without
        threads); the pipes buffer early output meanwhile. Gated children (project processes:
        the gate is lifetime's) arm themselves (lifetime.PARENT_ENV) and get their own
        process group from the kernel, so no code runs between fork and exec: this process
        may have threads (a launcher's look at its ROS domain) when it starts them.
        """
        try:
            for spec in self.specs:
                env = child_environment(spec.argv, self.base_env, spec.env)
                if self.gated:
                    env[START_GATE_ENV] = GATE_STDIN
                    env[PARENT_ENV] = str(os.getpid())
                lifetime: dict[str, Any] = {"process_group": 0} if self.gated else \
                    {"preexec_fn": _die_with_parent}  # safe: no reader threads yet
                try:
                    self.procs[spec.name] = subprocess.Popen(
                        list(spec.argv),
                        stdin=subprocess.PIPE if self.gated else subprocess.DEVNULL,
                        stdout=subprocess.PIPE,
                        stderr=subprocess.PIPE,
                        env=env,
                        **lifetime,
                    )
                except OSError as exc:
                    from idiotypic_robot.errors import InputError

                    raise InputError(
                        f"cannot start {spec.name} ({spec.argv[0]}): {exc.strerror}"
                    ) from None
        except BaseException:
            self.stop()
            raise
        for name, proc in self.procs.items():
            for pipe, stream in ((proc.stdout, self.out), (proc.stderr, self.err)):
                assert pipe is not None
                thread = threading.Thread(
                    target=self._pump, args=(name, pipe, stream), daemon=True,
                    name=f"log-{name}",
                )
                thread.start()
                self._readers.append(thread)

    def release(self) -> None:
        """Gated children: go (each may now initialise ROS and join its domain)."""
        self._close_gates(b"go\n")

    def call_off(self, grace: float = 2.0) -> None:
        """Gated children: the start is called off. None has made anything of the graph
        (none was released): each ends at its gate (a node leaves the domain it joined as a
        hidden placeholder, nodes/common.run_node); one still there after `grace` is killed.
        Nothing is printed."""
        self._close_gates(b"")
        deadline = time.monotonic() + grace
        for proc in self.procs.values():
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        for proc in self.procs.values():
            if proc.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    proc.kill()
        for proc in self.procs.values():
            proc.wait()
        for thread in self._readers:
            thread.join(timeout=2.0)

    def _close_gates(self, line: bytes) -> None:
        for proc in self.procs.values():
            if proc.stdin is None:
                continue
            with contextlib.suppress(OSError):  # a child that already ended
                if line:
                    proc.stdin.write(line)
                proc.stdin.close()

    def returncodes(self) -> dict[str, int | None]:
        return {name: proc.poll() for name, proc in self.procs.items()}

    def _on_signal(self, signum: int, _frame: Any) -> None:
        if self._signal is None:
            self._signal = signum
        else:  # a second Ctrl-C while stopping: stop waiting politely, kill
            self._escalate = True

    def wait(
        self,
        until: Callable[[], bool] | None = None,
        timeout: float | None = None,
    ) -> Outcome:
        """Block until a child ends, `until()` is true, a signal arrives, or `timeout`.

        `until` is called every poll interval (it may spin a ROS node). Signals SIGINT and
        SIGTERM are caught while waiting (main thread only) and end the wait.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        handlers: dict[int, Any] = {}
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                handlers[s] = signal.signal(s, self._on_signal)
        try:
            while True:
                if self._signal is not None:
                    return Outcome("signal", signum=self._signal, returncodes=self.returncodes())
                for spec in self.specs:
                    code = self.procs[spec.name].poll()
                    if code is None:
                        continue
                    if code == 0 and spec.ends_run:
                        return Outcome("finished", spec.name, code, returncodes=self.returncodes())
                    return Outcome("died", spec.name, code, returncodes=self.returncodes())
                if until is not None and until():
                    return Outcome("condition", returncodes=self.returncodes())
                if deadline is not None and time.monotonic() >= deadline:
                    return Outcome("timeout", returncodes=self.returncodes())
                time.sleep(self.poll_interval)  # with or without `until`: never spin
        finally:
            for s, h in handlers.items():
                signal.signal(s, h)

    def stop(self) -> dict[str, int | None]:
        """SIGINT every live child; SIGTERM, then SIGKILL, those that outlast stop_timeout.

        A second Ctrl-C/SIGTERM to the launcher while stopping goes straight to SIGKILL.
        Gated children not released yet are called off first (they end at their gate).
        """
        self._close_gates(b"")
        handlers: dict[int, Any] = {}
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                handlers[s] = signal.signal(s, self._on_signal)
        if self._signal is not None:
            self._escalate = False  # the signal that started the stop does not count
        try:
            live = [p for p in self.procs.values() if p.poll() is None]
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
                if self._escalate and sig != signal.SIGKILL:
                    continue
                for proc in live:
                    with contextlib.suppress(ProcessLookupError):
                        proc.send_signal(sig)
                wait_for = self.stop_timeout if sig != signal.SIGKILL else 5.0
                live = wait_exits(live, wait_for, lambda sig=sig: self._escalate
                                  and sig != signal.SIGKILL)
                if not live:
                    break
                if sig == signal.SIGINT and not self._escalate:
                    names = [n for n, p in self.procs.items() if p in live]
                    self.log(f"[launch] {', '.join(names)} still running after SIGINT; "
                             "sending SIGTERM", error=True)
            for thread in self._readers:
                thread.join(timeout=2.0)
        finally:
            for s, h in handlers.items():
                signal.signal(s, h)
        return self.returncodes()

    def __enter__(self) -> ProcessGroup:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def run_group(
    specs: Sequence[ProcessSpec],
    *,
    until: Callable[[], bool] | None = None,
    timeout: float | None = None,
    env: Mapping[str, str] | None = None,
    stop_timeout: float = 5.0,
) -> Outcome:
    """Start `specs`, wait, stop them all, report a dead node on stderr; the Outcome."""
    group = ProcessGroup(specs, env=env, stop_timeout=stop_timeout)
    with group:
        outcome = group.wait(until=until, timeout=timeout)
        if outcome.reason == "died":
            group.log(f"[launch] {outcome.describe()}; stopping the other nodes", error=True)
    outcome.returncodes = group.returncodes()
    return outcome


# --------------------------------------------------------------------------------------------
# The sub-command
# --------------------------------------------------------------------------------------------
