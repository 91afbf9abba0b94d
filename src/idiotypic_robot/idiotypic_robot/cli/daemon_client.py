"""Asking the graph daemon (nodes/graph_daemon.py) from `idiotypic topic` and `idiotypic
daemon`: no ROS here, one Unix socket per graph (topics/graph_cache.py).

`graph_view` is the topic tools' way in: the daemon's view once it may be trusted, or None
when the caller must discover afresh - no daemon (one is started for the next calls), a dead
one (a socket nobody listens on: a new one is started), or a stale one (no answer in time,
another protocol or another graph's key).
"""

from __future__ import annotations

import contextlib
import os
import socket
import stat
import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from idiotypic_robot.topics.graph_cache import (
    decode,
    encode,
    graph_key,
    same_key,
    socket_path,
)

CONNECT_TIMEOUT = 1.0  # wall s to connect to a daemon (a local socket: at once, or never)
ANSWER_MARGIN = 2.0  # wall s a daemon may take beyond the wait it was asked for
NO_DAEMON_ENV = "IDIOTYPIC_NO_DAEMON"  # set (non-empty): as --no-daemon on every call


def environment(env: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment a daemon of this process's graph runs with (discovery defaults)."""
    from idiotypic_robot.discovery import default_discovery_range

    out = dict(os.environ if env is None else env)
    default_discovery_range(out)
    return out


def _private_dir(path: Path) -> bool:
    """The runtime directory exists, is a directory of ours and nobody else's (0700)."""
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
        info = path.lstat()
    except OSError:
        return False
    return (stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid()
            and stat.S_IMODE(info.st_mode) & 0o077 == 0)


def ask(env: Mapping[str, str], message: Mapping[str, Any], timeout: float
        ) -> tuple[str, dict[str, Any] | None]:
    """("ok", reply), or ("absent" | "dead" | "stale", None): no socket, a socket nobody
    listens on, a daemon that did not answer in time or answered nonsense."""
    path = socket_path(env)
    if not path.exists():
        return "absent", None
    conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        conn.settimeout(CONNECT_TIMEOUT)
        try:
            conn.connect(str(path))
        except (ConnectionRefusedError, FileNotFoundError):
            return "dead", None
        except OSError:
            return "stale", None
        conn.settimeout(timeout)
        try:
            conn.sendall(encode(message))
            with conn.makefile("rb") as stream:
                line = stream.readline()
            reply = decode(line)
        except (OSError, ValueError):
            return "stale", None
    finally:
        conn.close()
    return ("ok", reply) if reply.get("ok") else ("stale", None)


def start(env: Mapping[str, str]) -> subprocess.Popen[bytes] | None:
    """Start the daemon of `env`'s graph in the background (its own session: a terminal's
    Ctrl-C does not reach it; it outlives this process). None if it cannot be."""
    from idiotypic_robot.cli.child_commands import child_environment

    path = socket_path(env)
    if not _private_dir(path.parent) or _held(path.with_suffix(".lock")):
        return None  # not ours to use, or a daemon holds the graph (running, or starting)
    argv = [sys.executable, "-m", "idiotypic_robot.nodes.graph_daemon", "--socket", str(path)]
    child_env = child_environment(argv, env)
    for name in ("IDIOTYPIC_TIMELINE", "IDIOTYPIC_START_GATE"):
        child_env.pop(name, None)
    try:
        with open(path.with_suffix(".log"), "ab") as log:
            return subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                                    env=child_env, start_new_session=True, close_fds=True)
    except OSError:
        return None


def _held(lock: Path) -> bool:
    """Whether a daemon holds this lock file (it does from its start to its exit)."""
    import fcntl

    try:
        with open(lock, "a") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False
    return False


def graph_view(quiet: float, max_wait: float, env: Mapping[str, str] | None = None,
               names: bool = True) -> tuple[dict[str, Any], bool] | None:
    """The daemon's view of this graph and whether it had settled, or None: discover afresh
    (a daemon is started meanwhile for the next calls when there was none or a dead one).
    `names` False: the answer prints no node names, so the daemon need not wait for them
    (an endpoint whose node is not named yet is then in the view as _NODE_NAME_UNKNOWN_)."""
    graph_env = environment(env)
    if graph_env.get(NO_DAEMON_ENV):
        return None
    state, reply = ask(graph_env, {"op": "graph", "quiet": quiet, "max_wait": max_wait,
                                   "names": names}, max_wait + ANSWER_MARGIN)
    if state == "ok" and reply is not None and same_key(reply, graph_key(graph_env)):
        return reply["view"], bool(reply.get("settled"))
    if state == "ok":  # another protocol: let it go and start ours
        ask(graph_env, {"op": "stop"}, ANSWER_MARGIN)
    if state in ("ok", "absent", "dead"):
        start(graph_env)
    return None


def status(env: Mapping[str, str] | None = None) -> dict[str, Any] | None:
    state, reply = ask(environment(env), {"op": "status"}, ANSWER_MARGIN)
    return reply if state == "ok" else None


def stop(env: Mapping[str, str] | None = None, timeout: float = 5.0) -> int | None:
    """Stop this graph's daemon; its pid, or None if none was running. Waits until its socket
    is gone (at most `timeout`)."""
    graph_env = environment(env)
    state, reply = ask(graph_env, {"op": "stop"}, ANSWER_MARGIN)
    if state != "ok" or reply is None:
        if state == "dead":  # a killed daemon's socket: nobody to stop, remove the file
            with contextlib.suppress(OSError):
                socket_path(graph_env).unlink()
        return None
    path, end = socket_path(graph_env), time.monotonic() + timeout
    while path.exists() and time.monotonic() < end:
        time.sleep(0.02)
    return int(reply.get("pid", 0))


def wait_until_up(env: Mapping[str, str] | None = None, timeout: float = 10.0
                  ) -> dict[str, Any] | None:
    """The daemon's status once it answers (None after `timeout`)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        reply = status(env)
        if reply is not None:
            return reply
        time.sleep(0.05)
    return None
