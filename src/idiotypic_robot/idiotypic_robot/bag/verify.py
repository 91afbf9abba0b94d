"""Is a recording what it should be? The launcher asks before it says "recorded".

A bag is complete when the recorder finalised it (footer and summary written, every record
intact) and it holds, per topic, exactly the messages the simulator says it published (the
counts of its final /run/status). A bag whose CRCs (data section and summary) match is
counted from its summary's statistics: a whole run's bag in milliseconds, where reading each
record took about 0.4 s.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.opcode import Opcode

from idiotypic_robot.bag.mcap_writer import MAGIC
from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.bag.reader_types import Recovery
from idiotypic_robot.errors import InputError


@dataclass
class Verdict:
    path: Path
    exists: bool
    problems: list[str] = field(default_factory=list)
    messages: int = 0
    clock_messages: int = 0  # /clock messages: 0 = the run never started ticking
    finalised: bool = False  # footer and summary written, every record intact
    span: str = ""  # the time span the bag holds, e.g. "t 1.000-113.000 s"

    @property
    def complete(self) -> bool:
        return self.exists and not self.problems


def verify_recording(path: str | Path, published: Mapping[str, int]) -> Verdict:
    """Compare the bag at `path` with the sim's per-topic counts `published`: from its summary
    when its CRCs say every byte is as written (`checked_summary`), else by reading every
    record (bag/reader.py, which also says what is damaged)."""
    path = Path(path)
    if not path.is_file():
        return Verdict(path, False, ["the file does not exist"])
    checked = checked_summary(path)
    if checked is not None:
        counts, first_ns, last_ns = checked
        out = Verdict(path, True, messages=sum(counts.values()),
                      clock_messages=counts.get("/clock", 0), finalised=True,
                      span=Recovery(True, 0, 0, 0, None, [], first_ns, last_ns).span())
        _compare(out, counts, published)
        return out
    try:
        with BagReader(path) as reader:
            info = reader.info()
    except InputError as exc:
        return Verdict(path, True, [str(exc)])
    out = Verdict(path, True, messages=info.message_count,
                  clock_messages=info.topics["/clock"].count if "/clock" in info.topics else 0,
                  finalised=info.recovery.complete, span=info.recovery.span())
    if not info.recovery.complete:
        out.problems.append(info.recovery.describe())
    _compare(out, {t: i.count for t, i in info.topics.items()}, published)
    return out


def _compare(out: Verdict, counts: Mapping[str, int], published: Mapping[str, int]) -> None:
    if not published:
        out.problems.append(f"it holds {out.span} and the run did not end while it recorded")
    for topic, sent in sorted(published.items()):
        got = counts.get(topic, 0)
        if got != sent:
            out.problems.append(f"{topic}: {got} of the {sent} messages the sim published")


_FOOTER = struct.Struct("<BQQQI")  # opcode, record length, summary_start, summary offsets, CRC
_DATA_END = struct.Struct("<BQI")  # opcode, record length, data_section_crc


def checked_summary(path: Path) -> tuple[dict[str, int], int, int] | None:
    """Messages per topic and the log-time span from the summary of a finalised bag whose
    data-section CRC (every byte before the summary; the writer's enable_data_crcs) and summary
    CRC both match; None when there is none or anything does not match."""
    from mcap.reader import make_reader

    magic = len(MAGIC)
    try:
        with path.open("rb") as f:
            size = f.seek(0, 2)
            footer_at = size - magic - _FOOTER.size
            if footer_at < magic + _DATA_END.size:
                return None
            f.seek(footer_at)
            opcode, _length, summary_at, _offsets, summary_crc = _FOOTER.unpack(
                f.read(_FOOTER.size))
            if opcode != Opcode.FOOTER or not summary_at or not summary_crc or \
                    f.read(magic) != MAGIC:
                return None
            f.seek(summary_at)
            summary_bytes = f.read(footer_at - summary_at + _FOOTER.size - 4)
            if zlib.crc32(summary_bytes) != summary_crc:
                return None
            data_end_at = summary_at - _DATA_END.size
            f.seek(data_end_at)
            opcode, _length, data_crc = _DATA_END.unpack(f.read(_DATA_END.size))
            f.seek(0)
            if opcode != Opcode.DATA_END or not data_crc or \
                    _crc_of(f, data_end_at) != data_crc:
                return None
            f.seek(0)
            summary = make_reader(f).get_summary()
    except (OSError, struct.error, ValueError):
        return None
    if summary is None or summary.statistics is None:
        return None
    stats = summary.statistics
    counts = {summary.channels[c].topic: n for c, n in stats.channel_message_counts.items()
              if c in summary.channels}
    return counts, stats.message_start_time, stats.message_end_time


def _crc_of(f: Any, length: int, block: int = 1 << 20) -> int:
    crc, left = 0, length
    while left > 0:
        data = f.read(min(block, left))
        if not data:
            return -1
        crc = zlib.crc32(data, crc)
        left -= len(data)
    return crc
