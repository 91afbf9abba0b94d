"""sim_node's `world` parameter takes a world's name as the CLI and protocols do
(`-p world:=maze`), besides a file from the cwd or the share directory."""

from __future__ import annotations

from pathlib import Path

import pytest

from idiotypic_robot.errors import InputError
from idiotypic_robot.params import files, table
from idiotypic_robot.paths import WORLD_SUFFIX, share_dir, world_path

MAZE = world_path("maze.yaml")


def _world(value: str) -> Path:
    return files.resolve_named_parameter("world", value, world_path(), WORLD_SUFFIX)


@pytest.mark.parametrize("value", ["maze", "maze.yaml", "worlds/maze.yaml", str(MAZE)])
def test_a_world_name_or_file_resolves_to_the_world_file(
        value: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # not the checkout: names and share/ paths still resolve
    assert _world(value).resolve() == MAZE.resolve()


def test_a_file_in_the_cwd_comes_before_a_name(tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    own = tmp_path / "maze.yaml"
    own.write_text(MAZE.read_text())
    assert _world("maze.yaml") == Path("maze.yaml")
    assert _world("maze") == MAZE  # the name: there is no file called `maze` here


@pytest.mark.parametrize("value", ["mze", "no/such/world.yaml", "/no/such/world.yaml"])
def test_neither_a_file_nor_a_name_is_one_line(value: str, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError) as exc:
        _world(value)
    message = str(exc.value)
    assert "\n" not in message and message.startswith(f"parameter 'world': no such file "
                                                      f"{value!r}")
    assert "maze, mirror" in message  # the names there are


def test_the_node_resolves_a_world_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """What sim_node builds its simulator from (and `launch`'s preflight checks)."""
    from idiotypic_robot.nodes.sim_support import simulator_inputs

    monkeypatch.chdir(tmp_path)
    p = {spec.name: spec.default for spec in table.node_specs("sim_node")}
    _params, world_file = simulator_inputs({**p, "world": "maze"}, {"world"})
    assert Path(world_file).resolve() == MAZE.resolve()
    _params, world_file = simulator_inputs({**p, "world": "mirror.yaml"}, {"world"})
    assert Path(world_file).resolve() == world_path("mirror.yaml").resolve()
    assert share_dir() in Path(world_file).resolve().parents
