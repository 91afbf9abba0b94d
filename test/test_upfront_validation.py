"""`experiment`, `calibrate` and `evolve` read every file their input names before the first
run: a binary paratope or a world that is not YAML is one line naming the file, the key that
named it and the reason, exit 2, and no output dir is made (an existing one is untouched)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from search_helpers import calibration_doc, write_yaml
from test_evolution import tiny_doc as evolution_doc

from idiotypic_robot.cli.main import main

BINARY = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(range(256))
NOT_YAML = "walls: [[0, 0], [1, 1]\nname: maze\n"  # an unclosed list


def bad_paratope(tmp: Path) -> str:
    path = tmp / "bad.csv"
    path.write_bytes(BINARY)
    return str(path)


def bad_world(tmp: Path) -> str:
    path = tmp / "bad-world.yaml"
    path.write_text(NOT_YAML)
    return str(path)


def experiment(tmp: Path, world: str = "maze.yaml", paratope: str = "P1") -> Path:
    doc = {"name": "p", "phi": 9.0, "groups": [
        {"id": "g", "system": "S1", "world": world, "paratopes": [paratope], "seeds": 2}]}
    return write_yaml(tmp, "protocol.yaml", doc)


def calibration(tmp: Path, world: str = "maze.yaml", paratope: str = "P1") -> Path:
    doc = calibration_doc()
    doc["world"] = world
    doc["paratopes"][0] = paratope
    return write_yaml(tmp, "calibration.yaml", doc)


def evolution(tmp: Path, world: str = "maze.yaml", paratope: str = "P1") -> Path:
    doc = evolution_doc()
    doc["training"]["worlds"] = [world]
    doc["ga"]["include"] = [paratope]
    return write_yaml(tmp, "evolution.yaml", doc)


COMMANDS: dict[str, tuple[Callable[..., Path], str, str]] = {
    # command -> (input file maker, key naming the world, key naming the paratope)
    "experiment": (experiment, "world", "paratopes"),
    "calibrate": (calibration, "world", "paratopes"),
    "evolve": (evolution, "training.worlds", "ga.include"),
}
BAD = {
    "binary-paratope": (lambda t: {"paratope": bad_paratope(t)}, 1, "bad.csv",
                        "byte 0x89 at offset 0"),
    "world-not-yaml": (lambda t: {"world": bad_world(t)}, 0, "bad-world.yaml",
                       "not valid YAML"),
}


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.mark.parametrize("existing", [False, True], ids=["new-out", "existing-out"])
@pytest.mark.parametrize("bad", list(BAD))
@pytest.mark.parametrize("command", list(COMMANDS))
def test_bad_named_file_is_refused_before_any_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, bad: str, existing: bool
) -> None:
    make, *keys = COMMANDS[command]
    args, key_index, file_name, reason = BAD[bad]
    source = make(tmp_path, **args(tmp_path))
    out = tmp_path / "out"
    if existing:  # a results dir of an earlier run: left exactly as it was
        out.mkdir()
        (out / "results.jsonl").write_text('{"run_id": "x"}\n')
        (out / "notes.txt").write_text("kept\n")
    before = snapshot(out) if existing else None
    code = main([command, str(source), "--out", str(out), "--workers", "1", "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert err.count("\n") == 0 and "Traceback" not in err, err
    for fragment in (str(source), f"{keys[key_index]} ", file_name, reason):
        assert fragment in err, (fragment, err)
    if existing:
        assert snapshot(out) == before
    else:
        assert not out.exists()
