"""`bag recover`: a clean, indexed copy of everything readable in a damaged or unfinished bag."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mcap.records import Channel

from idiotypic_robot.bag.msgdefs import MessageDefinition
from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.bag.reader_types import Recovery
from idiotypic_robot.bag.writer import RUN_METADATA, BagWriter, check_output
from idiotypic_robot.errors import InputError
from idiotypic_robot.outputs import checked_output


def recover_bag(src: str | Path, dst: str | Path | None = None, overwrite: bool = False
                ) -> Recovery:
    """Write a clean, indexed copy of every readable message of `src` to `dst` (every intact
    chunk, also those after a damaged one), with the run's metadata.

    Default `dst`: `<src stem>.recovered.mcap` next to the source. The copy is written to
    `<dst stem>.partial.mcap` and renamed when complete (outputs.checked_output), so a
    failure (a full disk, an unreadable input) leaves no output behind. Returns what was read.
    """
    src = Path(src)
    dst = Path(dst) if dst is not None else src.with_name(src.stem + ".recovered.mcap")
    if dst.resolve() == src.resolve():
        raise InputError(f"bag recover: output {dst} is the input file")
    with BagReader(src) as reader:
        check_output(dst, min_free=2 * reader.size + 2**20, overwrite=overwrite)
        with checked_output(dst, "recovered bag") as partial:
            writer = None
            try:
                writer = _copy(reader, partial, RUN_METADATA)
            finally:
                if writer is not None:
                    writer.close()
        assert reader.recovery is not None
        return reader.recovery


def _copy(reader: BagReader, out: Path, run_metadata: str) -> Any:
    """Every readable message of `reader` into a new BagWriter at `out` (not yet closed)."""
    writer = None
    registered: set[int] = set()

    def add(channel: Channel) -> None:
        info = reader.topic_info(channel)
        writer.add_topic(channel.topic, info.type_name, info.qos_profiles, info.type_hash,
                         definition=MessageDefinition(info.type_name, info.schema_encoding,
                                                      info.schema_text))
        registered.add(channel.id)

    def open_writer() -> Any:
        # Opened at the first message: the run metadata record (written first) is known then.
        return BagWriter(out, overwrite=True, min_free=0, flush_period=1e9,
                         run_metadata=reader.metadata.get(run_metadata))

    for raw in reader.messages():
        if writer is None:
            writer = open_writer()
        if raw.channel_id not in registered:
            add(reader.channels[raw.channel_id])
        writer.write(raw.topic, raw.data, raw.log_time_ns, raw.publish_time_ns)
    if writer is None:
        writer = open_writer()
    # Channels with no messages are kept too (a topic seen but silent is information).
    for channel in reader.channels.values():
        if channel.id not in registered:
            add(channel)
    return writer
