"""The speed table of docs/speed.md is one `make bench` run: the kept record, rendered; partial or
failed runs are refused."""

from __future__ import annotations

import io
import json
from dataclasses import asdict
from pathlib import Path

import pytest

from benchmarks import record, speed_table

ROOT = Path(__file__).resolve().parent.parent


def _record(complete: bool = True, failed: bool = False) -> record.Record:
    run = record.start(complete=complete)
    for name, lines in [("core", ["S3 selection step: median 15.1 us", "  detail | piped"]),
                        ("sim", [])]:
        section, tee = record.section(run, name)
        tee.out = io.StringIO()
        tee.write("\n".join(lines) + ("\n" if lines else ""))
        section.seconds, section.failed = 0.3, failed and name == "sim"
    return run


def test_tee_keeps_whole_lines_and_passes_everything_on() -> None:
    lines: list[str] = []
    out = io.StringIO()
    tee = record.Tee(out, lines)
    tee.write("a b")
    tee.write("c\nd\n")
    tee.write("e")
    assert out.getvalue() == "a bc\nd\ne" and lines == ["a bc", "d"]


def test_record_round_trips_and_renders_every_line(tmp_path: Path) -> None:
    path = record.finish(_record(), tmp_path / "last.json")
    loaded = record.load(path)
    assert asdict(loaded) == json.loads(path.read_text())
    table = speed_table.render(loaded, "kept.json")
    assert "| `core` | 0.3 | S3 selection step: median 15.1 us |" in table
    assert "|  |  | detail / piped |" in table  # a '|' would split the cell
    assert "| `sim` | 0.3 | (nothing printed) |" in table
    assert f"commit {loaded.commit}" in table and "kept in `kept.json`" in table


def test_block_is_replaced_between_its_markers() -> None:
    text = f"intro\n{speed_table.BEGIN}\nold\n{speed_table.END}\nafter\n"
    assert speed_table.replace_block(text, "new") == (
        f"intro\n{speed_table.BEGIN}\nnew\n{speed_table.END}\nafter\n")
    with pytest.raises(ValueError, match="needs one"):
        speed_table.replace_block("no markers", "new")


@pytest.mark.parametrize(("complete", "failed", "why"), [
    (False, False, "only some benchmarks ran"), (True, True, "sim failed")])
def test_partial_or_failed_runs_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                            complete: bool, failed: bool, why: str) -> None:
    path = record.finish(_record(complete, failed), tmp_path / "run.json")
    page = tmp_path / "speed.md"
    page.write_text(f"{speed_table.BEGIN}\n{speed_table.END}\n")
    assert speed_table.main(["--from", str(path), "--page", str(page)]) == 2
    err = capsys.readouterr().err
    assert why in err and len(err.strip().splitlines()) == 1
    assert page.read_text() == f"{speed_table.BEGIN}\n{speed_table.END}\n"


def test_speed_page_table_is_the_kept_run() -> None:
    """docs/speed.md's block is exactly the rendering of docs/speed/bench.json."""
    kept = record.load(speed_table.KEPT)
    assert kept.complete and not any(s.failed for s in kept.sections)
    page = speed_table.PAGE.read_text()
    block = page.split(speed_table.BEGIN, 1)[1].split(speed_table.END, 1)[0]
    assert block.strip() == speed_table.render(kept, "docs/speed/bench.json").strip()
