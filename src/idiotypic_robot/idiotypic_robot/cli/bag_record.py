"""`idiotypic bag record [-a] [-o NAME] [TOPICS...]`: record what a running graph publishes,
in the form of `ros2 bag record`, until Ctrl-C.

The recording is recorder_node's, the recorder `idiotypic launch --record` starts
(cli/launch_nodes.py): topics found as they appear, each subscribed with QoS matched to its
publishers, chunks flushed at least every flush_period, and at the end a complete bag
(summary, indexes, rosbag2 metadata). With -a it records every topic as the launch does,
/tf and /tf_static included (written from /odom and the sensor frames: the graph publishes no
/tf); with TOPICS, those topics alone. `-o NAME` names a bag folder as ros2 bag record does
(NAME/NAME_0.mcap and NAME/metadata.yaml) or, ending in .mcap, one file; without it the bag
goes to bags/rosbag2_<date>-<time>/. `bag info`, `report` and `play` take the folder or file.

Ctrl-C (or SIGINT/SIGTERM to this process) stops the recorder, which takes what is still
queued and writes the summary; then one line says what was recorded. Exit 0: a complete bag;
1: the recorder failed or left the bag incomplete; 2: bad input (one line, nothing started).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from idiotypic_robot.errors import InputError

DEFAULT_FOLDER = "bags"  # where a bag without -o goes
STOP_TIMEOUT_S = 20.0  # wall s the recorder gets to drain and write its summary


@dataclass(frozen=True)
class Layout:
    """Where a recording goes: the .mcap file, and the bag folder around it (None: a file)."""

    file: Path
    folder: Path | None

    @property
    def shown(self) -> Path:
        return self.folder or self.file


def layout(output: str | None, now: datetime) -> Layout:
    """NAME.mcap: that file; NAME: the folder NAME holding NAME_0.mcap (rosbag2's layout);
    none: DEFAULT_FOLDER/rosbag2_<date>-<time>/ (ros2 bag record's default name)."""
    if output is None:
        output = str(Path(DEFAULT_FOLDER) / f"rosbag2_{now:%Y_%m_%d-%H_%M_%S}")
    path = Path(output).expanduser()
    if not path.name or path.name in (".", ".."):
        raise InputError(f"-o {output}: give a bag name (a folder to create, or NAME.mcap)")
    if path.suffix == ".mcap":
        return Layout(path, None)
    return Layout(path / f"{path.name}_0.mcap", path)


def topic_choice(all_topics: bool, topics: list[str]) -> list[str]:
    """The topics named (absolute, each once), checked against -a."""
    from idiotypic_robot.cli.topic_graph import full_name

    if all_topics and topics:
        raise InputError(f"-a records every topic: give -a or topics ({topics[0]}, ...), "
                         "not both")
    if not all_topics and not topics:
        raise InputError("nothing to record: give the topics to record, or -a for all")
    return list(dict.fromkeys(full_name(t) for t in topics))


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "record", help="record a running graph's topics until Ctrl-C (as ros2 bag record)",
        description="Record what a running graph publishes into a bag, with the recorder "
        "`idiotypic launch --record` uses, until Ctrl-C: every topic (-a, /tf and /tf_static "
        "written from /odom as the launch writes them) or the TOPICS given. Exit 0: a "
        "complete bag; 1: the recorder failed; 2: bad input.")
    p.add_argument("topics", nargs="*", metavar="TOPIC", help="topics to record")
    p.add_argument("-a", "--all", action="store_true", dest="all_topics",
                   help="record every topic (but /parameter_events)")
    p.add_argument("-o", "--output", metavar="NAME",
                   help="bag folder to create (NAME/NAME_0.mcap, as ros2 bag record), or a "
                   f"file NAME.mcap (default {DEFAULT_FOLDER}/rosbag2_<date>-<time>)")
    p.add_argument("--use-sim-time", action="store_true",
                   help="log times on the graph's /clock instead of the wall clock")
    p.set_defaults(func=cmd_record)


def recorder_values(where: Layout, all_topics: bool, topics: list[str],
                    sim_time: bool) -> dict[str, object]:
    """recorder_node's -p values for this recording."""
    values: dict[str, object] = {"output": str(where.file), "all_topics": all_topics,
                                 "tf_from_odom": all_topics, "use_sim_time": sim_time}
    if topics:
        values["topics"] = topics
    return values


def _prepare(where: Layout) -> None:
    """Check the bag can be written (one line if not); make its folder."""
    from idiotypic_robot.bag.writer import check_output

    if where.folder is None:
        check_output(where.file)
        return
    if where.folder.exists():
        raise InputError(f"bag output {where.folder}: already exists (remove it or choose "
                         "another name)")
    try:
        where.folder.mkdir(parents=True)
    except OSError as exc:
        raise InputError(f"bag output {where.folder}: cannot create the folder "
                         f"({exc.strerror})") from None
    try:
        check_output(where.file)  # writable, space enough
    except InputError:
        where.folder.rmdir()
        raise


def cmd_record(args: argparse.Namespace) -> int:
    from idiotypic_robot.cli.child_commands import node_command
    from idiotypic_robot.cli.launch_nodes import RECORDER, ros_arguments
    from idiotypic_robot.cli.supervisor import ProcessGroup, ProcessSpec, describe_returncode

    topics = topic_choice(args.all_topics, args.topics)
    where = layout(args.output, datetime.now())
    _prepare(where)
    values = recorder_values(where, args.all_topics, topics, args.use_sim_time)
    spec = ProcessSpec(RECORDER, node_command(RECORDER, ros_args=ros_arguments([], values)))
    group = ProcessGroup([spec], stop_timeout=STOP_TIMEOUT_S)
    with group:
        outcome = group.wait()
    code = group.returncodes()[RECORDER]
    if outcome.reason == "died" and not where.file.is_file():
        if where.folder is not None and not any(where.folder.iterdir()):
            where.folder.rmdir()
        print(f"idiotypic bag record: recorder_node ended at start "
              f"({describe_returncode(code)}); nothing recorded", file=sys.stderr)
        return 2 if code == 2 else 1
    return _report(where, topics, code)


def _report(where: Layout, topics: list[str], code: int | None) -> int:
    """One line on what the bag holds (and a warning per named topic never recorded)."""
    from idiotypic_robot.bag.reader import BagReader
    from idiotypic_robot.cli.supervisor import describe_returncode

    with BagReader(where.file) as reader:
        info = reader.info()
        meta = reader.metadata.get("rosbag2", {}).get("serialized_metadata")
    if where.folder is not None and meta:
        (where.folder / "metadata.yaml").write_text(meta)
    for topic in topics:
        if topic not in info.topics:
            print(f"idiotypic bag record: warning: {topic}: not recorded (no publisher seen)",
                  file=sys.stderr)
    counted = sum(1 for t in info.topics.values() if t.count)
    state = "complete" if info.recovery.complete else info.recovery.describe()
    print(f"bag record: {where.shown}: {info.message_count} messages on {counted} of "
          f"{len(info.topics)} topics; {state}", file=sys.stderr)
    if not info.recovery.complete or code not in (0, None):
        print(f"idiotypic bag record: error: the recorder ended with "
              f"{describe_returncode(code)}; the bag is {state}", file=sys.stderr)
        return 1
    return 0
