"""`idiotypic bag info|record|recover|play|report`: recorded runs (rosbag2-style MCAP files,
or bag folders holding one).

info, recover and report need no ROS graph; record (cli/bag_record.py) records a running one;
play publishes onto it. A file whose writer was killed is read transparently up to its last
intact record (a warning says how much).
"""

from __future__ import annotations

import argparse
import sys
from datetime import datetime
from typing import TYPE_CHECKING

from idiotypic_robot.cli.argtypes import non_negative_float, positive_float
from idiotypic_robot.errors import InputError

if TYPE_CHECKING:
    from idiotypic_robot.bag.reader_types import Recovery

DEFAULT_CLOCK_HZ = 40.0  # rosbag2's default --clock frequency


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("bag", help="inspect, recover, replay and report on bags")
    sub = parser.add_subparsers(dest="bag_command", required=True, metavar="SUBCOMMAND")

    p = sub.add_parser("info", help="the run (world, system, seed, paratope, lockstep, "
                       "sensor_rate), duration, times, per-topic type, count, rate and QoS")
    p.add_argument("file")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="every run metadata value, full QoS and type hashes")
    p.set_defaults(func=cmd_info)

    from idiotypic_robot.cli import bag_record

    bag_record.add_parser(sub)

    p = sub.add_parser("recover", help="write a clean, indexed copy of an interrupted bag")
    p.add_argument("file")
    p.add_argument("-o", "--output", help="output file (default FILE stem + .recovered.mcap)")
    p.add_argument("-f", "--force", action="store_true", help="overwrite the output")
    p.set_defaults(func=cmd_recover)

    from idiotypic_robot.bag.play import PlayOptions

    p = sub.add_parser("play", help="republish with the recorded QoS and timing")
    p.add_argument("file")
    p.add_argument("--rate", "-r", type=positive_float, default=1.0, help="speed factor")
    p.add_argument("--loop", "-l", action="store_true", help="start again at the end")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="only these topics")
    p.add_argument("--start-offset", type=non_negative_float, default=0.0, metavar="S",
                   help="skip the first S seconds of bag time")
    p.add_argument("--clock", nargs="?", type=positive_float, const=DEFAULT_CLOCK_HZ,
                   metavar="HZ", help=f"publish /clock from bag time (default {DEFAULT_CLOCK_HZ:g}"
                   " Hz when given without a value)")
    p.add_argument("--remap", nargs="+", default=[], metavar="FROM:=TO", help="rename topics")
    p.add_argument("--delay", type=non_negative_float, default=0.5, metavar="S",
                   help="wait S seconds after creating publishers (discovery)")
    p.add_argument("--wait-for-subscribers", type=non_negative_float, default=0.0,
                   metavar="S", help="first wait (up to S s) until every played topic has a "
                   "subscriber (replaying into nodes); then --delay")
    p.add_argument("--pace", metavar="TOPIC", help="hold each message until the live nodes "
                   "have answered on TOPIC (e.g. /arbiter/state) as often as when it was "
                   "recorded: a replay into slow nodes loses nothing")
    p.add_argument("--pace-timeout", type=positive_float, default=PlayOptions.pace_timeout,
                   metavar="S", help="give up pacing after S s without an answer (default "
                   f"{PlayOptions.pace_timeout:g})")
    p.add_argument("--no-progress", action="store_true", help="no progress line")
    from idiotypic_robot.cli import foxglove_options

    foxglove_options.add_argument(p, "instead of the ROS graph, play to Foxglove (play, pause, "
                                  "seek, speed from its playback bar)")
    p.set_defaults(func=cmd_play)

    p = sub.add_parser("report", help="summary JSON and PNG plots of a recorded run")
    p.add_argument("file")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the report files")
    p.set_defaults(func=cmd_report)


def _time(ns: int) -> str:
    """Like ros2 bag info: local date and the raw seconds (sim time shows as 1970)."""
    when = datetime.fromtimestamp(ns / 1e9)
    sec, nsec = divmod(ns, 1_000_000_000)
    return f"{when:%b %d %Y %H:%M:%S}.{nsec:09d} ({sec}.{nsec:09d})"


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024
    return f"{n} B"


def _warn_recovery(rec: Recovery | None, command: str) -> None:
    """One warning line for a file that was not read whole (offsets and time span)."""
    if rec is not None and not rec.complete:
        print(f"idiotypic bag {command}: warning: {rec.describe()}", file=sys.stderr)


RUN_FIELDS = ("world", "system", "seed", "paratope_file", "lockstep", "sensor_rate")


def _run_line(meta: dict[str, str]) -> str:
    """The run a bag holds, from its `idiotypic_run` metadata (-v: every key)."""
    from pathlib import Path

    if not meta:
        return "- (no idiotypic_run metadata: not recorded by `idiotypic launch --record`)"
    values = {key: meta.get(key) or "-" for key in RUN_FIELDS}
    if values["paratope_file"] != "-":
        values["paratope_file"] = Path(values["paratope_file"]).name
    return ", ".join(f"{key.removesuffix('_file')} {value}" for key, value in values.items())


def cmd_info(args: argparse.Namespace) -> int:
    from idiotypic_robot.bag import qos as qosmod
    from idiotypic_robot.bag.reader import BagReader
    from idiotypic_robot.bag.writer import RUN_METADATA

    with BagReader(args.file) as reader:
        info = reader.info()
    _warn_recovery(info.recovery, "info")
    width = max([len(t) for t in info.topics] + [5])
    lines = [
        f"Files:             {info.path}",
        f"Bag size:          {_size(info.size)}",
        "Storage id:        mcap",
        f"Profile:           {info.profile}",
        f"Library:           {info.library}",
        f"State:             {info.recovery.describe()}",
        f"Duration:          {info.duration_s:.9f}s",
        f"Start:             {_time(info.start_ns)}",
        f"End:               {_time(info.end_ns)}",
        f"Messages:          {info.message_count}",
        f"Run:               {_run_line(info.metadata.get(RUN_METADATA, {}))}",
    ]
    if args.verbose:
        lines += [f"  {key}: {value}" for key, value in
                  sorted(info.metadata.get(RUN_METADATA, {}).items())]
    lines.append(f"Topic information: {len(info.topics)} topics")
    for t in sorted(info.topics.values(), key=lambda t: t.topic):
        profiles = t.qos_profiles
        qos = qosmod.offered(profiles)
        lines.append(
            f"  Topic: {t.topic:<{width}} | Type: {t.type_name} | Count: {t.count} | "
            f"Frequency: {t.frequency:.2f} Hz | Serialization Format: {t.message_encoding} | "
            f"QoS: {qos}")
        if args.verbose:
            lines.append(f"      Schema encoding: {t.schema_encoding}, "
                         f"{len(t.schema_text)} characters; type hash: {t.type_hash or '-'}")
            lines.extend("      " + row for row in qosmod.profiles_to_yaml(profiles).split("\n")
                         if row)
    print("\n".join(lines))
    return 0


def cmd_recover(args: argparse.Namespace) -> int:
    from idiotypic_robot.bag.reader import recover

    rec = recover(args.file, args.output, overwrite=args.force)
    from pathlib import Path

    out = Path(args.output) if args.output else Path(args.file).with_name(
        Path(args.file).stem + ".recovered.mcap")
    print(f"recovered {rec.messages} messages covering {rec.span()} into {out}")
    for gap in rec.gaps:
        print(f"idiotypic bag recover: note: {gap.describe()}", file=sys.stderr)
    if rec.error:
        print(f"idiotypic bag recover: note: input stopped being readable at {rec.error}",
              file=sys.stderr)
    return 0


def _play_foxglove(args: argparse.Namespace, port: int) -> int:
    from idiotypic_robot.bag.foxglove_play import play_to_foxglove
    from idiotypic_robot.bag.play import PlayOptions

    graph_only = {"--clock": args.clock is not None, "--remap": bool(args.remap),
                  "--wait-for-subscribers": args.wait_for_subscribers > 0}
    for flag, given in graph_only.items():
        if given:
            raise InputError(f"{flag}: only for playing onto the ROS graph, not with --foxglove")
    options = PlayOptions(rate=args.rate, loop=args.loop, topics=args.topics,
                          start_offset=args.start_offset, progress=False)
    result = play_to_foxglove(args.file, options, port)
    print(f"published {sum(result.published.values())} messages on {len(result.published)} "
          "topics to Foxglove", file=sys.stderr)
    return 0


def cmd_play(args: argparse.Namespace) -> int:
    from idiotypic_robot.bag.play import PlayOptions, parse_remaps, play_bag
    from idiotypic_robot.cli.foxglove_options import requested_port

    port = requested_port(args)
    if port is not None:
        return _play_foxglove(args, port)

    options = PlayOptions(
        rate=args.rate, loop=args.loop, topics=args.topics, start_offset=args.start_offset,
        clock_hz=args.clock, remap=parse_remaps(args.remap), delay=args.delay,
        wait_subscribers=args.wait_for_subscribers, pace=args.pace,
        pace_timeout=args.pace_timeout, progress=not args.no_progress)
    result = play_bag(args.file, options)
    total = sum(result.published.values())
    if result.lateness:
        late = sorted(result.lateness)
        median = late[len(late) // 2] * 1e3
        p99 = late[min(len(late) - 1, int(0.99 * len(late)))] * 1e3
        timing = f"; lateness median {median:.3f} ms, p99 {p99:.3f} ms"
    else:
        timing = ""
    if result.overtaken:  # the recorder wrote them late: sent as soon as their answers came
        timing += f"; {result.overtaken} sent ahead of their place in the file"
    print(f"published {total} messages on {len(result.published)} topics{timing}",
          file=sys.stderr)
    return 130 if result.interrupted else 0


def cmd_report(args: argparse.Namespace) -> int:
    from idiotypic_robot.bag.report import extract_run, write_report

    data = extract_run(args.file)
    files, rec = write_report(args.file, args.out, data)
    _warn_recovery(rec, "report")
    for kind, path in files.items():
        print(f"{kind}: {path}")
    for note in data.notes():
        print(f"note: {note}", file=sys.stderr)
    return 0


__all__ = ["InputError", "register"]
