"""Read rosbag2-style MCAP files without ROS: channels, schemas, raw and decoded messages.

Reading is a linear scan of the data section, record by record, so it works the same on a
finished file and on one whose writer was killed (no summary, possibly a torn last record).
A damaged record in the middle (a chunk whose bytes fail to decompress or fail their CRC, a
record whose length is garbage) is skipped: the scan resynchronises at the next record
boundary, or at the next intact chunk found by searching forward, and goes on, so every intact
chunk after the damage is read. `recovery` says what was read: bytes, the time span covered,
each skipped gap (byte offsets and, when the chunk header survived, the time span lost) and
where the scan stopped. A file with no readable message, or that is not MCAP at all, is an
InputError. `recover(src, dst)` writes a clean, indexed copy of everything readable.
"""

from __future__ import annotations

import io
import struct
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema, Statistics
from mcap.stream_reader import breakup_chunk

from idiotypic_robot.bag import qos as qosmod
from idiotypic_robot.bag.mcap_writer import MAGIC  # the format's one statement of it
from idiotypic_robot.bag.reader_types import BagInfo, Gap, RawMessage, Recovery, TopicInfo
from idiotypic_robot.errors import InputError

_RECORD_HEAD = struct.Struct("<BQ")
_FOOTER_LEN = 9 + 20  # opcode + length + (summary_start, summary_offset_start, crc)
_OPCODES = frozenset(int(op) for op in Opcode)


class _Broken(Exception):
    """A record that is cut short or fails its checks (internal)."""

    def __init__(self, message: str, span: tuple[int, int] | None = None) -> None:
        super().__init__(message)
        self.span = span  # a damaged chunk's message time range, if its header was read


def bag_file(path: str | Path) -> Path:
    """The MCAP file of `path`: itself, or the one file a rosbag2 bag folder holds (as `ros2
    bag record -o NAME` and `idiotypic bag record` write it: NAME/NAME_0.mcap, metadata.yaml)."""
    path = Path(path)
    if not path.is_dir():
        return path
    files = sorted(path.glob("*.mcap"))
    if len(files) == 1:
        return files[0]
    if not files:
        raise InputError(f"bag {path}: a folder with no .mcap file in it")
    raise InputError(f"bag {path}: a folder of {len(files)} .mcap files (a split bag): give "
                     f"one of them, e.g. {files[0]}")


class BagReader:
    """A rosbag2-style MCAP file (or a bag folder holding one) opened for reading (context
    manager)."""

    def __init__(self, path: str | Path) -> None:
        self.path = bag_file(path)
        try:
            self._file = open(self.path, "rb")  # noqa: SIM115 - closed in close()
        except FileNotFoundError:
            raise InputError(f"bag {self.path}: no such file") from None
        except IsADirectoryError:
            raise InputError(f"bag {self.path}: is a directory, expected an .mcap file") from None
        except OSError as exc:
            raise InputError(f"bag {self.path}: cannot open ({exc.strerror})") from None
        self.size = self.path.stat().st_size
        head = self._file.read(len(MAGIC))
        if head != MAGIC:
            self.close()
            what = "empty file" if not head else "bad magic bytes"
            raise InputError(f"bag {self.path}: not an MCAP file ({what})")
        self.footer = self._has_footer()
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metadata: dict[str, dict[str, str]] = {}
        self.header: Header | None = None
        self.recovery: Recovery | None = None
        # Read the header now so that a file torn inside it fails at open.
        self._file.seek(len(MAGIC))
        try:
            record = self._next_record(self._file)
        except _Broken as exc:
            self.close()
            raise InputError(f"bag {self.path}: corrupt or truncated header ({exc})") from None
        if not isinstance(record, Header):
            self.close()
            raise InputError(f"bag {self.path}: first record is not an MCAP header")
        self.header = record

    # -- low level --------------------------------------------------------------------------
    def _has_footer(self) -> bool:
        if self.size < 2 * len(MAGIC) + _FOOTER_LEN:
            return False
        self._file.seek(self.size - len(MAGIC) - _FOOTER_LEN)
        tail = self._file.read(_FOOTER_LEN + len(MAGIC))
        if tail[-len(MAGIC):] != MAGIC:
            return False
        opcode, length = _RECORD_HEAD.unpack_from(tail)
        return opcode == Opcode.FOOTER and length == 20

    def _next_record(self, f: io.BufferedReader) -> Any:
        """Read one record at the current position; None for a skipped kind; _Broken if torn."""
        start = f.tell()
        head = f.read(9)
        if len(head) < 9:
            raise _Broken(f"record header cut short at byte {start}")
        opcode, length = _RECORD_HEAD.unpack(head)
        if length > self.size - start - 9:
            raise _Broken(f"record at byte {start} claims {length} bytes, file ends first")
        body = f.read(length)
        if len(body) < length:
            raise _Broken(f"record at byte {start} cut short")
        stream = ReadDataStream(io.BytesIO(body))
        try:
            if opcode == Opcode.HEADER:
                return Header.read(stream)
            if opcode == Opcode.SCHEMA:
                return Schema.read(stream)
            if opcode == Opcode.CHANNEL:
                return Channel.read(stream)
            if opcode == Opcode.MESSAGE:
                return Message.read(stream, length)
            if opcode == Opcode.CHUNK:
                return Chunk.read(stream)
            if opcode == Opcode.METADATA:
                return Metadata.read(stream)
            if opcode == Opcode.STATISTICS:
                return Statistics.read(stream)
            if opcode == Opcode.FOOTER:
                return Footer.read(stream)
            if opcode == Opcode.DATA_END:
                return Opcode.DATA_END
        except (McapError, struct.error, UnicodeDecodeError, ValueError) as exc:
            raise _Broken(f"record at byte {start} (opcode {opcode:#x}) is malformed: "
                          f"{exc or type(exc).__name__}") from None
        if opcode == 0 or (0x10 <= opcode < 0x80):
            raise _Broken(f"record at byte {start} has invalid opcode {opcode:#x}")
        return None

    @staticmethod
    def _chunk_records(chunk: Chunk, offset: int) -> list[Any]:
        try:
            return breakup_chunk(chunk, validate_crc=True)
        except Exception as exc:  # zstd/lz4 errors, CRC mismatch, torn inner records
            raise _Broken(f"chunk at byte {offset} is damaged: {exc or type(exc).__name__}",
                          (chunk.message_start_time, chunk.message_end_time)) from None

    def _record_at(self, pos: int) -> bool:
        """A plausible record (known opcode, length inside the file) starts at `pos`."""
        if pos == self.size:
            return True
        self._file.seek(pos)
        head = self._file.read(9)
        if len(head) < 9:
            return False
        opcode, length = _RECORD_HEAD.unpack(head)
        return opcode in _OPCODES and length <= self.size - pos - 9

    def _resync(self, pos: int, exc: _Broken) -> Gap | None:
        """Where to go on after a broken record at `pos`: its end if its framing is intact,
        else the next intact chunk; None if nothing readable follows."""
        self._file.seek(pos)
        head = self._file.read(9)
        if len(head) == 9:
            opcode, length = _RECORD_HEAD.unpack(head)
            nxt = pos + 9 + length
            if opcode in _OPCODES and nxt <= self.size and nxt > pos and self._record_at(nxt):
                span = exc.span or (None, None)
                return Gap(pos, nxt, str(exc), *span)
        found = self._find_chunk(pos + 1)
        if found is None:
            return None
        return Gap(pos, found, str(exc))

    def _find_chunk(self, start: int) -> int | None:
        """Offset of the next chunk record at or after `start` that decodes and passes its CRC."""
        import mmap

        if start >= self.size:
            return None
        with mmap.mmap(self._file.fileno(), 0, access=mmap.ACCESS_READ) as mm:
            pos = mm.find(bytes([Opcode.CHUNK]), start)
            while pos >= 0:
                if pos + 9 <= self.size:
                    _, length = _RECORD_HEAD.unpack_from(mm, pos)
                    if length <= self.size - pos - 9:
                        try:
                            chunk = Chunk.read(ReadDataStream(io.BytesIO(
                                mm[pos + 9:pos + 9 + length])))
                            breakup_chunk(chunk, validate_crc=True)
                            return pos
                        except Exception:  # not a chunk after all: keep looking
                            pass
                pos = mm.find(bytes([Opcode.CHUNK]), pos + 1)
        return None

    def _scan(self) -> Iterator[Any]:
        """Records of the file in order (chunk contents expanded), summary records included;
        damaged records are skipped (see the module docstring), each as a Gap."""
        f = self._file
        pos = len(MAGIC)
        messages = 0
        good_end = pos
        error: str | None = None
        in_summary = False
        gaps: list[Gap] = []
        first_ns: int | None = None
        last_ns = 0
        while pos < self.size:
            f.seek(pos)
            try:
                record = self._next_record(f)
                end = f.tell()
                if isinstance(record, Footer):
                    good_end = end + len(MAGIC)
                    break
                if record is Opcode.DATA_END:
                    in_summary = True
                    good_end = pos = end
                    continue
                inner = self._chunk_records(record, pos) if isinstance(record, Chunk) \
                    else [record]
                known = set(self.channels) | {c.id for c in inner if isinstance(c, Channel)}
                for item in inner:
                    if isinstance(item, Message) and in_summary:
                        raise _Broken(f"message record at byte {pos} after the data end")
                    if isinstance(item, Message) and item.channel_id not in known:
                        raise _Broken(f"message at byte {pos} names unknown channel "
                                      f"{item.channel_id}")
            except _Broken as exc:
                gap = None if in_summary else self._resync(pos, exc)
                if gap is None:
                    error = str(exc)
                    break
                gaps.append(gap)
                pos = gap.end
                continue
            for item in inner:
                if isinstance(item, Schema):
                    self.schemas.setdefault(item.id, item)
                elif isinstance(item, Channel):
                    self.channels.setdefault(item.id, item)
                elif isinstance(item, Metadata):
                    self.metadata[item.name] = dict(item.metadata)
                elif isinstance(item, Message):
                    messages += 1
                    first_ns = item.log_time if first_ns is None else min(first_ns,
                                                                          item.log_time)
                    last_ns = max(last_ns, item.log_time)
                yield item
            good_end = pos = end
        self.recovery = Recovery(self.footer, good_end, self.size, messages, error, gaps,
                                 first_ns, last_ns if first_ns is not None else None)
        if messages == 0 and (error or gaps):
            why = error or gaps[0].reason
            raise InputError(f"bag {self.path}: truncated or corrupt, no message readable: {why}")

    # -- public API -------------------------------------------------------------------------
    def messages(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[RawMessage]:
        """Raw messages in file order (= receive order for our recorder), optionally filtered.

        After the iterator is exhausted `recovery` tells whether the scan stopped early.
        """
        wanted = set(topics) if topics is not None else None
        for record in self._scan():
            if not isinstance(record, Message):
                continue
            channel = self.channels[record.channel_id]
            if wanted is not None and channel.topic not in wanted:
                continue
            if start_ns is not None and record.log_time < start_ns:
                continue
            if end_ns is not None and record.log_time >= end_ns:
                continue
            yield RawMessage(channel.topic, record.log_time, record.publish_time, record.data,
                             record.channel_id)

    def decoded(self, topics: Iterable[str] | None = None) -> Iterator[tuple[RawMessage, Any]]:
        """(raw, decoded) pairs; decoding generated from the bag's own ros2msg schemas."""
        from mcap_ros2.decoder import DecoderFactory

        factory = DecoderFactory()
        decoders: dict[int, Any] = {}
        for raw in self.messages(topics):
            decoder = decoders.get(raw.channel_id)
            if decoder is None:
                channel = self.channels[raw.channel_id]
                schema = self.schemas.get(channel.schema_id)
                try:
                    decoder = factory.decoder_for(channel.message_encoding, schema)
                except Exception as exc:
                    raise InputError(f"bag {self.path}: topic {channel.topic}: cannot parse "
                                     f"schema ({exc})") from None
                if decoder is None:
                    raise InputError(f"bag {self.path}: topic {channel.topic}: no ros2msg/cdr "
                                     "schema to decode it")
                decoders[raw.channel_id] = decoder
            try:
                yield raw, decoder(raw.data)
            except Exception as exc:
                raise InputError(f"bag {self.path}: topic {raw.topic}: message at "
                                 f"t={raw.log_time_ns} ns does not decode ({exc})") from None

    def topic_info(self, channel: Channel) -> TopicInfo:
        schema = self.schemas.get(channel.schema_id)
        meta = channel.metadata
        profiles = qosmod.profiles_from_yaml(
            meta.get("offered_qos_profiles", ""),
            where=f"bag {self.path}: topic {channel.topic}: offered_qos_profiles")
        return TopicInfo(
            channel_id=channel.id,
            topic=channel.topic,
            type_name=schema.name if schema else "",
            schema_encoding=schema.encoding if schema else "",
            schema_text=schema.data.decode("utf-8", "replace") if schema else "",
            message_encoding=channel.message_encoding,
            qos_profiles=profiles,
            type_hash=meta.get("topic_type_hash", ""),
        )

    def info(self) -> BagInfo:
        """Scan the whole file: per-topic counts, times and QoS, and the recovery state."""
        first: int | None = None
        last = 0
        count = 0
        stats: dict[int, list[int]] = {}
        for record in self._scan():
            if isinstance(record, Message):
                t = record.log_time
                first = t if first is None else min(first, t)
                last = max(last, t)
                count += 1
                s = stats.setdefault(record.channel_id, [0, t, t])
                s[0] += 1
                s[1] = min(s[1], t)
                s[2] = max(s[2], t)
        topics: dict[str, TopicInfo] = {}
        for channel in self.channels.values():
            info = self.topic_info(channel)
            if channel.id in stats:
                info.count, info.first_ns, info.last_ns = stats[channel.id]
            topics[channel.topic] = info
        assert self.recovery is not None and self.header is not None
        return BagInfo(self.path, self.header.profile, self.header.library, self.size,
                       first or 0, last, count, topics, self.recovery, dict(self.metadata))

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def recover(src: str | Path, dst: str | Path | None = None, overwrite: bool = False) -> Recovery:
    """A clean, indexed copy of every readable message of `src` (see bag/recover.py)."""
    from idiotypic_robot.bag.recover import recover_bag

    return recover_bag(src, dst, overwrite)


__all__ = ["BagReader", "bag_file", "recover"]
