"""What concentrations.png draws (issue 27 friction 10a): for S1, whose concentrations are held
at 1, one line and a title saying why; for S3, the antibodies that won most often, a panel
each titled with its wins (at most pictures.TOP_CONCENTRATIONS), not 16 overlapping lines.
The figure is checked, not its pixels."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from test_bag_report import write_run_bag

from idiotypic_robot import pictures
from idiotypic_robot.bag import report
from idiotypic_robot.core.tables import read_antibodies

NAMES = list(read_antibodies().names)


@pytest.fixture
def drawn(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """The figures the pictures save (closed afterwards)."""
    figures: list[Any] = []
    monkeypatch.setattr(pictures, "save", lambda fig, out, dpi=pictures.DPI: figures.append(fig))
    yield figures
    for fig in figures:
        pictures.pyplot().close(fig)


def _panels(fig: Any) -> list[tuple[str, list[Any]]]:
    """(title, lines with data) of each axes."""
    return [(ax.get_title(loc="left") or ax.get_title(),
             [ln for ln in ax.get_lines() if len(ln.get_xdata())]) for ax in fig.axes]


def test_s1_is_one_line_and_the_title_says_why(drawn: list[Any], tmp_path: Path) -> None:
    times = [0.0, 1.0, 2.0, 3.0]
    pictures.plot_concentrations(tmp_path / "c.png", times, [[1.0] * 16 for _ in times], NAMES,
                                 [3, 3, 7, 1], "S1")
    [fig] = drawn
    [(title, [line])] = _panels(fig)
    assert list(line.get_ydata()) == [1.0] * 4
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["all 16 antibodies"]
    assert title == "Antibody concentrations: all 16 at 1 (S1 holds them at 1: no network)"


def test_s3_draws_a_panel_for_each_antibody_that_won_most(drawn: list[Any],
                                                          tmp_path: Path) -> None:
    winners = [3] * 5 + [7] * 4 + [1] * 3 + [0, 0, 2, 4, 5, 6]  # 8 antibodies won
    times = [float(t) for t in range(len(winners))]
    rows = [[1.0 + 0.01 * t * (i + 1) for i in range(16)] for t in range(len(winners))]
    pictures.plot_concentrations(tmp_path / "c.png", times, rows, NAMES, winners, "S3")
    [fig] = drawn
    panels = _panels(fig)
    assert len(panels) == pictures.TOP_CONCENTRATIONS == 6
    assert [title for title, _ in panels] == [
        f"3 {NAMES[3]}: 5 wins", f"7 {NAMES[7]}: 4 wins", f"1 {NAMES[1]}: 3 wins",
        f"0 {NAMES[0]}: 2 wins", f"2 {NAMES[2]}: 1 win", f"4 {NAMES[4]}: 1 win"]
    for (_, lines), i in zip(panels, (3, 7, 1, 0, 2, 4), strict=True):
        [line] = lines  # one line a panel, in the antibody's colour, its values
        assert line.get_color() == pictures.colour(i)
        assert list(line.get_ydata()) == [row[i] for row in rows]
    assert fig._suptitle.get_text().startswith(
        "Antibody concentrations: the 6 antibodies that won most often (of 8 that won)")


def test_bag_report_passes_the_winners_and_the_system(drawn: list[Any], tmp_path: Path) -> None:
    """The S3 test bag: winners 2, 14, 10, ... (test_bag_report.PERIODS), concentrations that
    move: a panel for each antibody that won."""
    bag = tmp_path / "run.mcap"
    write_run_bag(bag)
    data = report.extract_run(bag)
    report.plot_concentrations(data, tmp_path / "concentrations.png")
    [fig] = drawn
    won = {s["winner"] for s in data.selections}
    assert len(fig.axes) == min(len(won), 6) > 1  # pictures.TOP_CONCENTRATIONS
    assert f"(of {len(won)} that won)" in fig._suptitle.get_text()
