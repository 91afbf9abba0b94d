"""Replay a bag onto the graph: raw CDR bytes, the recorded QoS and the recorded timing.

Timing: message i is due at wall time start + (t_i - t_first - offset) / rate, plus the time
spent paused. The loop sleeps until ~1.5 ms before the deadline and busy-waits the rest, so
each message leaves within a fraction of a millisecond of its schedule on an idle machine.
The bag is read on a thread of its own, ahead of playing, and the garbage collector runs only
in waits long enough for it (bag.pacing: a chunk parsed or a full collection on the playing
thread would make every message due meanwhile late).
`--clock HZ` publishes /clock with the bag time at HZ (wall) for nodes with use_sim_time; the
bag's own /clock is then not replayed, so the two cannot disagree. `--pace TOPIC` holds each
message until the live graph has answered on TOPIC as often as it had when the message was
recorded (bag.pacing): a replay into slow nodes then loses nothing; time spent waiting shifts
the schedule as a pause does.
"""

from __future__ import annotations

import contextlib
import itertools
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from idiotypic_robot.bag import qos as qosmod
from idiotypic_robot.bag.compat import transcoder
from idiotypic_robot.bag.keyboard import Keyboard
from idiotypic_robot.bag.pacing import (
    OVERTAKE_AFTER,
    Overtaking,
    Pacer,
    ReadAhead,
    collect_if_due,
    quiet_interpreter,
    reorder,
)
from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.bag.reader_types import RawMessage
from idiotypic_robot.errors import InputError

SPIN_MARGIN = 0.0015  # s before a deadline at which sleeping stops and busy-waiting starts


@dataclass
class PlayOptions:
    rate: float = 1.0
    loop: bool = False
    topics: list[str] | None = None
    start_offset: float = 0.0  # s of bag time skipped at the start
    clock_hz: float | None = None  # publish /clock at this wall rate; None = do not
    remap: dict[str, str] = field(default_factory=dict)
    delay: float = 0.5  # s to wait after creating publishers (discovery) before playing
    wait_subscribers: float = 0.0  # s: first wait (at most this) until every topic has a reader
    linger: float = 0.5  # s to keep publishers alive at the end (reliable delivery)
    progress: bool = True
    interactive: bool | None = None  # space toggles pause; None = when stdin is a terminal
    pace: str | None = None  # topic the live graph answers on (bag.pacing); None = clock only
    pace_timeout: float = 10.0  # s to wait for one answer before giving up pacing (warning)
    pace_window: float = 2.0  # s of log time within which messages are re-sorted


@dataclass
class PlayResult:
    published: dict[str, int] = field(default_factory=dict)
    skipped_topics: dict[str, str] = field(default_factory=dict)
    lateness: list[float] = field(default_factory=list)  # s, actual - scheduled, per message
    loops: int = 0
    interrupted: bool = False
    overtaken: int = 0  # paced: messages sent before a held one they followed in the file


def parse_remaps(items: Sequence[str]) -> dict[str, str]:
    """['/a:=/b', ...] -> {'/a': '/b'}; InputError naming a malformed item."""
    out = {}
    for item in items:
        src, sep, dst = item.partition(":=")
        if not sep or not src or not dst:
            raise InputError(f"--remap {item!r}: expected FROM:=TO")
        out[src] = dst
    return out


class Player:
    """Publishes a bag's messages from `node` (an rclpy node the caller owns)."""

    def __init__(self, node: Any, path: str | Path, options: PlayOptions,
                 now: Callable[[], float] = time.perf_counter) -> None:
        self.node = node
        self.path = Path(path)
        self.options = options
        self.now = now
        if not options.rate > 0:
            raise InputError(f"--rate {options.rate}: must be > 0")
        if options.start_offset < 0:
            raise InputError(f"--start-offset {options.start_offset}: must be >= 0")
        if options.clock_hz is not None and not options.clock_hz > 0:
            raise InputError(f"--clock {options.clock_hz}: must be > 0 Hz")
        with BagReader(self.path) as reader:
            self.info = reader.info()
        if options.start_offset > self.info.duration_s:
            raise InputError(f"--start-offset {options.start_offset:g}: past the end of bag "
                             f"{self.path} ({self.info.duration_s:.3f} s long)")
        known = set(self.info.topics)
        for topic in options.topics or []:
            if topic not in known:
                raise InputError(f"--topics {topic}: not in bag {self.path} "
                                 f"(has {', '.join(sorted(known))})")
        if options.pace is not None:
            if options.pace not in known:
                raise InputError(f"--pace {options.pace}: not in bag {self.path} "
                                 f"(has {', '.join(sorted(known))})")
            if options.pace in (options.topics or []):
                raise InputError(f"--pace {options.pace}: also in --topics; pace on what the "
                                 "live nodes answer, not on what this replay publishes")
            if not options.pace_timeout > 0:
                raise InputError(f"--pace-timeout {options.pace_timeout}: must be > 0")
        self.result = PlayResult()
        self.publishers: dict[str, Any] = {}
        # topics recorded under an older definition of their type: bytes converted to today's
        self.transcoders: dict[str, Callable[[bytes], bytes]] = {}
        self._clock_pub: Any = None
        self._make_publishers()
        self._pacer: Pacer | None = None
        self._stream: Overtaking | None = None
        self._answers = 0
        if options.pace is not None:
            self._start_pacing(options.pace)

    def _make_publishers(self) -> None:
        from idiotypic_robot.bag.msgdefs import resolve_message_type

        wanted = set(self.options.topics) if self.options.topics else None
        for topic, info in self.info.topics.items():
            if (wanted is not None and topic not in wanted) or topic == self.options.pace:
                continue  # the paced topic comes from the live nodes
            if self.options.clock_hz is not None and topic == "/clock":
                self.result.skipped_topics[topic] = "replaced by --clock"
                continue
            try:
                msg_type = resolve_message_type(info.type_name)
            except InputError as exc:
                self.result.skipped_topics[topic] = str(exc)
                continue
            convert = transcoder(info.type_name, info.schema_encoding, info.schema_text)
            if convert is not None:
                self.transcoders[topic] = convert
                print(f"idiotypic bag play: {topic}: recorded with an older definition of "
                      f"{info.type_name}; converting to the installed one", file=sys.stderr)
            profile = qosmod.offer_for_playback(info.qos_profiles)
            name = self.options.remap.get(topic, topic)
            self.publishers[topic] = self.node.create_publisher(
                msg_type, name, qosmod.to_rclpy(profile))
            self.result.published[topic] = 0
        if self.options.clock_hz is not None:
            from rosgraph_msgs.msg import Clock

            self._clock_pub = self.node.create_publisher(
                Clock, self.options.remap.get("/clock", "/clock"), 10)
        for topic, why in self.result.skipped_topics.items():
            print(f"idiotypic bag play: not playing {topic}: {why}", file=sys.stderr)

    def _start_pacing(self, topic: str) -> None:
        from rclpy.executors import SingleThreadedExecutor

        from idiotypic_robot.bag.msgdefs import resolve_message_type

        start = self._first_ns()
        with BagReader(self.path) as reader:
            self._pacer = Pacer(reader.messages([topic], start_ns=start))
        info = self.info.topics[topic]
        profile = qosmod.request_for_offers(info.qos_profiles, len(self._pacer.times) or 1)

        def answered(_data: bytes) -> None:
            self._answers += 1

        self._pace_sub = self.node.create_subscription(
            resolve_message_type(info.type_name), topic, answered, qosmod.to_rclpy(profile),
            raw=True)
        self._executor = SingleThreadedExecutor(context=self.node.context)
        self._executor.add_node(self.node)

    def _wait_for_answers(self, msg: RawMessage) -> float:
        """Hold `msg` until the live graph has answered as often as before it was recorded;
        returns the wall seconds waited (the schedule moves by them)."""
        if self._pacer is None:
            return 0.0
        assert self._stream is not None  # made with the pacer (_play_once)
        needed = self._pacer.needed(msg)
        start = self.now()
        deadline = start + self.options.pace_timeout
        while self._answers < needed:
            held = self.now() - start >= OVERTAKE_AFTER
            for early in self._stream.overtaking(msg, self._answers, held):
                self._publish(early)
                self.result.overtaken += 1
            if self.now() > deadline:
                print(f"idiotypic bag play: warning: {self.options.pace} answered "
                      f"{self._answers} times, {needed} recorded before this message; no answer "
                      f"for {self.options.pace_timeout:g} s, pacing stopped", file=sys.stderr)
                self._pacer = None
                break
            self._executor.spin_once(timeout_sec=0.01)
        return self.now() - start

    def _first_ns(self) -> int:
        """Log time from which the bag is played (its start + --start-offset)."""
        return self.info.start_ns + int(self.options.start_offset * 1e9)

    def _publish(self, msg: RawMessage) -> None:
        convert = self.transcoders.get(msg.topic)
        self.publishers[msg.topic].publish(msg.data if convert is None else convert(msg.data))
        self.result.published[msg.topic] += 1

    def _messages(self) -> Iterator[RawMessage]:
        start = self._first_ns()
        with BagReader(self.path) as reader:
            messages = reader.messages(list(self.publishers), start_ns=start)
            window = int(self.options.pace_window * 1e9)
            # Paced: in publication order. Else by log time: a recorder that took a message
            # late wrote it after later ones (its log time is still right).
            yield from reorder(messages, window, None if self._pacer is not None
                               else lambda m: m.log_time_ns)

    def _publish_clock(self, bag_ns: int) -> None:
        from rosgraph_msgs.msg import Clock

        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(max(0, bag_ns), 1_000_000_000)
        self._clock_pub.publish(msg)

    def play(self) -> PlayResult:
        """Play once (or until interrupted with --loop); returns counts and lateness."""
        opts = self.options
        interactive = opts.interactive
        if interactive is None:
            interactive = sys.stdin.isatty()
        self._wait_for_subscribers(opts.wait_subscribers)
        time.sleep(opts.delay)
        try:
            with Keyboard(interactive) as keys, quiet_interpreter():
                while True:
                    self._play_once(keys)
                    self.result.loops += 1
                    if not opts.loop:
                        break
        except KeyboardInterrupt:
            self.result.interrupted = True
        finally:
            if opts.progress:
                print(file=sys.stderr) if sys.stderr.isatty() else None
            time.sleep(opts.linger)
        return self.result

    def _wait_for_subscribers(self, timeout: float) -> None:
        """Replaying into nodes: a message sent before its reader matched would be lost."""
        deadline = time.monotonic() + timeout
        missing = list(self.publishers) if timeout > 0 else []
        while missing and time.monotonic() < deadline:
            missing = [t for t, pub in self.publishers.items() if pub.get_subscription_count() == 0]
            if missing:
                time.sleep(0.02)
        if missing:
            print(f"idiotypic bag play: warning: no subscriber after {timeout:g} s on "
                  f"{', '.join(missing)}; playing anyway", file=sys.stderr)
        if self._pacer is not None:  # an answer sent before we matched would never be counted
            timeout = max(timeout, self.options.pace_timeout)
            deadline = time.monotonic() + timeout
            while self._pace_sub.get_publisher_count() == 0 and time.monotonic() < deadline:
                time.sleep(0.02)
            if self._pace_sub.get_publisher_count() == 0:
                print(f"idiotypic bag play: warning: nothing publishes {self.options.pace} "
                      f"after {timeout:g} s; pacing may wait for answers that never come",
                      file=sys.stderr)

    def _play_once(self, keys: Keyboard) -> None:
        with ReadAhead(self._messages()) as reading:
            self._stream = (Overtaking(iter(reading), self._pacer) if self._pacer is not None
                            else None)
            self._play_messages(self._stream or iter(reading), keys)

    def _play_messages(self, messages: Iterator[RawMessage], keys: Keyboard) -> None:
        opts = self.options
        first_ns = self._first_ns()
        end_ns = self.info.end_ns
        span = max(1, end_ns - first_ns)
        # The first message read before the clock starts: skipping to --start-offset scans
        # the file, and that time must not make every message late.
        first = next(messages, None)
        t0 = self.now()
        paused_at: float | None = None
        clock_period = 1.0 / opts.clock_hz if opts.clock_hz else None
        next_clock = t0
        next_progress = t0
        bag_now = first_ns
        tty = sys.stderr.isatty()

        def bag_time_at(wall: float) -> int:
            return first_ns + int((wall - t0) * opts.rate * 1e9)

        for msg in itertools.chain([first] if first is not None else [], messages):
            due = t0 + (msg.log_time_ns - first_ns) / 1e9 / opts.rate
            while True:
                wall = self.now()
                key = keys.key()
                if key == " ":
                    if paused_at is None:
                        paused_at = wall
                    else:
                        t0 += wall - paused_at
                        next_clock += wall - paused_at
                        due += wall - paused_at
                        paused_at = None
                if paused_at is not None:
                    if opts.progress and tty and wall >= next_progress:
                        self._progress("PAUSED ", bag_now, first_ns, span)
                        next_progress = wall + 0.25
                    time.sleep(0.02)
                    continue
                if clock_period is not None and wall >= next_clock:
                    self._publish_clock(min(bag_time_at(wall), end_ns))
                    next_clock += clock_period
                    if next_clock < wall:  # fell behind: do not burst
                        next_clock = wall + clock_period
                if opts.progress and tty and wall >= next_progress:
                    self._progress("RUNNING", bag_now, first_ns, span)
                    next_progress = wall + 0.25
                remaining = due - wall
                if remaining <= 0:
                    break
                collect_if_due(remaining)
                wake = min(due, next_clock if clock_period else due, next_progress)
                sleep_for = wake - wall - SPIN_MARGIN
                if sleep_for > 0:
                    time.sleep(min(sleep_for, 0.05 if keys.enabled else sleep_for))
            waited = self._wait_for_answers(msg)
            t0 += waited
            next_clock += waited
            due += waited
            self._publish(msg)
            self.result.lateness.append(self.now() - due)
            bag_now = msg.log_time_ns
        if opts.progress:
            self._progress("DONE   ", end_ns, first_ns, span)

    def _progress(self, state: str, bag_ns: int, first_ns: int, span: int) -> None:
        done = (bag_ns - first_ns) / span
        total = sum(self.result.published.values())
        line = (f"[{state}] bag time {bag_ns / 1e9:.3f} s  elapsed {(bag_ns - first_ns) / 1e9:.1f}"
                f" / {span / 1e9:.1f} s ({100 * max(0.0, min(1.0, done)):.0f}%)  "
                f"rate {self.options.rate:g}  messages {total}")
        if sys.stderr.isatty():
            print("\r" + line + "\x1b[K", end="", file=sys.stderr, flush=True)
        elif state.startswith("DONE"):
            print(line, file=sys.stderr, flush=True)


def play_bag(path: str | Path, options: PlayOptions, node_name: str = "_idiotypic_bag_play",
             ) -> PlayResult:
    """Own context + node, play, shut down (what `idiotypic bag play` runs)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from idiotypic_robot.discovery import default_discovery_range

    default_discovery_range()
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(node_name, context=context)
    try:
        player = Player(node, path, options)
        return player.play()
    finally:
        with contextlib.suppress(Exception):
            node.destroy_node()
        rclpy.try_shutdown(context=context)
