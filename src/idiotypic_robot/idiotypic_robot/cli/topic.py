"""`idiotypic topic list|echo|hz|info`: look at the running graph (ros2cli is not installed).

Each sub-command starts one hidden node (name starting with '_') in its own context and
adopts the publishers' QoS (reliability and durability) when it subscribes, so latched topics
such as /run/status and /world echo their last value. `list`, `info` and `hz` ask the graph
daemon of the domain (`idiotypic daemon`, as the ros2 daemon), which answers at once; without
one (the first call starts it) or with --no-daemon they wait until discovery has settled: the
nodes, topics and endpoints they see stayed unchanged for `settle_time`
(config/params/graph.yaml, section idiotypic_topic), at most `--spin-time`. Two calls on the
same graph then give one answer (cli/topic_graph.py: the node, the settling and the waits the
sub-commands share).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections import deque
from typing import Any

from idiotypic_robot.cli.argtypes import positive_float, positive_int
from idiotypic_robot.cli.topic_graph import (
    daemon_view,
    full_name,
    graph_node,
    graph_view,
    is_hidden,
    published_type,
    settings,
    settled,
    subscription_qos,
)
from idiotypic_robot.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "topic", help="list, echo, measure and describe topics of the running graph"
    )
    sub = parser.add_subparsers(dest="topic_command", required=True, metavar="SUBCOMMAND")

    p = sub.add_parser("list", help="topics of the graph")
    p.add_argument("-t", "--show-types", action="store_true", help="also print each type")
    p.add_argument("--include-hidden", action="store_true", help="include hidden topics")
    _spin_time_option(p)
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("echo", help="print messages as YAML, '---' after each")
    p.add_argument("topic")
    p.add_argument("type", nargs="?", help="pkg/msg/Type (default: the advertised type)")
    p.add_argument("--once", action="store_true", help="print one message and exit")
    p.add_argument("--count", "-n", type=positive_int, help="exit after N messages")
    p.add_argument("--field", help="print only this field, e.g. header.stamp or blobs[0].area")
    p.add_argument("--timeout", type=positive_float,
                   help="exit with status 1 if no message arrives within S seconds")
    p.add_argument("--no-arr", action="store_true", help="print array sizes, not contents")
    p.add_argument("--truncate-length", type=positive_int,
                   help="shorten arrays and strings to N items/characters")
    p.add_argument("--use-sim-time", action="store_true", help="use /clock for the node")
    p.set_defaults(func=cmd_echo)

    p = sub.add_parser("hz", help="publishing rate (wall clock)")
    p.add_argument("topic")
    p.add_argument("--window", "-w", type=positive_int, default=10000,
                   help="number of intervals the statistics use (default 10000)")
    p.add_argument("--duration", type=positive_float,
                   help="stop after measuring S seconds (default: until Ctrl-C)")
    p.add_argument("--use-sim-time", action="store_true",
                   help="measure in simulated time (/clock) instead of wall time")
    p.add_argument("--timeout", type=positive_float,
                   help="exit with status 1 if the topic has no publisher within S seconds")
    _spin_time_option(p)
    p.set_defaults(func=cmd_hz)

    p = sub.add_parser("info", help="type and endpoint counts; -v: each endpoint's QoS")
    p.add_argument("topic")
    p.add_argument("-v", "--verbose", action="store_true", help="details of every endpoint")
    _spin_time_option(p)
    p.set_defaults(func=cmd_info)


def _spin_time_option(p: argparse.ArgumentParser) -> None:
    values = settings()
    p.add_argument("--spin-time", type=positive_float, default=values["spin_time"],
                   metavar="S", help="wait at most S seconds for discovery to settle (the graph "
                   f"unchanged for {values['settle_time']:g} s; default {values['spin_time']:g})")
    p.add_argument("--no-daemon", action="store_true",
                   help="do not ask the graph daemon (`idiotypic daemon`): discover afresh")




def cmd_list(args: argparse.Namespace) -> int:
    for line in list_lines(args):
        print(line)
    return 0


def list_lines(args: argparse.Namespace) -> list[str]:
    """What `topic list` prints, one line per topic (callable from any thread)."""
    from idiotypic_robot.topics import graph_cache

    view = daemon_view(args, "list")
    if view is not None:
        return graph_cache.list_lines(view, args.show_types, args.include_hidden)
    with graph_node() as node:
        settled(node, args.spin_time, "list")
        topics = [(name, types) for name, types, _ends in graph_view(node)[1]]
    return [f"{name} [{', '.join(types)}]" if args.show_types else name
            for name, types in topics if args.include_hidden or not is_hidden(name)]

def cmd_echo(args: argparse.Namespace) -> int:
    from idiotypic_robot.bag.msgdefs import resolve_message_type
    from idiotypic_robot.nodes.introspection import message_to_yaml

    topic = full_name(args.topic)
    limit = 1 if args.once else args.count
    start = time.monotonic()
    given = resolve_message_type(args.type) if args.type else None
    with graph_node(args.use_sim_time) as node:
        # Given a type, the wait for a publisher is for its QoS (latched topics need it).
        type_name = published_type(node, topic, args.timeout, "echo")
        if type_name is None:
            return 1
        msg_type = given or resolve_message_type(type_name)
        qos = subscription_qos(node, topic)
        received = 0
        errors: list[InputError] = []

        def on_message(msg: Any) -> None:
            nonlocal received
            if limit is not None and received >= limit:
                return
            try:
                text = message_to_yaml(msg, args.field, args.truncate_length, args.no_arr)
            except InputError as exc:
                errors.append(exc)
                return
            sys.stdout.write(text + "---\n")
            sys.stdout.flush()
            received += 1

        node.create_subscription(msg_type, topic, on_message, qos)
        while not errors and (limit is None or received < limit):
            waited = time.monotonic() - start
            if args.timeout is not None and received == 0 and waited > args.timeout:
                print(f"idiotypic topic echo: no message on {topic} within {args.timeout} s",
                      file=sys.stderr)
                return 1
            node.executor_for_cli.spin_once(timeout_sec=0.05)
        if errors:
            raise errors[0]
    return 0


NO_NEW_MESSAGES = "no new messages"


class RateStats:
    """Intervals between arrivals over a sliding window, as `ros2 topic hz` reports them."""

    def __init__(self, window: int) -> None:
        self.intervals: deque[float] = deque(maxlen=window)
        self.last: float | None = None
        self.count = 0
        self.reported_count = 0  # `count` when `report` last gave the statistics

    def add(self, stamp: float) -> None:
        if self.last is not None and stamp >= self.last:
            self.intervals.append(stamp - self.last)
        self.last = stamp
        self.count += 1

    def summary(self) -> dict[str, float] | None:
        if not self.intervals:
            return None
        values = list(self.intervals)
        mean = statistics.fmean(values)
        return {
            "rate": 1.0 / mean if mean > 0 else math.inf,
            "min": min(values),
            "max": max(values),
            "std_dev": statistics.pstdev(values),
            "window": len(values),
        }

    def line(self) -> str | None:
        s = self.summary()
        if s is None:
            return None
        return (
            f"average rate: {s['rate']:.3f}\n"
            f"\tmin: {s['min']:.3f}s max: {s['max']:.3f}s std dev: {s['std_dev']:.5f}s "
            f"window: {s['window']}"
        )

    def report(self) -> str | None:
        """What `hz` prints each second: the statistics, or "no new messages" when nothing
        arrived since the last statistics (a dead topic's old rate is not repeated, as
        `ros2 topic hz`); None until there is an interval to report."""
        if self.reported_count and self.count == self.reported_count:
            return NO_NEW_MESSAGES
        line = self.line()
        if line is not None:
            self.reported_count = self.count
        return line


def cmd_hz(args: argparse.Namespace) -> int:
    from idiotypic_robot.topics import graph_cache

    topic = full_name(args.topic)
    view = daemon_view(args, "hz")
    known = graph_cache.find_topic(view, topic) if view is not None else None
    policies = graph_cache.publisher_policies(view, topic) if view is not None else []
    with graph_node(args.use_sim_time) as node:
        from idiotypic_robot.bag.msgdefs import resolve_message_type
        from idiotypic_robot.nodes.introspection import adapt_qos_of

        if known is not None and policies and len(known["types"]) == 1:
            type_name, qos = known["types"][0], adapt_qos_of(policies)
        else:
            type_name = published_type(node, topic, args.timeout, "hz")
            if type_name is None:
                return 1
            settled(node, args.spin_time, "hz")  # every publisher's QoS, not the first one's
            qos = subscription_qos(node, topic)
        msg_type = resolve_message_type(type_name)
        stats = RateStats(args.window)
        clock = node.get_clock()

        def on_message(_raw: bytes) -> None:
            stamp = clock.now().nanoseconds * 1e-9 if args.use_sim_time else time.monotonic()
            stats.add(stamp)

        # raw=True: no deserialisation, so the tool keeps up with fast publishers.
        node.create_subscription(msg_type, topic, on_message, qos, raw=True)
        start = time.monotonic()  # --duration counts from the subscription on
        next_report = start + 1.0
        printed = False
        while args.duration is None or time.monotonic() - start < args.duration:
            node.executor_for_cli.spin_once(timeout_sec=0.05)
            if time.monotonic() >= next_report:
                next_report += 1.0
                line = stats.report()
                if line:
                    print(line, flush=True)
                    printed = True
        if not printed:
            line = stats.line()
            if line:
                print(line, flush=True)
            else:
                print(f"{NO_NEW_MESSAGES} on {topic}", flush=True)
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    for line in info_lines(args):
        print(line)
    return 0


def info_lines(args: argparse.Namespace) -> list[str]:
    """What `topic info` prints (callable from any thread)."""
    from idiotypic_robot.nodes.introspection import format_endpoint, topic_types
    from idiotypic_robot.topics import graph_cache

    topic = full_name(args.topic)
    view = daemon_view(args, "info", names=args.verbose)
    if view is not None:
        lines = graph_cache.info_lines(view, topic, args.verbose)
        if lines is None:
            raise InputError(f"topic {topic}: not in the graph (no publisher or subscriber)")
        return lines
    with graph_node() as node:
        settled(node, args.spin_time, "info")
        types = topic_types(node.get_topic_names_and_types(), topic)
        if not types:
            raise InputError(f"topic {topic}: not in the graph (no publisher or subscriber)")
        publishers = node.get_publishers_info_by_topic(topic)
        subscribers = [
            s for s in node.get_subscriptions_info_by_topic(topic)
            if s.node_name != node.get_name()
        ]
    lines = [f"Type: {', '.join(types)}"] + ([""] if args.verbose else [])
    for kind, endpoints in (("Publisher", publishers), ("Subscription", subscribers)):
        lines.append(f"{kind} count: {len(endpoints)}")  # verbose: after a blank line
        if args.verbose:
            lines.append("")
            for info in endpoints:
                lines += [*format_endpoint(info), ""]
    return lines
