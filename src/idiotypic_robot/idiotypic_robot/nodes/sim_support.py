"""What sim_node needs besides its node class: the simulator's inputs from parameter values
(shared with `idiotypic launch`'s preflight), a counting publisher, the start-gate parser, the
lockstep pacer and the lockstep's bookkeeping of the arbiter's answers (no message imports)."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.nodes import graph
from idiotypic_robot.params import table
from idiotypic_robot.params.files import resolve_named_parameter
from idiotypic_robot.paths import WORLD_SUFFIX, world_path
from idiotypic_robot.topics.names import N_REAR_SONARS


def simulator_inputs(p: Mapping[str, Any], given: set[str]) -> tuple[Any, Path]:
    """The SimParams and the world file of parameter values `p` (`given`: the names set by
    the node's params files or -p, which override the simulator params file). The node and
    `idiotypic launch`'s preflight (nodes/preflight.py) both build the simulator's inputs here."""
    from idiotypic_robot.sim import SimParams

    # The tick is the loop's: control_dt = 1 / control_rate (config/params/control.yaml).
    overrides: dict[str, Any] = {"control_dt": 1.0 / p["control_rate"]}
    colors = {}
    for spec in table.SIM.specs():
        if spec.name.startswith("colors."):
            colors[spec.name[len("colors."):]] = p[spec.name]
            if spec.name in given:
                overrides["colors"] = colors
        elif spec.name in given:
            value = p[spec.name]
            overrides[spec.name] = list(value) if isinstance(value, list | tuple) else value
    params_file = graph.resolve_file(p["sim_params_file"], table.SIM.path)
    params = SimParams.from_yaml(params_file, **overrides)
    if len(params.sonar_x) != N_REAR_SONARS:  # one /sonar/rear_<i> topic each
        raise InputError(f"parameter 'sonar_x': the graph publishes {N_REAR_SONARS} rear "
                         f"sonars, {params_file} gives {len(params.sonar_x)}")
    # A file (the cwd, then share/) or a world's name as the CLI gives it (`maze`: worlds/).
    world_file = resolve_named_parameter("world", p["world"], world_path(), WORLD_SUFFIX)
    return params, world_file


class Counted:
    """A publisher that counts what it sends (the source count a recording is checked by)."""

    def __init__(self, pub: Any, topic: str, counts: dict[str, int]) -> None:
        self._pub, self._topic, self._counts = pub, topic, counts

    def publish(self, msg: Any) -> None:
        self._pub.publish(msg)
        self._counts[self._topic] += 1

    def __getattr__(self, name: str) -> Any:
        return getattr(self._pub, name)


def parse_start_subscribers(text: str) -> list[tuple[str, int]]:
    out = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        topic, _, count = item.rpartition(":")
        if not topic.startswith("/") or not count.isdigit():
            raise InputError(
                f"parameter 'start_subscribers': {item!r} is not TOPIC:N (e.g. /odom:2)")
        out.append((topic, int(count)))
    return out


def parse_pace_topics(text: str, name: str = "pace_topics") -> list[str]:
    """A comma-separated list of absolute topic names (parameter `name`)."""
    topics = [part.strip() for part in text.split(",") if part.strip()]
    for topic in topics:
        if not topic.startswith("/"):
            raise InputError(f"parameter '{name}': {topic!r} is not a topic name "
                             "(comma-separated absolute names, e.g. /launch/_progress/rec)")
    return topics


class Pacer:
    """Lockstep flow control for the readers that must see every message (a recorder, a
    bridge): each says on its progress topic the /clock time it has taken, and the sim does
    not publish a tick more than `window_ns` of simulated time ahead of the slowest one. A
    reader that fell further behind than its keep-last depth would lose messages, the
    lockstep arbiter does not wait for it, and a recording must be complete."""

    GO, WAIT = "", "wait"  # verdicts; any other is the line that ends the run

    def __init__(self, topics: list[str], window_ns: int) -> None:
        self.window_ns = window_ns
        self.taken = dict.fromkeys(topics, -1)  # ns of ROS time; -1 = nothing said yet
        self.since: float | None = None  # wall s the sim began waiting

    def subscribe(self, node: Any, clock_type: Any, qos: Any) -> None:
        """Subscribe `node` to each progress topic (rosgraph_msgs/Clock, `clock_type`)."""
        for topic in self.taken:
            node.create_subscription(clock_type, topic, lambda m, t=topic: self.on_progress(
                t, graph.to_ns(m.clock)), qos)

    def on_progress(self, topic: str, ns: int) -> None:
        self.taken[topic] = max(self.taken[topic], ns)

    def behind(self, stamp_ns: int) -> str:
        """The slowest reader's topic if a tick stamped `stamp_ns` must wait for it, else ''."""
        if not self.taken:
            return ""
        topic = min(self.taken, key=self.taken.__getitem__)
        return topic if stamp_ns - max(self.taken[topic], 0) > self.window_ns else ""

    def verdict(self, stamp_ns: int, now: float, timeout: float,
                publishers: Callable[[str], list[str]]) -> str:
        """GO: publish the tick stamped `stamp_ns`; WAIT: not yet (`now`, wall s, counts the
        wait); else the one line of a reader that did not catch up within `timeout` s."""
        topic = self.behind(stamp_ns)
        if not topic:
            self.since = None
            return self.GO
        self.since = self.since if self.since is not None else now
        if now - self.since <= timeout:
            return self.WAIT
        return self.message(topic, stamp_ns, timeout, publishers)

    def message(self, topic: str, stamp_ns: int, timeout: float,
                publishers: Callable[[str], list[str]]) -> str:
        names = publishers(topic)
        who = names[0] if names else f"the reader on {topic}"
        taken = self.taken[topic]
        said = f"has taken /clock up to {taken / graph.NS:.1f} s" if taken >= 0 \
            else "has said nothing"
        return (f"lockstep paced: {who} {said}, the sim is at {stamp_ns / graph.NS:.1f} s "
                f"(pace_window {self.window_ns / graph.NS} s) and it did not catch up within "
                f"sync_timeout = {timeout} s")


Point = tuple[int, int]  # a decision point: (period, phase)


class LockstepSync:
    """Which of the arbiter's answers a lockstep sim waits for. An arbitration point's: the sim
    stops there until it comes (within sync_timeout wall s). A learning point's changes no
    command and the arbiter gives it before the next arbitration's (one /antigens stream, in
    order), so the sim runs on and waits for the last one only where the run ends."""

    def __init__(self, sync_timeout: float) -> None:
        self.sync_timeout = sync_timeout
        self.waiting: Point | None = None  # the answer the sim stands still for
        self.deadline = 0.0  # monotonic s by which it must come
        self.learning: Point | None = None  # a learning point not answered yet
        self.finishing = False  # the run has ended: waiting for that learning point
        self._early: set[Point] = set()  # arbitration answers come before the sim waited

    def published(self, point: Point, learning: bool) -> bool:
        """The sensors of a decision point are out: whether the sim waits now."""
        if learning:
            self.learning = point
            return False
        if point in self._early:  # answered before we waited (cannot normally happen)
            self._early.discard(point)
            return False
        self._wait(point)
        return True

    def ended(self) -> bool:
        """The run has ended: whether the sim waits for the last learning point first (its
        reward is the run's too, so it comes before the final /run/status)."""
        if self.learning is None:
            return False
        self.finishing = True
        self._wait(self.learning)
        return True

    def answered(self, point: Point, learning: bool) -> bool:
        """An answer came: whether it is the one the sim waits for (it goes on now)."""
        if point == self.learning:
            self.learning = None
        if point == self.waiting:
            self.waiting = None
            return True
        if not learning:
            self._early.add(point)
        return False

    def _wait(self, point: Point) -> None:
        self.waiting = point
        self.deadline = time.monotonic() + self.sync_timeout


def doubled_arbiter(infos: Any) -> str:
    """The line that ends a lockstep run with two /arbiter/state publishers at its start."""
    nodes = sorted({f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos})
    return (f"lockstep: {len(infos)} publishers on /arbiter/state at the start "
            f"({', '.join(nodes)}): another graph is on this ROS_DOMAIN_ID")


def silence_message(waiting: tuple[int, int] | None, every: int, learn_at: int,
                    antigens_tick: int, sync_timeout: float,
                    publishers: Callable[[str], list[str]]) -> str:
    """The lockstep wait for `waiting` (period, phase) timed out: which node went silent, in
    one line. The antigens of that tick came (antigens_tick) so the arbiter is silent, or they
    did not; `publishers(topic)` names who publishes a topic."""
    period, phase = waiting or (0, 0)
    tick = period * every + (0 if phase == graph.PHASE_ARBITRATE else learn_at)
    if antigens_tick >= tick:
        topic, node = "/arbiter/state", "arbiter_node"
    else:
        topic, node = "/antigens", "antigen_node"
    names = publishers(topic)
    what = "arbitrate" if phase == graph.PHASE_ARBITRATE else "learn"
    return (f"lockstep lost: no {topic} for tick {tick} (period {period}, {what}) within "
            f"sync_timeout = {sync_timeout} s: {names[0] if names else node} is silent")
