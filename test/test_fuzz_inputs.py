"""Fuzzed input files (test/fuzz_cases.py): every mutation of a shipped world, paratope,
idiotope, antibody table, protocol, calibration, evolution or params file is loaded or refused
in one line, never a traceback. A fixed seed (derandomize) and a few examples per kind keep it
quick; `.venv/bin/python -m benchmarks fuzz` tries many more. Three CLI cases check the same
end to end: exit 0 or 2, one line, no traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from fuzz_cases import KINDS, check, mutation
from hypothesis import HealthCheck, given, settings

from idiotypic_robot.paths import config_path, world_path

EXAMPLES = {"calibration": 4, "evolution": 4}  # each loads every protocol: about 1 s
DEFAULT_EXAMPLES = 25
CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]


@pytest.mark.parametrize("kind", KINDS)
def test_fuzzed_input_is_loaded_or_refused_in_one_line(kind: str, tmp_path: Path) -> None:
    @settings(derandomize=True, database=None, deadline=None,
              max_examples=EXAMPLES.get(kind, DEFAULT_EXAMPLES),
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(mutation(kind))
    def loads_or_refuses(data: bytes) -> None:
        check(kind, data, tmp_path)

    loads_or_refuses()


def _cut(path: Path, fraction: float) -> bytes:
    data = path.read_bytes()
    return data[: int(len(data) * fraction)]


CLI_CASES = {  # argv for a file holding the bytes; the bytes
    "world-cut": (lambda f: ["render", str(f), "--out", str(f.with_suffix(".png"))],
                  "w.yaml", lambda: _cut(world_path("maze.yaml"), 0.6)),
    "paratope-cut": (lambda f: ["run", "--world", str(world_path("maze.yaml")), "--paratope",
                                str(f), "--timeout", "1"],
                     "p.csv", lambda: _cut(config_path("paratope", "P1.csv"), 0.5)),
    "protocol-cut": (lambda f: ["experiment", str(f), "--out", str(f.parent / "out")],
                     "e.yaml", lambda: _cut(config_path("experiments", "main.yaml"), 0.7)),
}


@pytest.mark.parametrize("case", list(CLI_CASES))
def test_cli_refuses_a_cut_file_in_one_line(case: str, tmp_path: Path) -> None:
    argv, name, data = CLI_CASES[case]
    path = tmp_path / name
    path.write_bytes(data())
    res = subprocess.run([*CLI, *argv(path)], capture_output=True, text=True, timeout=120)
    assert res.returncode in (0, 2), res.stderr
    assert "Traceback" not in res.stderr, res.stderr
    if res.returncode == 2:
        assert res.stderr.strip().count("\n") == 0, res.stderr
