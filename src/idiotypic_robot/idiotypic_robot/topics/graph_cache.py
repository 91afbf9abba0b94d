"""The graph daemon's plain part (no ROS): which daemon serves which graph, where it listens,
what it says, when its graph may be trusted, and the topic tools' answers from what it holds.

One daemon per graph a process can see: its key is the ROS domain, the discovery range and
whatever else decides discovery (static peers, the Fast DDS profile, the rmw), so a daemon is
never shared across domains. It listens on a Unix socket in a per-user runtime directory
(mode 0700). The protocol is one JSON object per line each way: a request {"op": "graph" |
"status" | "stop", ...} and its reply {"ok": true, ...} or {"ok": false, "error": ...}; a
"graph" request has "quiet", "max_wait" and "names" (whether the answer prints node names,
so the daemon must wait for them too; true if absent).

A view is what `idiotypic topic list|info` need, as JSON: {"nodes": [[name, namespace]],
"topics": [{"name", "types", "endpoints": [{"kind", "node", "namespace", "reliability",
"durability", "lines"}]}]}, `lines` being the endpoint as `topic info -v` prints it.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

PROTOCOL = 1  # a daemon answering another protocol is stale: the caller discovers afresh
PROBE_PREFIX = "_idiotypic_topic_"  # the topic tools' own nodes (each call's and the daemon's)
DAEMON_NODE = f"{PROBE_PREFIX}daemon_"  # + its pid
# What else decides which participants a process discovers (with the domain and the range).
DISCOVERY_SETTINGS = ("ROS_STATIC_PEERS", "ROS_LOCALHOST_ONLY", "RMW_IMPLEMENTATION",
                      "FASTRTPS_DEFAULT_PROFILES_FILE", "ROS_DISCOVERY_SERVER")
RUNTIME_ENV = "IDIOTYPIC_RUNTIME_DIR"  # overrides the runtime directory (tests)
# The longest path a Unix socket can bind to (sockaddr_un.sun_path holds 108 bytes with its NUL).
SOCKET_PATH_MAX = 107


def graph_key(env: Mapping[str, str]) -> dict[str, str]:
    """What identifies the graph a process with environment `env` sees."""
    return {"domain": str(int(env.get("ROS_DOMAIN_ID", "") or 0)),
            "range": env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "") or "SYSTEM_DEFAULT",
            **{name: env.get(name, "") for name in DISCOVERY_SETTINGS}}


def key_name(key: Mapping[str, str]) -> str:
    """The daemon's file name stem: domain, range and a digest of the rest."""
    rest = json.dumps({k: v for k, v in sorted(key.items()) if k not in ("domain", "range")})
    digest = hashlib.sha256(rest.encode()).hexdigest()[:10]
    return f"graph-d{key['domain']}-{key['range'].lower()}-{digest}"


def runtime_dir(env: Mapping[str, str]) -> Path:
    """The per-user directory the daemons' sockets live in: $IDIOTYPIC_RUNTIME_DIR, else
    $XDG_RUNTIME_DIR/idiotypic, else <tmp>/idiotypic-<uid>."""
    if env.get(RUNTIME_ENV):
        return Path(env[RUNTIME_ENV])
    if env.get("XDG_RUNTIME_DIR"):
        return Path(env["XDG_RUNTIME_DIR"]) / "idiotypic"
    return Path(tempfile.gettempdir()) / f"idiotypic-{os.getuid()}"


def socket_path(env: Mapping[str, str]) -> Path:
    """The daemon's socket in the runtime directory; when that path is too long for a Unix
    socket (a deep $IDIOTYPIC_RUNTIME_DIR or $XDG_RUNTIME_DIR), a short one in
    <tmp>/idiotypic-<uid> named by a digest of it, so each long path keeps its own socket."""
    path = runtime_dir(env) / f"{key_name(graph_key(env))}.sock"
    if len(os.fsencode(path)) <= SOCKET_PATH_MAX:
        return path
    digest = hashlib.sha256(os.fsencode(path)).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / f"idiotypic-{os.getuid()}" / f"graph-{digest}.sock"


def encode(message: Mapping[str, Any]) -> bytes:
    return (json.dumps(message, separators=(",", ":")) + "\n").encode()


def decode(line: bytes) -> dict[str, Any]:
    """One message; ValueError if it is not a JSON object."""
    message = json.loads(line.decode())
    if not isinstance(message, dict):
        raise ValueError("not a JSON object")
    return message


@dataclass
class Settling:
    """When a graph that changes may be trusted: `mature_after` s after the start (nodes that
    were there before are seen by then) and `quiet` s after its last change (a node that just
    appeared or left is seen whole)."""

    started: float
    mature_after: float
    signature: Any = None
    changed_at: float = field(default=0.0)

    def __post_init__(self) -> None:
        self.changed_at = self.started

    def observe(self, signature: Any, now: float, complete: bool = True) -> None:
        """Note the graph as now seen; `complete` False (names not yet known) counts as a
        change."""
        if signature != self.signature or not complete:
            self.signature, self.changed_at = signature, now

    def ready(self, now: float, quiet: float) -> bool:
        return now >= self.ready_at(quiet)

    def ready_at(self, quiet: float) -> float:
        """The earliest time `ready` can be true if nothing changes any more."""
        return max(self.started + self.mature_after, self.changed_at + quiet)


# ---- answers from a view ---------------------------------------------------------------------

def is_hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/"))


def list_lines(view: Mapping[str, Any], show_types: bool, include_hidden: bool) -> list[str]:
    """What `topic list [-t]` prints."""
    return [f"{t['name']} [{', '.join(t['types'])}]" if show_types else t["name"]
            for t in view["topics"] if include_hidden or not is_hidden(t["name"])]


def find_topic(view: Mapping[str, Any], name: str) -> Mapping[str, Any] | None:
    return next((t for t in view["topics"] if t["name"] == name), None)


def info_lines(view: Mapping[str, Any], name: str, verbose: bool) -> list[str] | None:
    """What `topic info NAME [-v]` prints; None if the topic is not in the view."""
    topic = find_topic(view, name)
    if topic is None:
        return None
    lines = [f"Type: {', '.join(topic['types'])}"] + ([""] if verbose else [])
    for kind, label in (("PUBLISHER", "Publisher"), ("SUBSCRIPTION", "Subscription")):
        ends = [e for e in topic["endpoints"] if e["kind"] == kind]
        lines.append(f"{label} count: {len(ends)}")
        if verbose:
            lines.append("")
            for end in ends:
                lines += [*end["lines"], ""]
    return lines


def publisher_policies(view: Mapping[str, Any], name: str) -> list[tuple[str, str]]:
    """(reliability, durability) names of each publisher on `name` in the view."""
    topic = find_topic(view, name)
    return [] if topic is None else [(e["reliability"], e["durability"])
                                     for e in topic["endpoints"] if e["kind"] == "PUBLISHER"]


def summary(view: Mapping[str, Any]) -> str:
    nodes = [n for n in view["nodes"] if not n[0].startswith(PROBE_PREFIX)]
    return f"{len(nodes)} nodes, {len(view['topics'])} topics"


def same_key(reply: Mapping[str, Any], key: Mapping[str, str]) -> bool:
    return reply.get("protocol") == PROTOCOL and reply.get("key") == dict(key)


def names(view: Mapping[str, Any]) -> Sequence[str]:
    return [t["name"] for t in view["topics"]]
