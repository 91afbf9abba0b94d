"""The docs that repeat data are generated from it: regenerating gives the committed files."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from idiotypic_robot import docs
from idiotypic_robot.paths import share_dir, world_path
from idiotypic_robot.sim import SimParams, load_world
from idiotypic_robot.sim.world.doc import facts, finish_distance, layout
from idiotypic_robot.sim.world.files import parse_world


def test_generated_blocks_are_current() -> None:
    """README.md and worlds/README.md: world facts and layout, topic table, node parameters."""
    assert docs.stale() == [], "run `python -m idiotypic_robot.docs`"


def test_a_changed_world_makes_the_readme_stale(tmp_path: Path, monkeypatch) -> None:
    root = tmp_path / "share"
    shutil.copytree(share_dir() / "worlds", root / "worlds")
    shutil.copytree(share_dir() / "config", root / "config")
    shutil.copy(share_dir() / "README.md", root / "README.md")
    maze = root / "worlds" / "maze.yaml"
    maze.write_text(re.sub(r"(?m)^doorway_width: \S+", "doorway_width: 0.95", maze.read_text()))
    monkeypatch.setattr(docs, "world_path", lambda *p: root.joinpath("worlds", *p))
    assert docs.stale(root) == ["README.md", "worlds/README.md"]
    assert docs.stale(root, write=True) and docs.stale(root) == []
    assert "5, 0.95 m wide" in (root / "worlds" / "README.md").read_text()


def test_facts_of_a_small_world() -> None:
    from test_sim_world import small_world_doc

    params = SimParams.from_yaml()
    world = parse_world(small_world_doc(), "small.yaml", params)
    got = facts(world, params)
    assert got["rooms (wall centre lines)"] == "2 (A, B in order), each 5 x 4 m"
    assert got["building (wall centre lines)"] == "10 x 4 m"
    assert got["doorways"] == "1, 1 m wide"
    assert got["start"] == "room A, (2.5, 2), yaw 0 deg"
    sketch = layout(world).splitlines()
    assert sketch[0].startswith("y=4 ") and sketch[-1].split() == ["x=0", "x=5", "x=10"]
    assert ">" in sketch[2] and "start" in sketch[2] and "goal" in sketch[2]
    # The finish distance is where the camera's blob first exceeds finish_area, head-on.
    d = finish_distance(world, params)
    assert 0 < d < 5


def test_maze_header_gives_the_mirror_command(tmp_path: Path) -> None:
    header = world_path("maze.yaml").read_text().split("\nname:")[0]
    (command,) = re.findall(r"python -m \S+ \S+ \S+", header)
    assert command in world_path("mirror.yaml").read_text().splitlines()[0]
    (tmp_path / "worlds").mkdir()
    shutil.copy(world_path("maze.yaml"), tmp_path / "worlds" / "maze.yaml")
    out = subprocess.run([sys.executable, *command.split()[1:]], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "worlds" / "mirror.yaml").read_text() == \
        world_path("mirror.yaml").read_text()


@pytest.mark.parametrize("name", ["maze.yaml", "mirror.yaml"])
def test_world_facts_name_the_world_files_numbers(name: str) -> None:
    world = load_world(world_path(name))
    table = docs.world_facts()
    assert f"{world.doorways[0].width:g} m wide" in table
    assert f"{world.finish_area:g} px" in table


def test_the_summary_field_list_names_every_key_of_a_real_summary() -> None:
    """README's `--json` list: made from a real run's keys; each described, none made up."""
    keys = docs.summary_keys()
    assert {"good", "bad", "periods", "doorways_passed", "final_paratope"} <= set(keys)
    assert set(docs.SUMMARY_FIELDS) == set(keys)
    listed = re.findall(r"^- `(\w+)`:", docs.summary_fields(), re.M)
    assert listed == keys
