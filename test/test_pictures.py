"""The pictures of `idiotypic render` and `idiotypic bag report` (pictures.py): one colour per
antibody, nothing cut off on any world shape, part of a run, runs from bags and from
`bag report`'s summary.json, a run from another world refused."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_bag_report import write_run_bag

from idiotypic_robot import pictures
from idiotypic_robot.cli.main import main
from idiotypic_robot.core.tables import read_antibodies
from idiotypic_robot.paths import world_path

MAZE = str(world_path("maze.yaml"))


def _pixels(path: Path) -> np.ndarray:
    import matplotlib.image

    return matplotlib.image.imread(str(path))[..., :3]


def _margin_is_blank(path: Path, width: int = 3) -> bool:
    """Nothing drawn touches the picture's edge: nothing was cut off there."""
    img = _pixels(path)
    edges = [img[:width], img[-width:], img[:, :width], img[:, -width:]]
    return all(bool((e > 0.99).all()) for e in edges)




@pytest.fixture
def maze_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    assert main(["run", "--world", "maze", "--paratope", "P1", "--timeout", "60",
                 "--json"]) == 0
    path = tmp_path / "maze-run.json"
    path.write_text(capsys.readouterr().out)
    return path


def test_every_antibody_has_its_own_colour() -> None:
    n = len(read_antibodies().names)
    styles = {(pictures.colour(i), pictures.line_style(i)) for i in range(n)}
    assert len({pictures.colour(i) for i in range(n)}) == n == len(styles)


@pytest.mark.parametrize("shape", ["maze", "square", "strip"])
def test_nothing_is_cut_off_on_any_world_shape(tmp_path: Path, capsys, shape: str) -> None:
    world = MAZE
    if shape != "maze":  # generated worlds: 2 x 2 rooms (square) and 2 rooms in a row
        world = str(tmp_path / f"{shape}.yaml")
        rooms = "4" if shape == "square" else "2"
        assert main(["world", "generate", "--seed", "3", "--rooms", rooms, "--out", world]) == 0
    assert main(["run", "--world", world, "--paratope", "P1", "--timeout", "60",
                 "--json"]) == 0
    run = tmp_path / "run.json"
    run.write_text(capsys.readouterr().out.splitlines()[-1])
    out = tmp_path / f"{shape}.png"
    assert main(["render", world, "--run", str(run), "--out", str(out)]) == 0
    assert _margin_is_blank(out)


def test_part_of_a_run(tmp_path: Path, maze_run: Path) -> None:
    whole, part = tmp_path / "whole.png", tmp_path / "part.png"
    assert main(["render", "maze", "--run", str(maze_run), "--out", str(whole)]) == 0
    assert main(["render", "maze", "--run", str(maze_run), "--from", "10", "--to", "30",
                 "--out", str(part)]) == 0
    assert whole.read_bytes() != part.read_bytes()
    from idiotypic_robot.cli.render import read_run, window

    cut = window(read_run(str(maze_run)), 10.0, 30.0)
    assert {r[0] for r in cut["trajectory"]} <= {t / 10 for t in range(100, 301)}
    assert all(10.0 <= s["t"] <= 30.0 for s in cut["selections"])


@pytest.mark.parametrize(("args", "named"), [
    (["--from", "30", "--to", "10"], "the end must come after the start"),
    (["--from", "5000"], "no trajectory there"),
])
def test_a_bad_window_is_refused(maze_run: Path, tmp_path: Path, capsys, args, named) -> None:
    assert main(["render", "maze", "--run", str(maze_run), *args,
                 "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert named in err and err.count("\n") == 1


def test_a_run_from_another_world_is_refused_naming_both(maze_run: Path, tmp_path: Path,
                                                          capsys) -> None:
    assert main(["render", "mirror", "--run", str(maze_run),
                 "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "'maze'" in err and "'mirror'" in err and err.count("\n") == 1
    assert not (tmp_path / "x.png").exists()


def test_bags_and_bag_report_summaries_are_drawn(tmp_path: Path) -> None:
    bag = tmp_path / "run.mcap"
    write_run_bag(bag)  # metadata world "maze"
    report = tmp_path / "report"
    assert main(["bag", "report", str(bag), "--out", str(report)]) == 0
    from_bag, from_summary = tmp_path / "bag.png", tmp_path / "summary.png"
    assert main(["render", "maze", "--run", str(bag), "--out", str(from_bag)]) == 0
    assert main(["render", "maze", "--run", str(report / "summary.json"),
                 "--out", str(from_summary)]) == 0
    assert np.array_equal(_pixels(from_bag), _pixels(from_summary))
    assert main(["render", "mirror", "--run", str(bag), "--out", str(tmp_path / "m.png")]) == 2
    for name in ("trajectory.png", "timeline.png", "concentrations.png"):
        assert _margin_is_blank(report / name), name


def test_explain_takes_a_bag_and_says_when_it_has_no_variable_idiotope(tmp_path: Path,
                                                                       capsys) -> None:
    bag = tmp_path / "run.mcap"
    write_run_bag(bag)  # a fixed-idiotope run
    assert main(["explain", "--paratope", "P1", "--antigens", "1,3", "--idiotope",
                 str(bag)]) == 2
    err = capsys.readouterr().err
    assert str(bag) in err and "no variable idiotope" in err and err.count("\n") == 1
    summary = tmp_path / "s.json"
    summary.write_text(json.dumps({"world": "maze"}))
    assert main(["explain", "--paratope", "P1", "--antigens", "1", "--idiotope",
                 str(summary)]) == 2
    assert "final_idiotope" in capsys.readouterr().err
