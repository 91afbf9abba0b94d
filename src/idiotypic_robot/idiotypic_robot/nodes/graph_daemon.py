"""The graph daemon: one hidden node that keeps a ROS graph between `idiotypic topic` calls,
as the ros2 daemon does (`python -m idiotypic_robot.nodes.graph_daemon --socket PATH`; the
topic tools start it, cli/daemon_client.py).

It joins the domain of its environment, holds the node `_idiotypic_topic_daemon_<pid>` (left
out of every answer, as each call's own node is) and serves requests on a Unix socket
(topics/graph_cache.py: key, paths, protocol). rclpy has no graph-event API, so the daemon
reads rmw's graph cache, which discovery updates as it happens, every POLL_S to note when the
graph last changed; a "graph" request is answered from that cache once the graph may be
trusted (graph_cache.Settling: up settle_time, unchanged for daemon_quiet, and that long
since the request came), waiting at most the request's max_wait. A request that prints no
node names (`"names": false`: topic list, info without -v, hz's look at the publishers' QoS)
waits only for the endpoints to be quiet, not for their nodes' names, which can come up to
Fast DDS's 1 s endpoint-discovery heartbeat later (docs/topics.md). It exits after
`daemon_idle_timeout` s without a request, on "stop", on SIGINT/SIGTERM, or when its socket
file is gone or replaced.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import select
import signal
import socket
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

from idiotypic_robot.argparsing import Parser
from idiotypic_robot.topics.graph_cache import (
    DAEMON_NODE,
    PROBE_PREFIX,
    PROTOCOL,
    Settling,
    decode,
    encode,
    graph_key,
)

POLL_S = 0.1  # wall s between looks at the graph cache (and at the socket file)
PENDING_POLL_S = 0.02  # the same while a request waits for the graph to be quiet
READ_TIMEOUT = 2.0  # wall s a client has to send its request line


def signature(node: Any) -> tuple[Any, ...]:
    """A cheap fingerprint of the graph: nodes, topics with types and endpoint counts."""
    nodes = tuple(sorted(n for n in node.get_node_names_and_namespaces()
                         if not n[0].startswith(PROBE_PREFIX)))
    topics = tuple((name, tuple(types), node.count_publishers(name),
                    node.count_subscribers(name))
                   for name, types in sorted(node.get_topic_names_and_types()))
    return nodes, topics


def view(node: Any) -> tuple[dict[str, Any], bool]:
    """The graph as graph_cache describes it, and whether every endpoint's node is named."""
    from idiotypic_robot.nodes.introspection import format_endpoint

    named = True
    topics = []
    for name, types in sorted(node.get_topic_names_and_types()):
        ends = []
        for info in (*node.get_publishers_info_by_topic(name),
                     *node.get_subscriptions_info_by_topic(name)):
            if info.node_name.startswith(PROBE_PREFIX):
                continue
            named = named and info.node_name != "_NODE_NAME_UNKNOWN_"
            ends.append({"kind": info.endpoint_type.name, "node": info.node_name,
                         "namespace": info.node_namespace,
                         "reliability": info.qos_profile.reliability.name,
                         "durability": info.qos_profile.durability.name,
                         "lines": format_endpoint(info)})
        ends.sort(key=lambda e: (e["kind"], e["node"], e["namespace"], e["lines"]))
        topics.append({"name": name, "types": list(types), "endpoints": ends})
    nodes = sorted([n, ns] for n, ns in node.get_node_names_and_namespaces()
                   if not n.startswith(PROBE_PREFIX))
    return {"nodes": nodes, "topics": topics}, named


class Daemon:
    def __init__(self, path: Path, idle_timeout: float, settle_time: float, quiet: float,
                 node: Any, server: socket.socket) -> None:
        self.path, self.idle_timeout, self.quiet = path, idle_timeout, quiet
        self.node, self.server = node, server
        self.key = graph_key(os.environ)
        now = time.monotonic()
        self.settling = Settling(now, settle_time)  # the whole graph, node names included
        self.endpoints = Settling(now, settle_time)  # topics, types and endpoint counts only
        self.last_request = now
        self.inode = path.stat().st_ino
        self.pending: list[tuple[socket.socket, dict[str, Any], float]] = []
        self.stopping = False
        self.served = 0  # graph requests answered

    def look(self) -> None:
        """Note a change of the graph (an endpoint whose node is not named yet counts as one
        when a request that needs names finds it, _answer_pending)."""
        seen, now = signature(self.node), time.monotonic()
        self.settling.observe(seen, now)
        self.endpoints.observe(seen[1], now)

    def serve(self) -> None:
        while not self.stopping:
            timeout = POLL_S
            if self.pending:  # a change is seen at the next look: look often meanwhile
                due = min(self._due(r) for _c, r, _d in self.pending)
                timeout = min(PENDING_POLL_S, max(0.0, due - time.monotonic()))
            readable, _, _ = select.select([self.server], [], [], timeout)
            if readable:
                self._accept()
            self.look()
            self._answer_pending()
            now = time.monotonic()
            if not self.pending and now - self.last_request >= self.idle_timeout:
                break
            if not self._socket_is_ours():
                break

    def _due(self, request: dict[str, float]) -> float:
        """When `request` may be answered: the graph settled (graph_cache.Settling) and quiet
        since the request came, too (a node that started or stopped just before the call may
        reach this graph a moment after it: discovery on a loaded machine). Node names count
        only for a request that prints them."""
        settling = self.settling if request["names"] else self.endpoints
        return max(settling.ready_at(request["quiet"]), request["at"] + request["quiet"])

    def _socket_is_ours(self) -> bool:
        try:
            return self.path.stat().st_ino == self.inode
        except OSError:
            return False

    def _accept(self) -> None:
        conn, _ = self.server.accept()
        conn.settimeout(READ_TIMEOUT)
        self.last_request = time.monotonic()
        try:
            request = decode(conn.makefile("rb").readline())
        except (OSError, ValueError):
            conn.close()
            return
        op = request.get("op")
        if op == "graph":
            deadline = time.monotonic() + float(request.get("max_wait", 10.0))
            quiet = float(request.get("quiet", self.quiet))
            names = bool(request.get("names", True))
            self.pending.append((conn, {"quiet": quiet, "at": time.monotonic(),
                                        "names": names}, deadline))
            return
        if op == "status":
            self._reply(conn, self.status())
        elif op == "stop":
            self._reply(conn, {"ok": True, "pid": os.getpid()})
            self.stopping = True
        else:
            self._reply(conn, {"ok": False, "error": f"unknown op {op!r}"})

    def _answer_pending(self) -> None:
        if not self.pending:
            return
        now = time.monotonic()
        still = []
        graph, named = None, True
        for conn, request, deadline in self.pending:
            ready = now >= self._due(request)
            if ready or now >= deadline:
                if graph is None:
                    graph, named = view(self.node)
                if ready and request["names"] and not named:  # a name comes after its
                    self.settling.observe(None, now, complete=False)  # endpoints: wait for it
                    ready = False
            if ready or now >= deadline:
                self.served += 1
                self._reply(conn, {**self.status(), "settled": ready, "view": graph})
            else:
                still.append((conn, request, deadline))
        self.pending = still

    def status(self) -> dict[str, Any]:
        now = time.monotonic()
        return {"ok": True, "protocol": PROTOCOL, "key": self.key, "pid": os.getpid(),
                "up": round(now - self.settling.started, 3),
                "unchanged_for": round(now - self.settling.changed_at, 3),
                "idle_timeout": self.idle_timeout,
                "idle_for": round(now - self.last_request, 3), "served": self.served,
                "trusted": self.settling.ready(now, 0.0)}

    @staticmethod
    def _reply(conn: socket.socket, message: dict[str, Any]) -> None:
        with contextlib.suppress(OSError):
            conn.sendall(encode(message))
        conn.close()

    def close(self) -> None:
        for conn, _request, _deadline in self.pending:
            self._reply(conn, {"ok": False, "error": "the daemon is stopping"})
        self.pending = []
        self.server.close()
        if self._socket_is_ours():
            with contextlib.suppress(OSError):
                self.path.unlink()


def bind(path: Path) -> tuple[socket.socket, IO[str]] | None:
    """The daemon's listening socket at `path` and its lock file (held while it lives), or
    None if another daemon holds the lock. A socket file nobody listens on (a killed
    daemon's) is replaced."""
    path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
    lock = open(path.with_suffix(".lock"), "w")  # noqa: SIM115 - held for the daemon's life
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        lock.close()
        return None
    with contextlib.suppress(FileNotFoundError):
        path.unlink()
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(str(path))
    os.chmod(path, 0o600)
    server.listen(64)
    return server, lock


def main(argv: Sequence[str] | None = None) -> int:
    from idiotypic_robot.discovery import default_discovery_range
    from idiotypic_robot.params import table

    values = table.TOPIC_TOOLS.load()
    parser = Parser(prog="python -m idiotypic_robot.nodes.graph_daemon",
                    description="Keep the ROS graph of this environment for idiotypic topic.")
    parser.add_argument("--socket", required=True, type=Path)
    parser.add_argument("--idle-timeout", type=float, default=values["daemon_idle_timeout"])
    args = parser.parse_args(argv)
    default_discovery_range()
    bound = bind(args.socket)
    if bound is None:
        return 0  # another daemon serves this graph
    server, _lock = bound
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(f"{DAEMON_NODE}{os.getpid()}", context=context,
                             enable_rosout=False, start_parameter_services=False)
    daemon = Daemon(args.socket, args.idle_timeout, values["settle_time"],
                    values["daemon_quiet"], node, server)
    for s in (signal.SIGINT, signal.SIGTERM):  # end the loop, leave the domain cleanly
        signal.signal(s, lambda _signum, _frame: setattr(daemon, "stopping", True))
    try:
        daemon.serve()
    finally:
        daemon.close()
        node.destroy_node()
        context.try_shutdown()
    return 0


if __name__ == "__main__":
    code = main()
    sys.stderr.flush()
    os._exit(code)  # the context is shut down: skip the middleware's slow teardown at exit
