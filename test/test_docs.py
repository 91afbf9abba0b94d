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
    """README.md, docs/*.md and worlds/README.md: the demo's summary, the anatomy verdict, the
    headline results and docs/reproducing.md's result claims (test_docs_results.py), the run
    summary's keys, world facts and layout, the topic table, every node's parameters, the test
    catalogue and the speed figures (test_docs_speed.py)."""
    assert docs.stale() == [], "run `.venv/bin/python -m idiotypic_robot.docs`"


def test_every_page_holds_its_blocks_once() -> None:
    """Each block docs.BLOCKS names is in its page exactly once (a block moved to another page
    without its generator, or left behind, would be stale data nobody regenerates)."""
    names = {name for blocks in docs.BLOCKS.values() for name in blocks}
    for rel, blocks in docs.BLOCKS.items():
        text = (share_dir() / rel).read_text()
        found = re.findall(r"<!-- BEGIN GENERATED ([\w-]+)", text)
        assert sorted(found) == sorted(blocks), rel
    for page in [share_dir() / "README.md", *sorted((share_dir() / "docs").rglob("*.md"))]:
        rel = str(page.relative_to(share_dir()))
        found = set(re.findall(r"<!-- BEGIN GENERATED ([\w-]+)", page.read_text()))
        assert found <= set(docs.BLOCKS.get(rel, {})), (rel, found & names)


def test_a_changed_world_makes_its_pages_stale(tmp_path: Path, monkeypatch) -> None:
    root = tmp_path / "share"
    shutil.copytree(share_dir() / "worlds", root / "worlds")
    shutil.copytree(share_dir() / "config", root / "config")
    for rel in docs.BLOCKS:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(share_dir() / rel, root / rel)
    maze = root / "worlds" / "maze.yaml"
    maze.write_text(re.sub(r"(?m)^doorway_width: \S+", "doorway_width: 0.95", maze.read_text()))
    monkeypatch.setattr(docs, "world_path", lambda *p: root.joinpath("worlds", *p))
    assert docs.stale(root) == ["docs/contacts.md", "worlds/README.md"]
    assert docs.stale(root, write=True) and docs.stale(root) == []
    assert "5, 0.95 m wide" in (root / "worlds" / "README.md").read_text()
    assert "5, 0.95 m wide" in (root / "docs" / "contacts.md").read_text()


def test_the_demo_summary_is_the_demos_run() -> None:
    """docs.DEMO_RUN is the run `idiotypic demo` launches: its default world, paratope, seed
    and system."""
    from idiotypic_robot.cli.demo import DEMO_SYSTEM
    from idiotypic_robot.cli.main import build_parser

    demo = build_parser().parse_args(["demo"])
    run = build_parser().parse_args(docs.DEMO_RUN)
    assert (run.world, run.paratope, run.seed, run.system) == \
        (demo.world, demo.paratope, demo.seed, DEMO_SYSTEM)


def test_the_test_catalogue_names_every_test_file() -> None:
    catalogue = docs.test_catalogue()
    files = [p.name for p in docs.test_files()]
    assert "test_docs.py" in files
    assert re.findall(r"^- \[`(test_\w+\.py)`\]", catalogue, re.M) == files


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
    """docs/runs.md's `--json` list: made from a real run's keys; each described, none made
    up."""
    keys = docs.summary_keys()
    assert {"good", "bad", "periods", "doorways_passed", "final_paratope"} <= set(keys)
    assert set(docs.SUMMARY_FIELDS) == set(keys)
    listed = re.findall(r"^- `(\w+)`:", docs.summary_fields(), re.M)
    assert listed == keys
