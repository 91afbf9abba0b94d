"""The README's commands run as written: every `idiotypic` command of its shell blocks parses
with the real parsers (sub-commands, options, values; no run), every venv tool it names exists,
and a few short ones run: the worked example, a run drawn to PNG and its anatomy (the verdict
the README quotes), and the runs.csv example. What a newcomer meets when following it top to
bottom is checked too: no `ros2` outside its section, no bash-only syntax, only graph topics,
no second new results folder of the same name."""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from idiotypic_robot.cli.main import build_parser

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
VENV_BIN = ".venv/bin/"
CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]
OPERATORS = {"&&", "||", ";", "|", "&", ">", ">>", "<"}
# Commands for a full ROS 2 install (README "With a ROS 2 Jazzy install"): not runnable here.
FOR_ROS_INSTALL = {"ros2", "colcon", "pip", "source"}


def shell_blocks(text: str) -> list[str]:
    """Fenced ```sh blocks and indented blocks (after a blank line; 4 spaces or more, as in a
    list item) of the README."""
    blocks = re.findall(r"^```sh\n(.*?)^```", text, re.M | re.S)
    for match in re.finditer(r"(?:^\n)((^( {4,})\S.*\n)(?:^\3.*\n|^\n(?=\3))*)", text, re.M):
        indent = len(match[3])
        blocks.append("\n".join(line[indent:] for line in match[1].splitlines()))
    return blocks


def commands(block: str) -> list[list[str]]:
    """Each simple command of a block: continuations joined, comments dropped, `for` loops
    taken once for each value, split at && ; | & and redirections."""
    out: list[list[str]] = []
    for line in block.replace("\\\n", " ").splitlines():
        lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
        lexer.whitespace_split, lexer.commenters = True, "#"
        words = list(lexer)
        if words[:1] == ["for"] and "do" in words:
            body = words[words.index("do") + 1:]
            for value in words[3:words.index(";")]:
                out += _split(body, {words[1]: value})
        else:
            out += _split(words, {})
    return out


def _split(words: list[str], loop: dict[str, str]) -> list[list[str]]:
    out: list[list[str]] = []
    current: list[str] = []
    skip = False
    for word in [*words, ";"]:
        if word in OPERATORS:
            if current and current != ["done"]:
                out.append(current)
            current, skip = [], word in (">", ">>", "<")
            continue
        if skip:  # the file of a redirection
            skip = False
            continue
        for name, value in loop.items():
            word = word.replace(f"${name}", value)
        current.append(word)
    return out


ALL = [c for block in shell_blocks(README) for c in commands(block)
       if c[0] not in FOR_ROS_INSTALL]
IDIOTYPIC = [c for c in ALL if c[0] in ("idiotypic", VENV_BIN + "idiotypic")]


def test_the_readme_has_the_commands_a_newcomer_needs() -> None:
    named = {c[1] for c in IDIOTYPIC}
    assert {"explain", "run", "render", "launch", "topic", "bag", "experiment",
            "report"} <= named
    assert {c[2] for c in IDIOTYPIC if c[1] == "topic"} >= {"list", "info", "hz", "echo"}
    assert all(c[0] == VENV_BIN + "idiotypic" for c in IDIOTYPIC), \
        "say `.venv/bin/idiotypic`, as the README's top says"


@pytest.mark.parametrize("argv", IDIOTYPIC, ids=[shlex.join(c)[:70] for c in IDIOTYPIC])
def test_every_idiotypic_command_parses(argv: list[str], monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(ROOT)
    try:
        build_parser().parse_args(argv[1:])
    except SystemExit as exc:
        pytest.fail(f"{shlex.join(argv)}: {capsys.readouterr().err.strip()} ({exc.code})")


def test_ros_install_commands_stay_in_their_section() -> None:
    """`ros2` and `colcon` are not here: only the section for a ROS 2 install may use them."""
    start = README.index("## With a ROS 2 Jazzy install")
    outside = README[:start] + README[README.index("\n## ", start + 1):]
    used = [c for block in shell_blocks(outside) for c in commands(block)
            if c[0] in FOR_ROS_INSTALL]
    assert not used, used


def test_the_blocks_need_no_bash() -> None:
    """The blocks are `sh`: no brace expansion (`/sonar/rear_{0..7}` is one literal word in
    dash, a topic no bag has)."""
    braced = [w for c in ALL for w in c if re.search(r"\{[^}]*(\.\.|,)[^}]*\}", w)]
    assert not braced, braced


def test_every_topic_it_plays_or_inspects_is_a_graph_topic() -> None:
    from idiotypic_robot.nodes.common import TOPICS

    named = []
    for c in IDIOTYPIC:
        if c[1:3] == ["bag", "play"] and "--topics" in c:
            rest = c[c.index("--topics") + 1:]
            named += rest[:next((i for i, w in enumerate(rest) if w.startswith("-")), len(rest))]
        if c[1] == "topic" and c[2] in ("info", "hz", "echo"):
            named.append(c[3])
    assert "/sonar/rear_7" in named
    assert set(named) <= set(TOPICS), sorted(set(named) - set(TOPICS))


def _out(argv: list[str]) -> str | None:
    return argv[argv.index("--out") + 1] if "--out" in argv else None


def test_no_two_commands_start_results_in_the_same_folder() -> None:
    """Followed top to bottom, a second new study or protocol into the same --out is refused
    ("already holds results"/"a study is already there"): only --resume may reuse one."""
    starts = [_out(c) for c in IDIOTYPIC
              if c[1] in ("experiment", "calibrate", "evolve") and "--resume" not in c]
    assert len(starts) >= 8
    assert len(starts) == len(set(starts)), sorted(starts)
    for c in IDIOTYPIC:
        if "--resume" in c:
            assert _out(c) in starts, shlex.join(c)


def test_every_venv_tool_it_names_exists() -> None:
    tools = {c[0] for c in ALL if c[0].startswith(VENV_BIN)}
    assert VENV_BIN + "idiotypic" in tools
    for tool in tools:
        assert (ROOT / tool).is_file(), tool


def _one(fragment: str) -> list[str]:
    (found,) = [c for c in IDIOTYPIC if fragment in shlex.join(c)]
    return found


def test_the_worked_example_runs_as_written() -> None:
    out = subprocess.run([*CLI, *_one("explain --paratope")[1:]], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "WINNER" in out.stdout


def test_the_render_example_makes_its_own_run_file(tmp_path: Path) -> None:
    """The run, then its pictures, in an empty folder: nothing the README does not make."""
    run = _one("--timeout 300 --json")
    with (tmp_path / "run.json").open("w") as f:
        done = subprocess.run([*CLI, *run[1:]], cwd=tmp_path, stdout=f, text=True,
                              stderr=subprocess.PIPE, timeout=300)
    assert done.returncode == 0, done.stderr
    for fragment in ("--out run.png", "--out part.png"):
        out = subprocess.run([*CLI, *_one(fragment)[1:]], cwd=tmp_path, capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 0, out.stderr
    assert (tmp_path / "run.png").stat().st_size > 10_000
    assert (tmp_path / "part.png").stat().st_size > 10_000
    anatomy = subprocess.run([*CLI, *_one("anatomy run.json")[1:]], cwd=tmp_path,
                             capture_output=True, text=True, timeout=120)
    assert anatomy.returncode == 0, anatomy.stderr
    assert (tmp_path / "anatomy.png").stat().st_size > 10_000
    # the verdict the README quotes is this run's
    quoted = README[README.index("    maze (S3 seed 1): "):].split("\n\n")[0]
    assert " ".join(quoted.split()) == " ".join(anatomy.stdout.splitlines()[0].split())


def test_the_runs_csv_example_gives_table_vii(tmp_path: Path, monkeypatch) -> None:
    """The README's Python block, run on a report of made-up `main` runs, prints Table VII's
    S1 mean S of that report."""
    from idiotypic_robot.cli.main import main

    (code,) = re.findall(r"^```python\n(.*?)^```", README, re.M | re.S)
    results = _made_up_main_results(tmp_path)
    out_dir = tmp_path / "docs" / "paper-results"  # where the README reads the committed one
    assert main(["report", str(results), "--out", str(out_dir)]) == 0
    expected = json.loads((out_dir / "report.json").read_text())
    monkeypatch.chdir(tmp_path)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert float(out.stdout) == round(expected["table_vii"]["S1"]["S"]["mean"], 1)


def _made_up_main_results(tmp_path: Path) -> Path:
    import random

    from results_helpers import write_results

    rng = random.Random(3)
    records = []
    for system in ("S1", "S3"):
        for seed in range(6):
            rid = f"{system}/maze/P1/s{seed}"
            spec = {"run_id": rid, "protocol": "main", "group": system, "label": system,
                    "system": system, "world": "maze.yaml", "stage": "first", "paratope": "P1",
                    "seed": seed, "weak": False, "k1": 0.625, "b": 80.0, "k2": 0.05,
                    "timeout": None, "phi": 9.67, "depends_on": None}
            result = {"finished": False, "t": 1200.0, "stalls": rng.randint(5, 300),
                      "rates": {}, "long_stall_sequences": []}
            records.append({"run_id": rid, "status": "ok", "spec": spec, "result": result})
    return write_results(tmp_path / "main", "main", ["main"], records, 9.67)
