"""One graph per ROS_DOMAIN_ID: the look before a launch, `--domain-id auto`, the watch during
a run.

Two graphs on one domain silently mix (each arbiter steers both robots, each monitor counts
both runs' stalls). So:

- Before its nodes create their graph nodes, `idiotypic launch` looks at the domain for
  `isolation_window` wall seconds and refuses to start (one line naming the domain and the
  foreign nodes) if a node there has one of the graph's names or publishes on one of the
  graph's topics. The node processes start meanwhile and wait at their start gate
  (lifetime.wait_for_start), joined to the domain under a hidden placeholder name with no
  topic of the graph (nodes/common.run_node); when the look refuses the domain they leave it
  having made nothing of the graph. Subscribers - `topic echo`, a recorder, a Foxglove
  bridge - are welcome. The look runs in the launcher once its nodes are forked (`LocalLook`:
  no ROS thread may exist in it before the fork), and its context becomes the monitor's;
  `--domain-id auto` looks at its candidate domains in a child process
  (`python -m idiotypic_robot.nodes.isolation`) before anything is forked.
- The project's processes announce themselves every 0.1 s (config/fastdds.xml), so a graph
  started by this project is seen within the window; a node of another program announcing
  at Fast DDS's default 3 s may be seen later than the window, by the run's guard below.
- `--domain-id auto` takes the first id of `auto_domains` whose lock file it can hold (the
  same files the test suite's domain leases take) and where no node at all is seen, and keeps
  the lock for the whole run.
- During the run the launcher's monitor looks every `guard_period`: a publisher on a graph
  topic from a node that is not the topic's own (by name), or a second publisher, seen twice
  in a row, ends the run with an error.

Settings: the `idiotypic_launch` section of config/params/graph.yaml.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from idiotypic_robot.argparsing import Parser
from idiotypic_robot.errors import InputError
from idiotypic_robot.lifetime import GATE_STDIN, START_GATE_ENV, wait_for_start
from idiotypic_robot.params.table import LAUNCH_SECTION as SECTION

PROBE_NODE = "_idiotypic_domain_probe"
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"  # what rmw reports before a node's name is discovered
LOCK_DIR = Path(tempfile.gettempdir()) / "idiotypic-ros-domains"  # shared with test/conftest.py
READY_TOPICS = {"/launch/ready": "launch_monitor", "/launch/recorder_ready": "recorder_node"}
LOOK = "domain look"  # the look's name on a timeline
GRAPH_NAMES = ("sim_node", "antigen_node", "arbiter_node", "recorder_node", "launch_monitor")


@dataclass(frozen=True)
class Settings:
    window: float
    guard_period: float
    auto_domains: tuple[int, int]


def settings() -> Settings:
    """The `idiotypic_launch` section of config/params/graph.yaml (params.table LAUNCH)."""
    from idiotypic_robot.params import table

    values = table.LAUNCH.load()
    domains = values["auto_domains"]
    if len(domains) != 2 or domains[0] > domains[1]:
        raise InputError(f"{table.LAUNCH.path}: {SECTION}: auto_domains {domains!r} must be "
                         "[low, high] with low <= high")
    return Settings(values["isolation_window"], values["guard_period"],
                    (domains[0], domains[1]))


def expected_publishers() -> dict[str, str]:
    """Graph topic -> the node that alone may publish on it."""
    from idiotypic_robot.nodes.common import TOPICS

    return {**{t: spec.publisher for t, spec in TOPICS.items()}, **READY_TOPICS}


# ---- what a domain holds ----------------------------------------------------------------------

def look(node: Any) -> dict[str, Any]:
    """Nodes and graph-topic publishers `node` sees (its own excluded)."""
    me = node.get_name()
    nodes = sorted(f"{ns.rstrip('/')}/{name}" for name, ns in node.get_node_names_and_namespaces()
                   if name != me)
    publishers = {}
    for topic in expected_publishers():
        names = [i.node_name for i in node.get_publishers_info_by_topic(topic)
                 if i.node_name != me]
        if names:
            publishers[topic] = sorted(names)
    return {"nodes": nodes, "publishers": publishers}


def conflicts(seen: Mapping[str, Any]) -> list[str]:
    """What in a domain would mix with a new graph: its names, or publishers on its topics."""
    out = [n for n in seen["nodes"] if n.rsplit("/", 1)[-1] in GRAPH_NAMES]
    for topic, names in seen["publishers"].items():
        for name in names:
            who = "an unnamed node" if name == UNKNOWN_NODE else name
            if f"/{name}" not in out:
                out.append(f"{who} (publishes {topic})")
    return sorted(set(out))


def _named_conflicts(seen: Mapping[str, Any]) -> bool:
    """A conflict is certain and every node in it is known by name (a good error message)."""
    found = conflicts(seen)
    return bool(found) and not any("unnamed node" in f for f in found)


def foreign_publishers(node: Any) -> list[str]:
    """During a run: graph-topic publishers that are not the topic's own node, or extra ones."""
    found = []
    for topic, owner in expected_publishers().items():
        infos = [i for i in node.get_publishers_info_by_topic(topic)
                 if i.node_name != node.get_name()]
        names = [i.node_name for i in infos]
        strangers = [n for n in names if n not in (owner, UNKNOWN_NODE)]
        if strangers or len(infos) > 1:
            found.append(f"{topic} has {len(infos)} publishers ({', '.join(sorted(names))})")
    return found


POLL_S = 0.1  # how often the probe looks while its window is open
SETTLE_S = 0.5  # once decided, look this much longer (the error then names more nodes)
STOP_WHEN = ("conflict", "node")  # end a look early: a conflict found / any node seen


def probe(domains: Sequence[int], window: float, stop_when: str = "conflict"
          ) -> dict[int, dict[str, Any]]:
    """Join each domain (in this process) and report what it holds after `window` wall s, or
    as soon as every domain shows a conflict (`stop_when` "conflict") or a node ("node").

    Discovery of the nodes already there took 0-2.8 s here (measured: a participant that misses
    the first exchange is seen at the others' next announcement, every 3 s), hence the window.
    """
    contexts = []
    try:
        for domain in domains:
            ctx, node = _probe_node(domain)
            contexts.append((domain, ctx, node))
        return _watch([(domain, node) for domain, _ctx, node in contexts],
                      time.monotonic() + window, stop_when)
    finally:
        for _domain, ctx, node in contexts:
            with contextlib.suppress(Exception):
                node.destroy_node()
            ctx.try_shutdown()


def _probe_node(domain: int) -> tuple[Any, Any]:
    """A context joined to `domain` and the probe's hidden node in it."""
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(domain), args=[])
    node = rclpy.create_node(PROBE_NODE, context=ctx, enable_rosout=False,
                             start_parameter_services=False)
    return ctx, node


def _watch(nodes: Sequence[tuple[int, Any]], end: float, stop_when: str
           ) -> dict[int, dict[str, Any]]:
    """What each (domain, node) sees at `end` (monotonic), or once every one is decided."""
    while True:  # discovery runs on the middleware's own threads: just look again
        seen = {domain: look(node) for domain, node in nodes}
        decided = [_named_conflicts(v) if stop_when == "conflict" else v["nodes"]
                   for v in seen.values()]
        if time.monotonic() >= end:
            return seen
        if all(decided):  # decided: a moment more to name more of what is there
            end = min(end, time.monotonic() + SETTLE_S)
        time.sleep(max(0.0, min(POLL_S, end - time.monotonic())))  # the last look at `end`


class LocalLook:
    """`probe` of one domain in this process, started at once; its context is kept for the
    caller (the launcher's monitor joins the domain with it, already discovered by the
    others). ROS threads start here: children forked later must not run code before exec
    (a gated cli.supervisor.ProcessGroup)."""

    def __init__(self, domain: int, window: float) -> None:
        self.domain = domain
        self.context, self.node = _probe_node(domain)
        self.end = time.monotonic() + window

    def result(self) -> dict[int, dict[str, Any]]:
        """What the domain holds once the window has passed (or a conflict is named); the
        probe node is destroyed, the context stays."""
        try:
            return _watch([(self.domain, self.node)], self.end, "conflict")
        finally:
            self.node.destroy_node()

    def cancel(self) -> None:
        with contextlib.suppress(Exception):
            self.node.destroy_node()
        self.context.try_shutdown()


class Look:
    """`probe` running in a child process (no ROS thread in the caller), started at once; the
    caller may do other work (not joining the domain) before it asks for `result()`.

    `gated`: the child starts (interpreter, imports) but joins no domain until `go()`, so the
    caller can start it before its inputs are checked; `cancel()` before `go()` kills it, never
    having joined one."""

    def __init__(self, domains: Sequence[int], window: float, env: Mapping[str, str],
                 stop_when: str = "conflict", gated: bool = False) -> None:
        cmd = [sys.executable, "-m", "idiotypic_robot.nodes.isolation", "--window",
               repr(window), "--stop-when", stop_when, *(str(d) for d in domains)]
        env = {k: v for k, v in env.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
        if gated:
            env[START_GATE_ENV] = GATE_STDIN
        self.limit = window + 60.0
        self.gated = gated
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     stdin=subprocess.PIPE if gated else subprocess.DEVNULL,
                                     text=True, env=env)

    def go(self) -> None:
        """A gated look: join the domain and look now."""
        self._open_gate("go\n")

    def _open_gate(self, line: str) -> None:
        if not self.gated:
            return
        self.gated = False
        assert self.proc.stdin is not None
        with contextlib.suppress(OSError):  # a child that already ended: result() says so
            if line:
                self.proc.stdin.write(line)
            self.proc.stdin.close()
        self.proc.stdin = None  # closed: communicate() must not flush it

    def result(self) -> dict[int, dict[str, Any]]:
        """What each domain holds (JSON from the child); InputError if the look failed."""
        try:
            out, err = self.proc.communicate(timeout=self.limit)
        except subprocess.TimeoutExpired:
            self.cancel()
            raise InputError("launch: the ROS domain check did not answer within "
                             f"{self.limit:.0f} s") from None
        if self.proc.returncode != 0:
            last = (err.strip().splitlines() or ["no output"])[-1]
            raise InputError(f"launch: the ROS domain check failed ({last})")
        return {int(k): v for k, v in json.loads(out.strip().splitlines()[-1]).items()}

    def cancel(self) -> None:
        """Stop the look (the launch ends for another reason): SIGINT, so the child leaves
        the domain cleanly (its `finally`), then SIGKILL if it outlasts the window. A gated
        look not let go ends at its gate (stdin closed), having joined nothing."""
        if self.gated:  # nothing of ROS to leave: end it at once
            self._open_gate("")
            with contextlib.suppress(ProcessLookupError):
                self.proc.kill()
            self.proc.communicate()
            return
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.communicate(timeout=self.limit)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.communicate()


def probe_in_child(domains: Sequence[int], window: float, env: Mapping[str, str],
                   stop_when: str = "conflict") -> dict[int, dict[str, Any]]:
    """`probe` in a child process (no ROS thread in the caller), JSON back on stdout."""
    return Look(domains, window, env, stop_when).result()


# ---- choosing the domain ----------------------------------------------------------------------

class DomainLock:
    """An exclusive claim on one domain id (a lock file), held until close()."""

    def __init__(self, domain: int, handle: IO[str]) -> None:
        self.domain, self._handle = domain, handle

    @staticmethod
    def take(domain: int) -> DomainLock | None:
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        handle = open(LOCK_DIR / f"{domain}.lock", "w")  # noqa: SIM115 - held until close()
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            return None
        return DomainLock(domain, handle)

    def close(self) -> None:
        self._handle.close()


def check_domain(domain: int, env: Mapping[str, str], window: float) -> None:
    """InputError naming the domain and the foreign nodes if a graph would mix with them."""
    refuse_conflicts(domain, probe_in_child([domain], window, env)[domain])


def refuse_conflicts(domain: int, seen: Mapping[str, Any]) -> None:
    """InputError naming the domain and the foreign nodes in what a look at it `seen`."""
    found = conflicts(seen)
    if found:
        raise InputError(f"ROS_DOMAIN_ID {domain} is in use by another graph: "
                         f"{', '.join(found)}; stop it, set another ROS_DOMAIN_ID or use "
                         "--domain-id auto")


def choose_domain(env: Mapping[str, str], window: float, span: tuple[int, int]
                  ) -> DomainLock:
    """The first domain in `span` we can lock and where no node is seen (lock held)."""
    batch = 8  # domains looked at together, in one child and one discovery window
    candidates = iter(range(span[0], span[1] + 1))
    while True:
        locks = []
        for domain in candidates:
            lock = DomainLock.take(domain)
            if lock is not None:
                locks.append(lock)
            if len(locks) == batch:
                break
        if not locks:
            raise InputError(f"--domain-id auto: no free ROS_DOMAIN_ID in {span[0]}..{span[1]}")
        seen = probe_in_child([lk.domain for lk in locks], window, env, stop_when="node")
        chosen = next((lk for lk in locks if not seen[lk.domain]["nodes"]), None)
        for lk in locks:
            if lk is not chosen:
                lk.close()
        if chosen is not None:
            return chosen


def main(argv: Sequence[str] | None = None) -> int:
    from idiotypic_robot.nodes.common import default_discovery_range

    parser = Parser(prog="python -m idiotypic_robot.nodes.isolation",
                                     description="What ROS domains hold (JSON on stdout).")
    parser.add_argument("domains", nargs="+", type=int)
    parser.add_argument("--window", type=float, default=settings().window)
    parser.add_argument("--stop-when", choices=STOP_WHEN, default="conflict")
    args = parser.parse_args(argv)
    default_discovery_range()
    import rclpy  # noqa: F401 - before the gate: the look's slowest import

    from idiotypic_robot.timeline import mark, mark_start

    mark_start(LOOK)
    if not wait_for_start():  # started gated and called off: never joined a domain
        return 0
    mark(LOOK, "released")
    print(json.dumps(probe(args.domains, args.window, args.stop_when)), flush=True)
    mark(LOOK, "look done")
    return 0


if __name__ == "__main__":
    import os

    code = main()
    sys.stderr.flush()
    os._exit(code)  # the contexts are shut down: skip the middleware's slow teardown at exit
