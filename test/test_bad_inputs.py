"""Bad input of every kind a new user tried: one line naming the file/option/value, exit
status 2, never a traceback (a table: one row per input)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from idiotypic_robot.cli.main import main
from idiotypic_robot.core.files import limits
from idiotypic_robot.paths import config_path, world_path

MAZE = str(world_path("maze.yaml"))
P1 = str(config_path("paratope", "P1.csv"))
BINARY = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(range(256))
LATIN1 = "name: caf\u00e9\n".encode("latin-1")  # byte 0xe9 at offset 9


def maze_doc() -> dict:
    return yaml.safe_load(Path(MAZE).read_text())


def _narrow(d: dict) -> None:
    d["doorway_width"] = 0.3  # below the pioneer2dx width, 0.33 m


def _blocked(d: dict) -> None:
    door = d["doorways"][1]["at"]
    d["obstacles"].append({"type": "cylinder", "center": [door[0], door[1]], "radius": 0.5})


def world(tmp: Path, mutate: Callable[[dict], None]) -> str:
    doc = maze_doc()
    mutate(doc)
    path = tmp / "world.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def raw(tmp: Path, name: str, data: bytes | str) -> str:
    path = tmp / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return str(path)


def results_dir(tmp: Path) -> str:
    """A results dir with one finished run (what `idiotypic report` reads)."""
    folder = tmp / "results"
    folder.mkdir()
    meta = {"format": 1, "protocol": "smoke", "protocol_hash": "x", "report": ["summary"],
            "phi": 9.0}
    (folder / "meta.json").write_text(json.dumps(meta))
    spec = {"run_id": "S1/maze/P1/s0/k1=0.625/b=80", "protocol": "smoke", "group": "S1",
            "label": "S1", "system": "S1", "world": "maze.yaml", "stage": "first",
            "paratope": "P1", "seed": 0, "weak": False, "k1": 0.625, "b": 80.0, "k2": 0.05,
            "timeout": 20.0, "phi": 9.0, "depends_on": None}
    rates = dict.fromkeys(("reinforcement_success", "change", "idiotypic_difference",
                           "difference_success"), 50.0)
    result = {"finished": True, "t": 100.0, "stalls": 3, "long_stall_sequences": [],
              "rates": {"overall": rates, "stalls": rates}}
    record = {"run_id": spec["run_id"], "status": "ok", "spec": spec, "result": result}
    (folder / "results.jsonl").write_text(json.dumps(record) + "\n")
    return str(folder)


def binary_results(tmp: Path) -> str:
    folder = results_dir(tmp)
    (Path(folder) / "meta.json").write_bytes(BINARY)
    return folder


def protocol(tmp: Path, **groups: object) -> str:
    doc = {"name": "p", "phi": 9.0, "defaults": {"world": "maze.yaml", "paratopes": ["P1"]},
           "groups": [{"id": "g", "system": "S1", "seeds": 1, **groups}]}
    return raw(tmp, "p.yaml", json.dumps(doc))


# (id, argv from a temp dir, fragments the one error line must hold)
CASES: list[tuple[str, Callable[[Path], list[str]], tuple[str, ...]]] = [
    # binary and non-UTF-8 input files name the file and the byte offset
    ("world-binary", lambda t: ["run", "--world", raw(t, "w.yaml", BINARY), "--paratope", P1],
     ("w.yaml", "byte 0x89 at offset 0")),
    ("world-latin1", lambda t: ["run", "--world", raw(t, "w.yaml", LATIN1), "--paratope", P1],
     ("w.yaml", "not UTF-8", "byte 0xe9 at offset 9")),
    ("paratope-binary", lambda t: ["run", "--world", MAZE, "--paratope",
                                   raw(t, "p.csv", b"0.5," * 7 + b"0.5\0\n")],
     ("p.csv", "NUL byte at offset 31")),
    ("paratope-latin1", lambda t: ["run", "--world", MAZE, "--paratope",
                                   raw(t, "p.csv", b"# caf\xe9\n")],
     ("p.csv", "offset 5")),
    ("concentrations-binary", lambda t: ["explain", "--paratope", P1, "--antigens", "1",
                                         "--concentrations", raw(t, "c.csv", BINARY)],
     ("c.csv", "offset 0")),
    ("idiotope-latin1", lambda t: ["explain", "--paratope", P1, "--antigens", "1",
                                   "--idiotope", raw(t, "i.csv", LATIN1)], ("i.csv", "offset 9")),
    ("network-params-binary", lambda t: ["explain", "--paratope", P1, "--antigens", "1",
                                         "--params", raw(t, "n.yaml", BINARY)],
     ("n.yaml", "offset 0")),
    ("render-run-binary", lambda t: ["render", MAZE, "--run", raw(t, "r.json", BINARY), "--out",
                                     str(t / "o.png")], ("r.json", "offset 0")),
    ("render-run-latin1", lambda t: ["render", MAZE, "--run", raw(t, "r.json", LATIN1), "--out",
                                     str(t / "o.png")], ("r.json", "offset 9")),
    ("anatomy-run-binary", lambda t: ["anatomy", raw(t, "r.json", BINARY)],
     ("r.json", "offset 0")),
    ("anatomy-run-latin1", lambda t: ["anatomy", raw(t, "r.json", LATIN1)], ("r.json", "offset 9")),
    ("protocol-binary", lambda t: ["experiment", raw(t, "p.yaml", BINARY), "--out",
                                   str(t / "r")], ("p.yaml", "offset 0")),
    ("results-binary", lambda t: ["report", binary_results(t)], ("meta.json", "offset 0")),
    # worlds that load but are wrong
    ("world-duplicate-key", lambda t: ["run", "--world", raw(
        t, "w.yaml", Path(MAZE).read_text() + "finish_area: 10\n"), "--paratope", P1],
     ("w.yaml", "key 'finish_area' given twice")),
    ("world-narrow-doorway", lambda t: ["run", "--world", world(t, _narrow), "--paratope", P1],
     ("world.yaml", "'doorway_width'", "narrower than the robot")),
    ("world-blocked-doorway", lambda t: ["run", "--world", world(t, _blocked), "--paratope", P1],
     ("world.yaml", "'doorways[1]'", "cannot be solved")),
    ("world-1e308", lambda t: ["run", "--world", world(t, lambda d: d.update(finish_area=1e308)),
                               "--paratope", P1], ("'goal.marker'", "1e+308 px")),
    ("world-too-big", lambda t: ["render", raw(t, "w.yaml", "# pad\n" * (
        limits()["world_file_bytes"] // 6 + 1)), "--out", str(t / "o.png")],
     ("w.yaml", "above the limit", "config/limits.yaml")),
    ("protocol-enormous-seed-count", lambda t: ["experiment", protocol(t, seeds=10**15),
                                                "--out", str(t / "r")],
     ("p.yaml", "1000000000000000 runs, above the limit")),
    ("protocol-seed-out-of-range", lambda t: ["experiment", protocol(t, seeds=[2**31]),
                                              "--out", str(t / "r")],
     ("p.yaml", "'seed' = 2147483648")),
    # options
    ("run-seed-negative", lambda t: ["run", "--world", MAZE, "--paratope", P1, "--seed", "-1"],
     ("--seed", "[0, 2147483647]", "= -1")),
    ("run-seed-too-big", lambda t: ["run", "--world", MAZE, "--paratope", P1, "--seed",
                                    str(2**31)], ("--seed", "2147483648")),
    ("paratope-generate-seed-negative", lambda t: ["paratope", "generate", "--seed", "-1",
                                                   "--out", str(t / "p.csv")], ("--seed", "-1")),
    ("topic-info-invalid-name", lambda t: ["topic", "info", "bad name"],
     ("'bad name'", "not a valid topic name")),
    ("topic-echo-invalid-name", lambda t: ["topic", "echo", "/a//b"],
     ("'/a//b'", "not a valid topic name")),
    ("experiment-out-is-a-file", lambda t: ["experiment", "smoke", "--out",
                                            raw(t, "f", "x")], ("--out", "is a file")),
    ("experiment-out-under-a-file", lambda t: ["experiment", "smoke", "--out",
                                               raw(t, "f", "x") + "/sub"],
     ("--out", "cannot create the folder")),
    ("experiment-out-unwritable", lambda t: ["experiment", "smoke", "--out", "/proc/idiotypic"],
     ("--out /proc/idiotypic", "cannot create the folder")),
    ("report-out-is-a-file", lambda t: ["report", results_dir(t), "--out", raw(t, "f", "x")],
     ("--out", "is a file")),
    ("report-out-unwritable", lambda t: ["report", results_dir(t), "--out", "/proc/idiotypic"],
     ("--out /proc/idiotypic", "cannot create the folder")),
    ("bag-report-not-mcap", lambda t: ["bag", "report", raw(t, "x.bag", BINARY), "--out",
                                       raw(t, "f", "x")], ("x.bag", "not an MCAP file")),
    ("unknown-option", lambda t: ["run", "--world", MAZE, "--paratope", P1, "--sed", "1"],
     ("unrecognized option '--sed'; did you mean --seed?",)),
    ("abbreviated-option", lambda t: ["run", "--world", MAZE, "--paratope", P1, "--time", "5"],
     ("unrecognized option '--time'; did you mean --timeout?",)),
    ("required-option-typo", lambda t: ["run", "--wrold", MAZE, "--paratope", P1],
     ("unrecognized option '--wrold'; did you mean --world?", "required: --world")),
    ("required-option-typo-with-value", lambda t: ["run", f"--wrold={MAZE}"],
     ("unrecognized option '--wrold'; did you mean --world?", "required: --world, --paratope")),
    ("unknown-world-name", lambda t: ["run", "--world", "mazee", "--paratope", P1],
     ("--world", "'mazee'", "maze, mirror")),
    ("unknown-paratope-name", lambda t: ["run", "--world", MAZE, "--paratope", "P9"],
     ("--paratope", "'P9'", "P1, P2")),
    # launch: every node's parameters are checked through its specs before anything starts
    ("launch-seed-negative", lambda t: launch(t, "--seed", "-1"), ("--seed", "= -1")),
    ("launch-timeout-inf", lambda t: launch(t, "--timeout", "inf"),
     ("--timeout", "not a finite number: 'inf'")),
    ("launch-params-timeout-inf", lambda t: launch(t, "--params", raw(
        t, "p.yaml", "/**:\n  ros__parameters:\n    timeout: .inf\n")),
     ("sim_node: parameter 'timeout' must be a finite number, got inf", "p.yaml")),
    ("run-k1-nan", lambda t: ["run", "--world", MAZE, "--paratope", P1, "--k1", "nan"],
     ("--k1", "not a finite number")),
    ("launch-params-binary", lambda t: launch(t, "--params", raw(t, "p.yaml", BINARY)),
     ("p.yaml", "offset 0")),
    ("launch-params-duplicate-key", lambda t: launch(t, "--params", raw(
        t, "p.yaml", "sim_node:\n  ros__parameters:\n    seed: 1\n    seed: 2\n")),
     ("p.yaml", "key 'seed' given twice")),
    ("launch-params-out-of-range", lambda t: launch(t, "--params", raw(
        t, "p.yaml", "sim_node:\n  ros__parameters:\n    start_timeout: -1.0\n")),
     ("sim_node: parameter 'start_timeout' = -1.0 is out of range", "(in ", "p.yaml)")),
    ("launch-params-unknown", lambda t: launch(t, "--params", raw(
        t, "p.yaml", "/**:\n  ros__parameters:\n    control_rte: 5.0\n")),
     ("sim_node: unknown parameter 'control_rte'", "p.yaml")),
    ("launch-params-robot-too-wide", lambda t: launch(t, "--params", raw(
        t, "p.yaml", "sim_node:\n  ros__parameters:\n    robot_width: 1.5\n")),
     ("sim_node: ", "narrower than the robot (1.5 m wide)")),
    ("launch-params-timing", lambda t: launch(t, "--params", raw(
        t, "p.yaml", "/**:\n  ros__parameters:\n    learning_offset: 12\n")),
     ("sim_node: parameter 'learning_offset' = 12 must lie inside",)),
    ("launch-domain-id", lambda t: launch(t, "--domain-id", "999"),
     ("--domain-id", "[0, 232]")),
]


def launch(tmp: Path, *extra: str) -> list[str]:
    """`idiotypic launch --record` with bad input: refused before any process or bag exists."""
    return ["launch", "--world", MAZE, "--paratope", P1, "--lockstep", "--record",
            str(tmp / "run.mcap"), *extra]


@pytest.mark.parametrize(("make", "fragments"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], make: Callable[[Path], list[str]],
    fragments: tuple[str, ...],
) -> None:
    argv = make(tmp_path)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert err.count("\n") == 0 and "Traceback" not in err, err
    assert err.startswith("idiotypic"), err
    for fragment in fragments:
        assert fragment in err, err
    assert not list(tmp_path.rglob("*.mcap")), "no bag file for a run that never started"


def test_save_paratope_failure_still_prints_the_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code = main(["run", "--world", MAZE, "--paratope", P1, "--timeout", "5", "--json",
                 "--save-paratope", str(blocker / "P.csv")])
    out, err = capsys.readouterr()
    assert code == 2
    summary = json.loads(out.strip().splitlines()[-1])  # the whole run's summary is there
    assert summary["t"] == pytest.approx(5.0) and len(summary["final_paratope"]) == 16
    assert err.strip().splitlines()[-1].startswith("idiotypic run: error: ") and "P.csv" in err


def test_every_parser_is_the_one_line_parser() -> None:
    """Every command-line parser of the package and its scripts refuses abbreviations and
    suggests the closest option (argparsing.Parser), not argparse's default rules."""
    root = Path(__file__).resolve().parents[1]
    made_here = [p for folder in ("src", "scripts", "benchmarks")
                 for p in (root / folder).rglob("*.py")
                 if p.name != "argparsing.py" and "argparse.ArgumentParser(" in p.read_text()]
    assert made_here == []
