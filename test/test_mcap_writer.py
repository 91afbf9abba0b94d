"""bag/mcap_writer.py writes the bytes mcap-python's writer writes (chunked, zstd, every index,
data and summary CRCs) for the same calls: topics registered mid-recording, chunks closed by
size and by flushes, metadata at start and end; and mcap's reader checks every CRC of it."""

from __future__ import annotations

import io
import random

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from idiotypic_robot.bag.mcap_writer import McapWriter

CHUNK = 4096  # small, so a few hundred messages close many chunks by size


class _Reference:
    """mcap-python's Writer behind McapWriter's calls."""

    def __init__(self, stream: io.BytesIO) -> None:
        self.w = Writer(stream, chunk_size=CHUNK, compression=CompressionType.ZSTD,
                        enable_data_crcs=True)

    def start(self, profile: str, library: str) -> None:
        self.w.start(profile=profile, library=library)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self.w.add_metadata(name, data)

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        return self.w.register_schema(name=name, encoding=encoding, data=data)

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str]) -> int:
        return self.w.register_channel(topic=topic, message_encoding=message_encoding,
                                       schema_id=schema_id, metadata=metadata)

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int) -> None:
        self.w.add_message(channel_id=channel_id, log_time=log_time, data=data,
                           publish_time=publish_time)

    def flush(self) -> None:
        self.w.flush()

    def finish(self) -> None:
        self.w.finish()


def _record(writer: object, seed: int, flush_every: int) -> None:
    rng = random.Random(seed)
    w = writer
    w.start("ros2", "test")  # type: ignore[attr-defined]
    w.add_metadata("idiotypic_run", {"seed": str(seed)})  # type: ignore[attr-defined]
    schemas: dict[str, int] = {}
    channels: dict[str, int] = {}
    for i in range(600):
        topic = f"/t{rng.randrange(1 + min(i // 50, 6))}"  # new topics keep appearing
        kind = f"pkg/msg/T{int(topic[2:]) % 3}"
        if kind not in schemas:
            schemas[kind] = w.register_schema(kind, "ros2msg", kind.encode())  # type: ignore[attr-defined]
        if topic not in channels:
            channels[topic] = w.register_channel(  # type: ignore[attr-defined]
                topic, "cdr", schemas[kind], {"offered_qos_profiles": "", "n": str(i)})
        log = 10**9 + i * 10**7 + rng.randrange(-3 * 10**7, 3 * 10**7)  # not quite in order
        w.add_message(channels[topic], log, rng.randbytes(rng.randrange(0, 300)),  # type: ignore[attr-defined]
                      log - rng.randrange(10**6))
        if flush_every and i % flush_every == flush_every - 1:
            w.flush()  # type: ignore[attr-defined]
    w.add_metadata("rosbag2", {"serialized_metadata": "x: 1"})  # type: ignore[attr-defined]
    w.finish()  # type: ignore[attr-defined]


@pytest.mark.parametrize("flush_every", [0, 7, 97])
def test_same_bytes_as_mcap_python(flush_every: int) -> None:
    ours, theirs = io.BytesIO(), io.BytesIO()
    _record(McapWriter(ours, CHUNK), 3, flush_every)
    _record(_Reference(theirs), 3, flush_every)
    assert ours.getvalue() == theirs.getvalue()


def test_read_back_with_every_crc_checked() -> None:
    out = io.BytesIO()
    _record(McapWriter(out, CHUNK), 5, 0)
    out.seek(0)
    reader = make_reader(out, validate_crcs=True)
    summary = reader.get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == 600
    assert summary.statistics.chunk_count == len(summary.chunk_indexes) > 10
    assert sum(1 for _ in reader.iter_messages()) == 600
    assert [m.name for m in reader.iter_metadata()] == ["idiotypic_run", "rosbag2"]
