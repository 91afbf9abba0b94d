"""A foxglove-sdk WebSocket server with the bag writer's interface (add_topic / write / close).

`foxglove_node` gives it to the recorder's topic tap (discovery, QoS adapted to the publishers,
raw subscriptions, /tf and /tf_static from odometry), and `idiotypic bag play --foxglove` feeds it
from a bag, so both serve the same channels:

- every topic is a channel with the full `ros2msg` definition as its schema and `cdr` messages:
  the serialized bytes are forwarded as received, never decoded and re-encoded;
- latched topics (every publisher transient local: /world, /tf_static, /run/status) keep their
  last message, which each client gets when it subscribes, however late it connected;
- messages on `time_topic` (rosgraph_msgs/Clock) set the time the server announces (Time
  capability), so Foxglove follows simulated time;
- the derived trail and winner channels of `foxglove_derived`.

Nothing here waits for a client: the SDK queues at most `message_backlog` messages per client
and drops the oldest data for one that does not keep up. ClientPublish is never offered (no
client can publish onto the graph through this server).
"""

from __future__ import annotations

import contextlib
import errno
import os
import socket
import struct
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import foxglove
from foxglove.websocket import Capability, ServerListener

from idiotypic_robot.bag import foxglove_derived as derived
from idiotypic_robot.bag.msgdefs import MessageDefinition, full_definition
from idiotypic_robot.errors import InputError
from idiotypic_robot.topics.clock import cdr_stamp_ns

PARAMS_FILE = "foxglove.yaml"
NODE_NAME = "foxglove_node"
MESSAGE_ENCODING = "cdr"


def foxglove_params(path: Path | None = None) -> dict[str, Any]:
    """The checked `foxglove_node` parameters of config/params/foxglove.yaml (or `path`)."""
    from idiotypic_robot.params import table

    return table.FOXGLOVE.load(path)


@dataclass(frozen=True)
class ServerOptions:
    """How the server is bound and which channels it derives (see config/params/foxglove.yaml)."""

    host: str
    port: int
    name: str
    message_backlog: int
    time_topic: str  # "" = the caller announces the time itself (bag play)
    trail_topic: str  # "" = no trail channel
    trail: derived.TrailStyle
    winner_topic: str  # "" = no winner channel
    arbiter_topic: str
    odom_topic: str

    @classmethod
    def from_params(cls, p: dict[str, Any], **override: Any) -> ServerOptions:
        """From a parameter dict (the node's, or `foxglove_params()`), `override` on top."""
        p = {**p, **override}
        try:
            return cls(
                host=str(p["host"]), port=int(p["port"]), name=str(p["server_name"]),
                message_backlog=int(p["message_backlog"]), time_topic=str(p["time_topic"]),
                trail_topic=str(p["trail_topic"]),
                trail=derived.TrailStyle.from_params(float(p["trail_min_step"]),
                                                     float(p["trail_width"]), p["trail_color"]),
                winner_topic=str(p["winner_topic"]), arbiter_topic=str(p["arbiter_topic"]),
                odom_topic=str(p.get("odom_topic", "/odom")))
        except KeyError as exc:
            raise InputError(f"Foxglove server parameters: missing {exc.args[0]!r}") from None


def check_port(host: str, port: int) -> None:
    """InputError (one line) if `port` cannot be bound on `host`; port 0 always can.

    The probe binds as the server does (SO_REUSEADDR on POSIX, as the SDK's listener sets
    it), so a connection of an earlier session left in TIME-WAIT does not count as in use,
    while a listening socket still does."""
    if not 0 <= port <= 65535:
        raise InputError(f"Foxglove port {port}: must be in 0..65535")
    if port == 0:
        return
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise InputError(f"Foxglove host {host!r}: {exc.strerror}") from None
    family, kind, proto, _name, address = infos[0]
    with socket.socket(family, kind, proto) as probe:
        if os.name == "posix":  # (on Windows it would let the probe bind beside a listener)
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(address)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise InputError(f"Foxglove port {port} on {host} is already in use "
                                 "(choose another with --foxglove PORT)") from None
            raise InputError(f"Foxglove port {port} on {host}: {exc.strerror}") from None


def is_latched(qos_profiles: list[dict[str, Any]]) -> bool:
    return bool(qos_profiles) and all(p.get("durability") == "transient_local"
                                      for p in qos_profiles)


class _Listener(ServerListener):
    """Replays latched data to a new subscriber; hands playback requests to the player."""

    def __init__(self, sink: FoxgloveSink) -> None:
        self.sink = sink

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self.sink._replay(client.id, channel.topic)

    def on_playback_control_request(self, request: Any) -> Any:
        handler = self.sink.playback_handler
        return handler(request) if handler is not None else None


class FoxgloveSink:
    """The server and its channels; `add_topic`/`write` as `BagWriter`, thread-safe.

    Channels may be added before `start()` binds the server (see `start`)."""

    def __init__(self, options: ServerOptions, *,
                 playback_range: tuple[int, int] | None = None,
                 playback_handler: Callable[[Any], Any] | None = None) -> None:
        self.options = options
        self._playback_range = playback_range
        self.playback_handler = playback_handler
        self.subscribed = threading.Event()  # set when any client first subscribes
        self.message_count = 0
        self._lock = threading.Lock()
        self._context = foxglove.Context()
        self._channels: dict[str, Any] = {}
        self._definitions: dict[str, str] = {}  # topic -> the full definition of its schema
        self._latched: dict[str, tuple[bytes, int]] = {}
        self._latched_topics: set[str] = set()
        self._clock_now: int | None = None  # last time from time_topic
        self._trail = derived.Trail(options.trail) if options.trail_topic else None
        if self._trail is not None:
            definition = full_definition(derived.MARKER_TYPE)
            self._channels[options.trail_topic] = self._channel(
                options.trail_topic, derived.MARKER_TYPE, definition)
        if options.winner_topic:
            self._channels[options.winner_topic] = foxglove.Channel(
                options.winner_topic, schema=derived.WINNER_SCHEMA, context=self._context)
        self.server: Any = None
        self.port = options.port
        self.linger = 0.0  # s, see close()

    def start(self) -> None:
        """Bind and serve; InputError (one line) if the port is taken.

        Create the channels known in advance first: a client gets the channels that exist when
        it connects before the SDK reads its first request, while a channel added later is
        advertised a moment before the SDK can take subscriptions to it (foxglove-sdk 0.30).
        """
        options = self.options
        check_port(options.host, options.port)
        try:
            self.server = foxglove.start_server(
                name=options.name, host=options.host, port=options.port,
                capabilities=[Capability.Time], server_listener=_Listener(self),
                context=self._context, playback_time_range=self._playback_range,
                message_backlog_size=options.message_backlog)
        except RuntimeError as exc:  # e.g. taken between the check and the bind
            raise InputError(f"Foxglove server on {options.host}:{options.port}: "
                             f"{str(exc).splitlines()[0]}") from None
        self.port = self.server.port

    @property
    def url(self) -> str:
        return f"ws://{self.options.host}:{self.port}"

    def _channel(self, topic: str, type_name: str, definition: MessageDefinition) -> Any:
        schema = foxglove.Schema(name=type_name, encoding=definition.encoding,
                                 data=definition.text.encode("utf-8"))
        return foxglove.Channel(topic, schema=schema, message_encoding=MESSAGE_ENCODING,
                                context=self._context)

    # -- the BagWriter interface the recorder uses --------------------------------------------
    def add_topic(self, topic: str, type_name: str,
                  qos_profiles: list[dict[str, Any]] | None = None, type_hash: str = "",
                  definition: MessageDefinition | None = None) -> None:
        """Advertise `topic` (the first type wins); latched while every publisher offers
        transient local (updated by each call, as the recorder learns the publishers)."""
        with self._lock:
            if topic not in self._channels:
                definition = definition or full_definition(type_name)
                self._channels[topic] = self._channel(topic, type_name, definition)
                self._definitions[topic] = definition.text
            if is_latched(list(qos_profiles or [])):
                self._latched_topics.add(topic)
            else:
                self._latched_topics.discard(topic)

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Forward one serialized message to the subscribed clients (never blocks).

        With a `time_topic`, messages are stamped with the last time it gave (the time the
        server announces), whatever clock the caller used.
        """
        opts = self.options
        if topic == opts.time_topic:
            with contextlib.suppress(struct.error):
                self._clock_now = cdr_stamp_ns(data)
                if self.server is not None:
                    self.server.broadcast_time(self._clock_now)
        if self._clock_now is not None:
            log_time_ns = self._clock_now
        self._channels[topic].log(data, log_time=log_time_ns)
        self.message_count += 1
        if topic in self._latched_topics:
            with self._lock:
                self._latched[topic] = (data, log_time_ns)
        if self._trail is not None and topic == opts.odom_topic:
            with self._lock:
                segment = self._trail.add_odometry(data)
            if segment is not None:
                self._channels[opts.trail_topic].log(segment, log_time=log_time_ns)
        if opts.winner_topic and topic == opts.arbiter_topic:
            self._channels[opts.winner_topic].log(
                derived.winner_strength(data, self._definitions.get(topic)),
                log_time=log_time_ns)

    def tick(self) -> None:
        """Nothing to flush (the recorder calls this on a timer)."""

    def close(self) -> None:
        """Stop the server, `linger` s after the last message (clients take their queues)."""
        if self.server is not None:
            if self.linger > 0:
                time.sleep(self.linger)
            with contextlib.suppress(Exception):
                self.server.stop()

    # -- for the bag player ---------------------------------------------------------------------
    def broadcast_time(self, ns: int) -> None:
        self.server.broadcast_time(int(ns))

    def broadcast_playback_state(self, state: Any) -> None:
        self.server.broadcast_playback_state(state)

    def restart(self) -> None:
        """Playback jumped in time: forget the latched values and the trail."""
        with self._lock:
            self._latched.clear()
            if self._trail is not None:
                self._trail.reset()

    # -- late joiners -----------------------------------------------------------------------------
    def _replay(self, client_id: int, topic: str) -> None:
        """Send `topic`'s latched message (or the trail so far) to one client only."""
        self.subscribed.set()
        with self._lock:
            cached = self._latched.get(topic)
            history = self._trail.history() if (
                self._trail is not None and topic == self.options.trail_topic) else None
            stamp = self._trail.stamp_ns if self._trail is not None else 0
        channel = self._channels.get(topic)
        if channel is None:
            return
        if cached is not None:
            channel.log(cached[0], log_time=cached[1], sink_id=client_id)
        if history is not None:
            channel.log(history, log_time=stamp, sink_id=client_id)
