"""`idiotypic run` through the CLI: one JSON line, determinism, timeout, bad input."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from idiotypic_robot.cli.main import main
from idiotypic_robot.core.tables import read_paratope
from idiotypic_robot.paths import config_path, world_path

MAZE = str(world_path("maze.yaml"))
P1 = str(config_path("paratope", "P1.csv"))


def run_json(capsys, *args: str) -> dict:
    assert main(["run", "--world", MAZE, "--paratope", P1, "--json", *args]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1  # one line on stdout
    return json.loads(out)


def test_json_summary_keys_and_determinism(capsys, tmp_path):
    saved = tmp_path / "final.csv"
    a = run_json(capsys, "--system", "S3", "--seed", "4", "--timeout", "60",
                 "--save-paratope", str(saved))
    b = run_json(capsys, "--system", "S3", "--seed", "4", "--timeout", "60")
    assert a == b  # same arguments, same result, bit for bit
    for key in ("finished", "t", "stalls", "score", "phi", "rates", "stall_selections",
                "long_stall_sequences", "long_stall_summary", "selections", "trajectory"):
        assert key in a
    for scope in ("overall", "stalls"):
        assert set(a["rates"][scope]) == {
            "reinforcement_success", "change", "idiotypic_difference", "difference_success"
        }
    assert set(a["selections"][0]) >= {"period", "dominant", "stage1_winner", "winner", "reward"}
    assert len(a["selections"]) == 60 and len(a["trajectory"]) == 600
    np.testing.assert_allclose(read_paratope(saved), np.asarray(a["final_paratope"]), atol=1e-6)
    c = run_json(capsys, "--system", "S3", "--seed", "5", "--timeout", "60")
    assert c["trajectory"] != a["trajectory"]  # the seed matters


def test_timeout_is_reported_unfinished(capsys):
    out = run_json(capsys, "--system", "S1", "--timeout", "5")
    assert out["finished"] is False and out["t"] == pytest.approx(5.0)
    assert out["score"] == pytest.approx((out["phi"] * out["stalls"] + 5.0) / 2)


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--timeout", "0"], "--timeout"),
        (["--k1", "1.5"], "k1"),
        (["--paratope", "missing.csv"], "missing.csv: cannot read"),
    ],
)
def test_bad_options(capsys, args, expected):
    code = main(["run", "--world", MAZE, "--paratope", P1, *args])
    err = capsys.readouterr().err
    assert code == 2 and expected in err and len(err.strip().splitlines()) == 1


def test_bad_world_file_through_the_console_script(tmp_path):
    bad = tmp_path / "w.yaml"
    text = re.sub(r"(?m)^doorway_width: \S+", "doorway_width: wide", Path(MAZE).read_text())
    bad.write_text(text)
    proc = subprocess.run(
        [sys.executable, "-m", "idiotypic_robot.cli", "run", "--world", str(bad),
         "--paratope", P1],
        capture_output=True, text=True, check=False,
    )
    assert proc.returncode == 2
    assert str(bad) in proc.stderr and "doorway_width" in proc.stderr
    assert "Traceback" not in proc.stderr and proc.stderr.strip().count("\n") == 0


@pytest.mark.parametrize(("world", "paratope"), [("maze", "P1"), ("maze.yaml", "P1.csv")])
def test_world_and_paratope_by_name(capsys, monkeypatch, tmp_path, world, paratope):
    """`--world maze --paratope P1` mean worlds/maze.yaml and config/paratope/P1.csv, as in a
    protocol, from any folder."""
    by_path = run_json(capsys, "--timeout", "10")
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--world", world, "--paratope", paratope, "--json",
                 "--timeout", "10"]) == 0
    assert json.loads(capsys.readouterr().out) == by_path


def test_a_file_in_the_current_folder_wins_over_a_name(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "P1.csv").write_text("not a paratope\n")
    assert main(["run", "--world", "maze", "--paratope", "P1.csv", "--timeout", "5"]) == 2
    assert "P1.csv" in capsys.readouterr().err
