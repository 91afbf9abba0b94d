"""What one `python -m benchmarks` run printed, kept as data: build/bench/last.json (a run of
every benchmark, as `make bench`) or build/bench/partial.json (some of them).

Every line a benchmark prints is kept (as well as printed), with the benchmark's name and wall
time, the machine (cores, CPU model, load average before and after) and the commit. The
speed table of docs/speed.md, and every speed figure another page quotes, is generated from such
a record (benchmarks/speed_table.py, idiotypic_robot.docs.speed), so its figures come from one
run and are given once.
"""

from __future__ import annotations

import io
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

ROOT = Path(__file__).resolve().parent.parent
LAST = ROOT / "build" / "bench" / "last.json"  # the last run of every benchmark
PARTIAL = ROOT / "build" / "bench" / "partial.json"  # the last run of some of them


@dataclass
class Section:
    name: str
    seconds: float = 0.0
    failed: bool = False
    lines: list[str] = field(default_factory=list)


@dataclass
class Record:
    started: str
    commit: str
    cores: int | None
    cpu: str
    load_before: list[float]
    complete: bool  # every benchmark module ran (not only those named)
    reference_ms_before: float  # REFERENCE_LOOP's time: the machine's speed at the start
    sections: list[Section] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)
    finished: str = ""
    load_after: list[float] = field(default_factory=list)
    reference_ms_after: float = 0.0


class Tee(io.TextIOBase):
    """Writes through to `out` and keeps the complete lines in `lines`."""

    def __init__(self, out: TextIO, lines: list[str]) -> None:
        self.out, self.lines, self.partial = out, lines, ""

    def write(self, text: str) -> int:
        self.out.write(text)
        *done, self.partial = (self.partial + text).split("\n")
        self.lines.extend(line.rstrip() for line in done)
        return len(text)

    def flush(self) -> None:
        self.out.flush()


REFERENCE_LOOP = 300_000  # iterations of a fixed pure-Python loop, timed before and after
REFERENCE_REPEAT = 5


def reference_ms() -> float:
    """Median wall ms of REFERENCE_LOOP iterations of a fixed loop: the same code on the same
    machine takes the same time unless the machine itself got slower (a shared host's CPU)."""
    times = []
    for _ in range(REFERENCE_REPEAT):
        started = time.perf_counter()
        total = 0
        for i in range(REFERENCE_LOOP):
            total += i * i % 7
        times.append(time.perf_counter() - started)
    return round(sorted(times)[REFERENCE_REPEAT // 2] * 1e3, 1)


def _commit() -> str:
    try:
        head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=10, check=True)
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head.stdout.strip() + ("+changes" if dirty.stdout.strip() else "")


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def start(complete: bool) -> Record:
    return Record(started=time.strftime("%Y-%m-%d %H:%M"), commit=_commit(),
                  cores=os.cpu_count(), cpu=_cpu(),
                  load_before=[round(v, 2) for v in os.getloadavg()], complete=complete,
                  reference_ms_before=reference_ms())


def section(record: Record, name: str) -> tuple[Section, Tee]:
    """A new section; print through the returned Tee while the benchmark runs."""
    s = Section(name)
    record.sections.append(s)
    return s, Tee(sys.stdout, s.lines)


def finish(record: Record, path: Path | None = None) -> Path:
    path = path or (LAST if record.complete else PARTIAL)
    record.finished = time.strftime("%Y-%m-%d %H:%M")
    record.load_after = [round(v, 2) for v in os.getloadavg()]
    record.reference_ms_after = reference_ms()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(asdict(record), indent=1, default=str) + "\n")
    tmp.replace(path)
    return path


def load(path: Path) -> Record:
    doc = json.loads(path.read_text())
    sections = [Section(**s) for s in doc.pop("sections")]
    return Record(**doc, sections=sections)
