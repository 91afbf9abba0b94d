"""A chunked MCAP writer with a lean per-message path (bag/writer.py lays rosbag2's conventions
on it).

The file has the layout of the MCAP specification and of mcap-python's writer with chunking,
zstd, CRCs and every index: magic, header, then chunks (each holding the schema and channel
records registered since the last, and messages) each followed by its message indexes;
metadata records between chunks; data end with the data section's CRC; a summary (schemas,
channels, statistics, chunk indexes, metadata indexes, summary offsets) whose CRC the footer
holds. Records other than messages are encoded by mcap-python's record classes; a message is
one struct pack into the open chunk (mcap-python's writer builds a record object, updates
statistics and an index object per message: most of a recorder's time in Python).
"""

from __future__ import annotations

import struct
import zlib
from collections import defaultdict
from typing import IO

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

MAGIC = b"\x89MCAP0\r\n"
COMPRESSION = "zstd"
# A message record: opcode, record length, then channel id, sequence, log and publish time.
MESSAGE_HEAD = struct.Struct("<BQHIQQ")
MESSAGE_FIXED = MESSAGE_HEAD.size - 9  # bytes of the record's content before its data
FOOTER_HEAD = struct.Struct("<BQQQ")  # opcode, length, summary start, summary offset start
FOOTER_LENGTH = 8 + 8 + 4


class McapWriter:
    """Write an MCAP file to `stream` (a binary file object; not closed here)."""

    def __init__(self, stream: IO[bytes], chunk_size: int) -> None:
        self._stream = stream
        self._chunk_size = chunk_size
        self._position = 0  # bytes written to the file
        self._data_crc = 0  # CRC32 of every byte before the data end record
        self._chunk = bytearray()
        self._chunk_start = self._chunk_end = 0
        self._chunk_messages = 0
        self._index: defaultdict[int, list[tuple[int, int]]] = defaultdict(list)
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: defaultdict[int, int] = defaultdict(int)
        self._start_time = self._end_time = 0
        self._messages = 0

    # -- records outside chunks ----------------------------------------------------------------
    def _write(self, data: bytes | bytearray, crc: bool = True) -> None:
        self._stream.write(data)
        self._position += len(data)
        if crc:
            self._data_crc = zlib.crc32(data, self._data_crc)

    def _record(self, record: object) -> int:
        """Write one record (an mcap.records object) now; its length in bytes."""
        builder = RecordBuilder()
        record.write(builder)  # type: ignore[attr-defined]
        data = builder.end()
        self._write(data)
        return len(data)

    def start(self, profile: str, library: str) -> None:
        self._write(MAGIC)
        self._record(Header(profile=profile, library=library))

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A metadata record, written now (the open chunk, if any, follows it)."""
        offset = self._position
        length = self._record(Metadata(name=name, metadata=dict(data)))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=length, name=name))

    # -- chunk contents ------------------------------------------------------------------------
    def _chunk_record(self, record: object) -> None:
        builder = RecordBuilder()
        record.write(builder)  # type: ignore[attr-defined]
        self._chunk += builder.end()

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._chunk_record(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str]) -> int:
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id,
                          metadata=dict(metadata))
        self._channels.append(channel)
        self._chunk_record(channel)
        return channel.id

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int) -> None:
        chunk = self._chunk
        if self._chunk_messages == 0:
            self._chunk_start = self._chunk_end = log_time
        elif log_time < self._chunk_start:
            self._chunk_start = log_time
        elif log_time > self._chunk_end:
            self._chunk_end = log_time
        self._index[channel_id].append((log_time, len(chunk)))
        chunk += MESSAGE_HEAD.pack(Opcode.MESSAGE, MESSAGE_FIXED + len(data), channel_id, 0,
                                   log_time, publish_time)
        chunk += data
        self._chunk_messages += 1
        self._counts[channel_id] += 1
        if len(chunk) > self._chunk_size:
            self.finish_chunk()

    def finish_chunk(self) -> None:
        """Write the open chunk (if it holds a message) and its message indexes."""
        if self._chunk_messages == 0:
            return
        records = bytes(self._chunk)
        if self._messages == 0 or self._chunk_start < self._start_time:
            self._start_time = self._chunk_start
        self._end_time = max(self._end_time, self._chunk_end)
        self._messages += self._chunk_messages
        compressed = zstandard.compress(records)
        chunk_offset = self._position
        chunk_length = self._record(Chunk(
            compression=COMPRESSION, data=compressed, message_start_time=self._chunk_start,
            message_end_time=self._chunk_end, uncompressed_crc=zlib.crc32(records),
            uncompressed_size=len(records)))
        index_start = self._position
        offsets = {}
        for channel_id, entries in self._index.items():
            offsets[channel_id] = self._position
            self._record(MessageIndex(channel_id=channel_id, records=entries))
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=self._chunk_start, message_end_time=self._chunk_end,
            chunk_start_offset=chunk_offset, chunk_length=chunk_length,
            message_index_offsets=offsets, message_index_length=self._position - index_start,
            compression=COMPRESSION, compressed_size=len(compressed),
            uncompressed_size=len(records)))
        self._chunk = bytearray()
        self._index = defaultdict(list)
        self._chunk_messages = 0

    def flush(self) -> None:
        """Close the open chunk and hand what is written to the OS."""
        self.finish_chunk()
        self._stream.flush()

    # -- end -----------------------------------------------------------------------------------
    def finish(self) -> None:
        """The last chunk, data end, summary and footer (the stream is left open)."""
        self.finish_chunk()
        self._record(DataEnd(data_section_crc=self._data_crc))
        summary_start = self._position
        summary = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: int, records: list[object]) -> None:
            start = summary.count
            for record in records:
                record.write(summary)  # type: ignore[attr-defined]
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                         group_length=summary.count - start))

        group(Opcode.SCHEMA, list(self._schemas))
        group(Opcode.CHANNEL, list(self._channels))
        group(Opcode.STATISTICS, [Statistics(
            message_count=self._messages, schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=0,
            metadata_count=len(self._metadata_indexes), chunk_count=len(self._chunk_indexes),
            message_start_time=self._start_time, message_end_time=self._end_time,
            channel_message_counts=dict(self._counts))])
        group(Opcode.CHUNK_INDEX, list(self._chunk_indexes))
        group(Opcode.ATTACHMENT_INDEX, [])
        group(Opcode.METADATA_INDEX, list(self._metadata_indexes))
        offset_start = summary_start + summary.count
        for offset in offsets:
            offset.write(summary)
        data = summary.end()
        crc = zlib.crc32(FOOTER_HEAD.pack(Opcode.FOOTER, FOOTER_LENGTH, summary_start,
                                          offset_start), zlib.crc32(data))
        self._write(data, crc=False)
        footer = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=offset_start,
               summary_crc=crc).write(footer)
        self._write(footer.end(), crc=False)
        self._write(MAGIC, crc=False)
