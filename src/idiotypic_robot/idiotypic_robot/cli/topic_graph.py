"""The topic tools' look at the running graph (`idiotypic topic`): one hidden node (name
starting with '_') in a private context, and what every sub-command waits for before it
answers: discovery settled, a publisher and its type, the publishers' QoS.

A call first asks the graph daemon of its domain (`daemon_view`, cli/daemon_client.py), which
keeps the graph between calls and answers at once. Without one (the first call starts it, or
--no-daemon), a call discovers afresh: it waits until the nodes, topics and endpoints it sees
stayed unchanged for `settle_time` (config/params/graph.yaml, section idiotypic_topic), at most
`--spin-time`. Two calls on the same graph then give one answer, either way.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.topics.graph_cache import PROBE_PREFIX  # each call's node (+ its pid)

UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"  # what rmw reports before the node's name is discovered
POLL = 0.05  # wall s between looks at the graph while it settles


def settings() -> dict[str, float]:
    """settle_time and spin_time of graph.yaml's idiotypic_topic section."""
    return table.TOPIC_TOOLS.load()


@contextmanager
def graph_node(use_sim_time: bool = False) -> Iterator[Any]:
    """A hidden node and an executor on a fresh context, torn down on exit."""
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions

    from idiotypic_robot.discovery import default_discovery_range

    default_discovery_range()
    context = Context()
    import rclpy

    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = Node(
        f"{PROBE_PREFIX}{os.getpid()}",
        context=context,
        enable_rosout=False,
        start_parameter_services=False,
        parameter_overrides=[Parameter("use_sim_time", value=use_sim_time)],
    )
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.executor_for_cli = executor
    try:
        yield node
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        context.try_shutdown()


def graph_view(node: Any) -> tuple[Any, ...]:
    """What the node sees of the graph, the topic tools' own nodes (this one and any other
    call's, which come and go) left out: the other nodes, and each topic with its types and
    endpoints (kind, node, reliability, durability)."""
    nodes = tuple(sorted(n for n in node.get_node_names_and_namespaces()
                         if not n[0].startswith(PROBE_PREFIX)))
    topics = []
    for name, types in sorted(node.get_topic_names_and_types()):
        ends = tuple(sorted(
            (i.endpoint_type.name, i.node_name, i.node_namespace,
             i.qos_profile.reliability.name, i.qos_profile.durability.name)
            for i in (*node.get_publishers_info_by_topic(name),
                      *node.get_subscriptions_info_by_topic(name))
            if not i.node_name.startswith(PROBE_PREFIX)))
        topics.append((name, tuple(types), ends))
    return nodes, tuple(topics)


def _named(view: tuple[Any, ...]) -> bool:
    """Every endpoint's node is known by name (rmw learns names after the endpoints)."""
    return not any(end[1] == UNKNOWN_NODE for _n, _t, ends in view[1] for end in ends)


def settle(node: Any, spin_time: float, settle_time: float | None = None) -> bool:
    """Spin until the graph view stayed unchanged (and fully named) for `settle_time`, at
    most `spin_time`; whether it settled."""
    quiet = settings()["settle_time"] if settle_time is None else settle_time
    start = time.monotonic()
    last: Any = None
    since = start
    while True:
        view = graph_view(node)
        now = time.monotonic()
        if view != last or not _named(view):
            last, since = view, now
        if now - since >= quiet:
            return True
        if now - start >= spin_time:
            return False
        node.executor_for_cli.spin_once(timeout_sec=POLL)


def daemon_view(args: Any, command: str, names: bool = False) -> dict[str, Any] | None:
    """The graph daemon's view (cli/daemon_client.py), or None: discover afresh (--no-daemon,
    no daemon yet, a dead or stale one). A note on stderr if it had not settled within
    --spin-time, as for a fresh discovery. `names`: the answer prints node names (the daemon
    then waits for them, too)."""
    if getattr(args, "no_daemon", False):
        return None
    from idiotypic_robot.cli import daemon_client

    got = daemon_client.graph_view(settings()["daemon_quiet"], args.spin_time, names=names)
    if got is None:
        return None
    view, was_settled = got
    if not was_settled:
        _note_unsettled(command, args.spin_time)
    return view


def _note_unsettled(command: str, spin_time: float) -> None:
    print(f"idiotypic topic {command}: note: discovery had not settled within "
          f"--spin-time {spin_time:g} s; this answer may be incomplete", file=sys.stderr)


def settled(node: Any, spin_time: float, command: str) -> None:
    """settle(), with a note on stderr if --spin-time ran out first."""
    if not settle(node, spin_time):
        _note_unsettled(command, spin_time)


def is_hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/"))



def _wait_for_type(node: Any, topic: str, timeout: float | None, command: str,
                   ) -> str | None:
    """The type published on `topic`, waiting for a publisher up to `timeout` (None: forever).

    Once the graph has had `settle_time` to show a publisher and none came, stderr says so
    (as `ros2 topic echo` does), and the wait goes on."""
    from idiotypic_robot.nodes.introspection import topic_types

    start = time.monotonic()
    notice_at = start + settings()["settle_time"]
    deadline = None if timeout is None else start + timeout
    while deadline is None or time.monotonic() < deadline:
        types = topic_types(node.get_topic_names_and_types(), topic)
        if types and node.get_publishers_info_by_topic(topic):
            if len(types) > 1:
                raise InputError(f"topic {topic}: several types advertised ({', '.join(types)})")
            return types[0]
        if notice_at is not None and time.monotonic() >= notice_at:
            notice_at = None
            print(f"idiotypic topic {command}: topic {topic} does not appear to be published "
                  "yet; waiting for a publisher", file=sys.stderr, flush=True)
        node.executor_for_cli.spin_once(timeout_sec=POLL)
    return None


def published_type(node: Any, topic: str, timeout: float | None, command: str) -> str | None:
    """The topic's type once a publisher appears, or None after saying there was none."""
    type_name = _wait_for_type(node, topic, timeout, command)
    if type_name is None:
        print(f"idiotypic topic {command}: no publisher on {topic} within {timeout} s",
              file=sys.stderr)
    return type_name


def subscription_qos(node: Any, topic: str) -> Any:
    from idiotypic_robot.nodes.introspection import adapt_qos

    return adapt_qos(info.qos_profile for info in node.get_publishers_info_by_topic(topic))


def full_name(topic: str) -> str:
    """The absolute topic name; InputError (one line) if it is not a valid ROS name."""
    from rclpy.exceptions import InvalidTopicNameException
    from rclpy.validate_full_topic_name import validate_full_topic_name

    name = topic if topic.startswith("/") else "/" + topic
    try:
        validate_full_topic_name(name)
    except InvalidTopicNameException as exc:
        reason = str(exc).splitlines()[0].removeprefix("Invalid topic name: ").rstrip(":")
        raise InputError(f"topic {topic!r}: not a valid topic name ({reason})") from None
    return name
