"""Every speed figure the docs give has one source, the kept `make bench` record
(docs/speed/bench.json): each generated speed block names the record's run (date, commit,
cores, load average) and quotes its lines as printed, so each figure in it equals the record's;
no page quotes a speed figure (a number with 'x real time', 'runs/min', 's wall', ...) outside
a generated block; `benchmarks.speed_table` rewrites the blocks from the record it keeps."""

from __future__ import annotations

import io
import json
import re
import shutil
from dataclasses import asdict
from pathlib import Path

import pytest

from benchmarks import record as bench_record
from benchmarks import speed_table
from idiotypic_robot import docs
from idiotypic_robot.docs import speed
from idiotypic_robot.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
KEPT = ROOT / "docs" / "speed" / "bench.json"
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")), ROOT / "worlds" / "README.md",
         ROOT / "config" / "experiments" / "README.md"]
# A speed figure: a number followed by what a benchmark measures.
FIGURE = re.compile(r"""\d(?:[\d.,]*\d)?\s?x\s+real[- ]time
    | \b\d(?:[\d.]*\d)?x(?!\w)
    | \d\s?(?:runs|trials|evaluations|generations|msg|messages|ticks|cases)/(?:min|s)\b
    | \d\s(?:s|min|minutes|seconds)\s+(?:of\s+)?wall\b
    | \d\swall\s(?:s|seconds)\b
    | \d\ss\s+of\s+wall\s+time
    | \d%\s+of\s+a\s+core""", re.X | re.I)
# Not speed figures: settings measured in wall seconds.
NOT_FIGURES = {
    "docs/bags.md": ["(0.5 s wall) of data"],  # flush_period
    "docs/topics.md": ["over the last 5 wall s"],  # the progress line's window
}
GENERATED = re.compile(r"<!-- BEGIN GENERATED ([\w-]+).*?<!-- END GENERATED \1 -->"
                       rf"|{re.escape(speed_table.BEGIN)}.*?{re.escape(speed_table.END)}", re.S)


def _kept() -> dict:
    return json.loads(KEPT.read_text())


def _speed_blocks() -> list[tuple[str, str, str]]:
    """(page, block name, text) of every speed block in the committed pages."""
    out = []
    for rel, blocks in speed.blocks().items():
        text = (ROOT / rel).read_text()
        for name in blocks:
            found = re.search(rf"<!-- BEGIN GENERATED {name}\b[^>]*-->\n(.*?)<!-- END GENERATED "
                              rf"{name} -->", text, re.S)
            assert found, (rel, name)
            out.append((rel, name, found[1]))
    return out


def test_each_speed_block_names_the_records_run() -> None:
    rec = _kept()
    day, start = rec["started"].split(" ")
    for rel, name, text in _speed_blocks():
        head = text.splitlines()[0]
        assert f"run of {day} {start} to " in head and rec["finished"].split(" ")[1] in head
        assert f"commit {rec['commit']}, {rec['cores']} cores" in head, (rel, name)
        assert f"load average {rec['load_before'][0]:.1f} before and " \
            f"{rec['load_after'][0]:.1f} after" in head, (rel, name)


def test_each_quoted_line_and_figure_is_the_records() -> None:
    """Every bullet is a line of the record's section of that name, and every speed figure in a
    block is in the record, as printed."""
    rec = _kept()
    printed = {s["name"]: [ln.strip() for ln in s["lines"]] for s in rec["sections"]}
    everything = "\n".join(ln for lines in printed.values() for ln in lines)
    quoted = 0
    for rel, name, text in _speed_blocks():
        for bench, line in re.findall(r"^- `(\w+)`: (.*)$", text, re.M):
            assert line in printed[bench], (rel, name, line)
            quoted += 1
        for figure in FIGURE.findall(text):
            assert figure in everything, (rel, name, figure)
    assert quoted >= 10
    headless = next(ln for ln in printed["headless"] if ln.startswith("headless S3 run:"))
    assert headless in {name: text for _, name, text in _speed_blocks()}["speed-headlines"]


def test_no_page_quotes_a_speed_figure_outside_a_generated_block() -> None:
    found = []
    for page in PAGES:
        rel = str(page.relative_to(ROOT))
        text = GENERATED.sub("", page.read_text())
        for allowed in NOT_FIGURES.get(rel, []):
            assert allowed in text, (rel, allowed)  # a stale exception is removed
            text = text.replace(allowed, "")
        found += [f"{rel}: {m}" for m in FIGURE.findall(text)]
    assert found == []


def test_the_check_finds_what_the_pages_had() -> None:
    """The pattern catches the figures the pages used to copy by hand."""
    old = ("gave 3207x, 3399x; 9.2 s wall = 131.1x; 786.4 runs/min; (60 runs, 1 min 44 s wall); "
           "**1669x real time in all**; 13.7 evaluations/min; 4 043 s of wall time")
    assert len(FIGURE.findall(old)) == 9


def test_a_quoted_line_missing_from_the_record_is_an_error(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    rec = _kept()
    for section in rec["sections"]:
        if section["name"] == "headless":
            section["lines"] = [ln for ln in section["lines"] if "headless S3 run:" not in ln]
    (tmp_path / "docs" / "speed").mkdir(parents=True)
    (tmp_path / "docs" / "speed" / "bench.json").write_text(json.dumps(rec))
    monkeypatch.setattr(speed, "share_dir", lambda: tmp_path)
    with pytest.raises(InputError, match="printed 0 lines beginning 'headless S3 run:'"):
        speed.quote(speed.HEADLINES, "x")()


def _new_run() -> bench_record.Record:
    """A whole record like the kept one but with other figures and another date."""
    rec = bench_record.load(KEPT)
    rec.started, rec.finished = "2027-01-02 10:00", "2027-01-02 10:14"
    rec.load_before, rec.load_after = [0.3, 0.2, 0.1], [1.1, 0.9, 0.5]
    for section in rec.sections:
        section.lines = [re.sub(r"= \d+x real time", "= 2610x real time",
                                re.sub(r"\d+\.\d runs/min$", "658.0 runs/min", ln))
                         for ln in section.lines]
    return rec


def test_speed_table_rewrites_every_speed_block(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """`.venv/bin/python -m benchmarks.speed_table` of a new record: its table and every page's
    speed blocks quote the new run, with its date and load."""
    for rel in speed.blocks():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, tmp_path / rel)
    kept = tmp_path / "docs" / "speed" / "bench.json"
    for module in (docs, speed):
        monkeypatch.setattr(module, "share_dir", lambda: tmp_path)
    monkeypatch.setattr(speed_table, "KEPT", kept)
    monkeypatch.setattr(speed_table, "ROOT", tmp_path)
    monkeypatch.setattr("sys.stdout", io.StringIO())
    source = tmp_path / "last.json"
    source.write_text(json.dumps(asdict(_new_run())))
    page = tmp_path / "docs" / "speed.md"
    assert speed_table.main(["--from", str(source), "--page", str(page)]) == 0
    assert docs.stale(tmp_path, only=speed.blocks()) == []
    for rel in speed.blocks():
        text = (tmp_path / rel).read_text()
        assert "run of 2027-01-02 10:00 to 10:14" in text, rel
        assert "load average 0.3 before and 1.1 after" in text, rel
    # The headless line, rewritten (met or missed as the kept run had it).
    assert "= 2610x real time (target >= 2000x: " in page.read_text()
    assert "658.0 runs/min" in (tmp_path / "docs" / "reproducing.md").read_text()
