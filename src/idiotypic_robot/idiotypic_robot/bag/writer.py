"""MCAP writer laid out as rosbag2's MCAP storage plugin writes (so ROS tools and Foxglove open it);
the file format itself is bag/mcap_writer.py's.

- header profile `ros2`, library naming this project;
- one schema per type: encoding `ros2msg`, the full concatenated definition (see msgdefs);
- one channel per topic: message encoding `cdr`, metadata `offered_qos_profiles` (YAML) and
  `topic_type_hash` (RIHS01_...);
- zstd chunks, closed when full *and* at least once per `flush_period` of wall time, then
  flushed to the OS, so a SIGKILL loses at most about that much data;
- summary, statistics and indexes at close, plus a `rosbag2` metadata record;
- optional run description (`run_metadata`): an `idiotypic_run` metadata record written at
  start (so it survives a SIGKILL) and the same pairs in rosbag2's `custom_data`.

No ROS import: the writer takes serialised CDR bytes and nanosecond timestamps.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import threading
import time
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from idiotypic_robot.bag import qos as qosmod
from idiotypic_robot.bag.mcap_writer import McapWriter
from idiotypic_robot.bag.msgdefs import MessageDefinition, full_definition
from idiotypic_robot.errors import InputError
from idiotypic_robot.outputs import WriteError, reason

PROFILE = "ros2"
MESSAGE_ENCODING = "cdr"
DEFAULT_CHUNK_SIZE = 768 * 1024  # bytes, rosbag2's MCAP default
DEFAULT_FLUSH_PERIOD = 0.5  # s of wall time between forced chunk closes
MIN_FREE_BYTES = 64 * 1024 * 1024  # refuse to start recording with less free space
RUN_METADATA = "idiotypic_run"  # metadata record: world, seed, system, paratope of the run


def library_string() -> str:
    """Writer identification stored in the MCAP header."""
    try:
        own = version("idiotypic_robot")
    except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
        own = "0.0.0"
    try:
        mcap_version = version("mcap")
    except PackageNotFoundError:  # pragma: no cover
        mcap_version = "?"
    return f"idiotypic_robot {own} bag writer (records encoded by mcap-python {mcap_version})"


def check_output(path: str | Path, min_free: int = MIN_FREE_BYTES, overwrite: bool = False) -> Path:
    """Fail early, with one line, if `path` cannot be written or its disk is (nearly) full."""
    out = Path(path).expanduser()
    if out.is_dir():
        raise InputError(f"bag output {out}: is a directory (give a file name ending in .mcap)")
    if out.exists() and not overwrite:
        raise InputError(f"bag output {out}: already exists (remove it or choose another name)")
    parent = out.parent if str(out.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"bag output {out}: cannot create folder {parent} ({exc.strerror})") \
            from None
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"bag output {out}: folder {parent} is not writable")
    free = shutil.disk_usage(parent).free
    if free < min_free:
        raise InputError(
            f"bag output {out}: only {free / 2**20:.1f} MiB free on its disk "
            f"(need at least {min_free / 2**20:.0f} MiB)")
    return out


@dataclass
class TopicEntry:
    """A topic registered in the bag."""

    channel_id: int
    topic: str
    type_name: str
    definition: MessageDefinition
    qos_profiles: list[dict[str, Any]]
    type_hash: str
    count: int = 0


@dataclass
class _Stats:
    start_ns: int | None = None
    end_ns: int = 0
    count: int = 0
    per_topic: dict[str, int] = field(default_factory=dict)


class BagWriter:
    """Thread-safe rosbag2-style MCAP writer of serialised (CDR) messages.

    Use as a context manager or call close(); close() writes the summary section.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_period: float = DEFAULT_FLUSH_PERIOD,
        overwrite: bool = False,
        min_free: int = MIN_FREE_BYTES,
        run_metadata: dict[str, str] | None = None,
    ) -> None:
        self.path = check_output(path, min_free=min_free, overwrite=overwrite)
        self.run_metadata = {str(k): str(v) for k, v in (run_metadata or {}).items()}
        try:
            self._file = open(self.path, "wb")  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise WriteError(f"bag output {self.path}: {reason(exc)}", reason(exc)) from None
        # zstd chunks, every index, data and summary CRCs (bag/verify.py counts from the summary)
        self._writer = McapWriter(self._file, chunk_size)
        try:
            self._writer.start(profile=PROFILE, library=library_string())
            if self.run_metadata:
                self._writer.add_metadata(RUN_METADATA, self.run_metadata)
            self._file.flush()
        except OSError as exc:
            with contextlib.suppress(OSError):
                self._file.close()
            raise WriteError(f"bag output {self.path}: cannot write ({reason(exc)})",
                             reason(exc)) from None
        self._lock = threading.Lock()
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, TopicEntry] = {}
        self._stats = _Stats()
        self.flush_period = flush_period
        self._last_flush = time.monotonic()
        self._closed = False

    # -- registration ---------------------------------------------------------------------
    def add_topic(
        self,
        topic: str,
        type_name: str,
        qos_profiles: list[dict[str, Any]] | None = None,
        type_hash: str = "",
        definition: MessageDefinition | None = None,
    ) -> TopicEntry:
        """Register `topic` (idempotent: the first registration wins)."""
        with self._lock:
            if topic in self.topics:
                return self.topics[topic]
            definition = definition or full_definition(type_name)
            schema_id = self._schemas.get(type_name)
            if schema_id is None:
                schema_id = self._writer.register_schema(
                    name=type_name, encoding=definition.encoding,
                    data=definition.text.encode("utf-8"))
                self._schemas[type_name] = schema_id
            profiles = list(qos_profiles or [])
            channel_id = self._writer.register_channel(
                topic=topic,
                message_encoding=MESSAGE_ENCODING,
                schema_id=schema_id,
                metadata={
                    "offered_qos_profiles": qosmod.profiles_to_yaml(profiles),
                    "topic_type_hash": type_hash,
                },
            )
            entry = TopicEntry(channel_id, topic, type_name, definition, profiles, type_hash)
            self.topics[topic] = entry
            return entry

    # -- data -----------------------------------------------------------------------------
    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Append one serialised message. `log_time_ns` is the receive time (node clock)."""
        with self._lock:
            if self._closed:
                raise RuntimeError("bag writer is closed")
            entry = self.topics[topic]
            self._writer.add_message(
                entry.channel_id, log_time_ns, data,
                log_time_ns if publish_time_ns is None else publish_time_ns)
            entry.count += 1
            stats = self._stats
            stats.count += 1
            if stats.start_ns is None or log_time_ns < stats.start_ns:
                stats.start_ns = log_time_ns
            stats.end_ns = max(stats.end_ns, log_time_ns)
            if time.monotonic() - self._last_flush >= self.flush_period:
                self._flush_locked()

    def tick(self) -> None:
        """Flush if the last flush is older than flush_period (call from a wall-time timer)."""
        with self._lock:
            if not self._closed and time.monotonic() - self._last_flush >= self.flush_period:
                self._flush_locked()

    def flush(self) -> None:
        """Close the open chunk and hand everything to the OS."""
        with self._lock:
            if not self._closed:
                self._flush_locked()

    def _flush_locked(self) -> None:
        try:
            self._writer.flush()
        except OSError as exc:
            raise WriteError(f"bag output {self.path}: write failed ({reason(exc)})",
                             reason(exc)) from None
        self._last_flush = time.monotonic()

    @property
    def message_count(self) -> int:
        return self._stats.count

    def close(self) -> None:
        """Write the last chunk, the rosbag2 metadata record, summary and footer. If they
        cannot be written (a full disk), WriteError names the file as partial: it holds every
        chunk flushed before, which `idiotypic bag recover` copies into a complete bag."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                self._writer.add_metadata("rosbag2", {"serialized_metadata": self._metadata()})
                self._writer.finish()
                self._file.flush()
                if self.path.is_file():  # a device (/dev/null) has nothing to sync
                    os.fsync(self._file.fileno())
            except OSError as exc:
                raise WriteError(
                    f"bag output {self.path}: partial: its end could not be written "
                    f"({reason(exc)}); `idiotypic bag recover {self.path}` copies the messages "
                    "it holds", reason(exc)) from None
            finally:
                with contextlib.suppress(OSError):  # the error above is the one that matters
                    self._file.close()

    def _metadata(self) -> str:
        """rosbag2's metadata.yaml content (what `ros2 bag info` shows), YAML."""
        import yaml

        stats = self._stats
        start = stats.start_ns or 0
        info = {
            "rosbag2_bagfile_information": {
                "version": 9,
                "storage_identifier": "mcap",
                "duration": {"nanoseconds": max(0, stats.end_ns - start)},
                "starting_time": {"nanoseconds_since_epoch": start},
                "message_count": stats.count,
                "topics_with_message_count": [
                    {
                        "topic_metadata": {
                            "name": e.topic,
                            "type": e.type_name,
                            "serialization_format": MESSAGE_ENCODING,
                            "offered_qos_profiles": e.qos_profiles,
                            "type_description_hash": e.type_hash,
                        },
                        "message_count": e.count,
                    }
                    for e in self.topics.values()
                ],
                "compression_format": "",
                "compression_mode": "",
                "relative_file_paths": [self.path.name],
                "files": [{
                    "path": self.path.name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": max(0, stats.end_ns - start)},
                    "message_count": stats.count,
                }],
                "custom_data": dict(self.run_metadata),
                "ros_distro": "jazzy",
            }
        }
        return yaml.safe_dump(info, sort_keys=False)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
