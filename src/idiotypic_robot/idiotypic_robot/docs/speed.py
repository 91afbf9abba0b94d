"""The speed figures the docs quote, each from one source: the kept `make bench` record.

`make bench` keeps what every benchmark printed in build/bench/last.json (benchmarks/record.py);
`.venv/bin/python -m benchmarks.speed_table` copies it to docs/speed/bench.json, writes the
whole table of docs/speed.md from it and then these blocks. Each block quotes the lines of that
one record it names (QUOTES: benchmark and the start of its line), as printed, after the run's
date, commit, core count and load average; no page states a speed figure anywhere else
(test/test_docs_speed.py). A benchmark whose output no longer has a quoted line makes the
block an error, not a stale figure.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.paths import share_dir

RECORD = ("docs", "speed", "bench.json")
# (benchmark, start of the line) of each line a block quotes
HEADLINES = (
    ("headless", "headless S3 run:"),
    ("whole", "idiotypic run "),
    ("whole", "idiotypic launch "),
    ("whole", "idiotypic experiment"),
    ("core", "S3 selection step"),
    ("launch", "real-time launch:"),
    ("calibration", "2 trials x 30 runs (up to 1200 s sim each), 2 workers, batch 2"),
    ("soak", "soak:"),
)
EXPERIMENTS = (
    ("experiments", "24 runs (300 s sim each), 1 worker"),
    ("experiments", "24 runs (300 s sim each), 2 worker"),
    ("whole", "idiotypic experiment"),
)
CALIBRATION = (
    ("calibration", "2 trials x 30 runs (up to 1200 s sim each), 2 workers, batch 1"),
    ("calibration", "2 trials x 30 runs (up to 1200 s sim each), 2 workers, batch 2"),
)
EVOLVE = (("evolve", "2 generations x 4"),)


def load_record() -> dict[str, Any]:
    path = share_dir().joinpath(*RECORD)
    try:
        record = json.loads(path.read_text())
        for key in ("started", "finished", "commit", "cores", "load_before", "load_after",
                    "sections"):
            record[key]
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(f"{path}: not a `make bench` record ({exc})") from None
    return record


def section_lines(record: dict[str, Any], name: str) -> list[str]:
    for section in record["sections"]:
        if section["name"] == name:
            return [line.strip() for line in section["lines"] if line.strip()]
    raise InputError(f"{'/'.join(RECORD)}: no benchmark {name!r} in the run of "
                     f"{record['started']}")


def line(record: dict[str, Any], name: str, start: str) -> str:
    """The one line benchmark `name` printed that begins with `start`."""
    found = [ln for ln in section_lines(record, name) if ln.startswith(start)]
    if len(found) != 1:
        raise InputError(f"{'/'.join(RECORD)}: benchmark {name!r} of the run of "
                         f"{record['started']} printed {len(found)} lines beginning "
                         f"{start!r} (a block quotes one)")
    return found[0]


def _load(values: Sequence[float]) -> str:
    return f"{values[0]:.1f}" if values else "?"


def provenance(record: dict[str, Any], where: str) -> str:
    """Which run: its date, commit, cores and load average (1 min) before and after; `where`
    says where all its lines are."""
    day, start = record["started"].split(" ", 1) if " " in record["started"] else ("", "")
    end = record["finished"].removeprefix(day).strip() if day else record["finished"]
    return (f"the `make bench` run of {day} {start} to {end} (commit {record['commit']}, "
            f"{record['cores']} cores, load average {_load(record['load_before'])} before and "
            f"{_load(record['load_after'])} after; every line it printed: {where})")


def quote(lines: Sequence[tuple[str, str]], where: str) -> Callable[[], str]:
    """A block quoting `lines` of the kept record, as printed, after which run it was."""

    def render() -> str:
        record = load_record()
        head = f"From {provenance(record, where)}:"
        return "\n".join([head, ""] + [f"- `{name}`: {line(record, name, start)}"
                                       for name, start in lines])

    return render


def blocks() -> dict[str, dict[str, Callable[[], str]]]:
    """Page -> block name -> generator, for idiotypic_robot.docs.BLOCKS and speed_table."""
    return {
        "docs/speed.md": {"speed-headlines": quote(HEADLINES, "the table below")},
        "docs/reproducing.md": {"experiment-speed": quote(EXPERIMENTS, "[speed.md](speed.md)")},
        "docs/calibration.md": {"calibration-speed": quote(CALIBRATION, "[speed.md](speed.md)")},
        "docs/beyond/evolved-paratopes.md": {
            "evolve-speed": quote(EVOLVE, "[speed.md](../speed.md)")},
    }
