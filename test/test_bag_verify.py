"""The launcher's check of a recording (bag/verify.py): a finalised bag whose CRCs match is
counted from its summary, with the very counts, span and verdict a read of every record
gives; one changed byte anywhere before the summary, or a bag without a data-section CRC, is
read record by record instead (and a damaged one is named incomplete). No ROS graph."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.writer import Writer
from test_bag_damage import _chunks, write_run_bag

from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.bag.verify import checked_summary, verify_recording


def full_scan(path: Path) -> tuple[dict[str, int], int, int]:
    with BagReader(path) as reader:
        info = reader.info()
    return ({t: i.count for t, i in info.topics.items() if i.count}, info.start_ns,
            info.end_ns)


@pytest.fixture
def bag(tmp_path: Path) -> tuple[Path, dict[str, int]]:
    path = tmp_path / "run.mcap"
    return path, write_run_bag(path)


def test_the_summary_gives_what_reading_every_record_gives(bag: tuple[Path, dict[str, int]]
                                                           ) -> None:
    path, counts = bag
    checked = checked_summary(path)
    assert checked is not None and checked == full_scan(path)
    assert {t: checked[0][t] for t in counts} == counts
    verdict = verify_recording(path, counts)
    assert verdict.complete and verdict.finalised
    assert verdict.messages == sum(checked[0].values())
    assert verdict.span == "t 1.000-41.000 s"
    short = dict(counts, **{"/odom": counts["/odom"] + 1})
    assert verify_recording(path, short).problems == [
        f"/odom: {counts['/odom']} of the {counts['/odom'] + 1} messages the sim published"]


def test_one_changed_byte_is_read_record_by_record(bag: tuple[Path, dict[str, int]]) -> None:
    path, counts = bag
    offset, length, _messages = _chunks(path)[3]
    data = bytearray(path.read_bytes())
    data[offset + length // 2] ^= 0xFF  # inside a chunk's compressed records
    path.write_bytes(bytes(data))
    assert checked_summary(path) is None
    verdict = verify_recording(path, counts)
    assert not verdict.complete and not verdict.finalised
    assert any("damaged" in p for p in verdict.problems)


def test_a_bag_without_a_data_crc_is_read_record_by_record(tmp_path: Path) -> None:
    path = tmp_path / "plain.mcap"
    with path.open("wb") as f:
        w = Writer(f)  # the mcap library's defaults: no data-section CRC
        w.start(profile="ros2", library="test")
        schema = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        channel = w.register_channel("/chatter", "cdr", schema)
        for i in range(5):
            w.add_message(channel, log_time=10**9 + i, data=b"\x00\x01\x00\x00\x01\x00\x00\x00"
                          b"\x00", publish_time=10**9 + i)
        w.finish()
    assert checked_summary(path) is None
    verdict = verify_recording(path, {"/chatter": 5})
    assert verdict.complete and verdict.messages == 5
