"""The commands of the README and of every docs page run as written, in a fresh shell on a
clean clone, and leave `git status` clean.

The pages are README.md, every docs/**/*.md, worlds/README.md and config/experiments/README.md.
Of their shell blocks (```sh fences and indented blocks): every `idiotypic` command parses with
the real parsers (sub-commands, options, values; no run); every venv tool named exists, every
`.venv/bin/python -m M` names a module there is, every `make T` a Makefile target; every file a
command reads is in the checkout or made by an earlier command of the same page; every file it
writes is under /tmp or a git-ignored folder; a page never starts two studies, protocols or
recordings into one place, and across the pages one place is started by one command only.
`python -m` and `pytest` are never spelled bare (they need an activated venv), `ros2` and
`colcon` appear only in a page's section for a ROS 2 install, no block needs bash, only graph
topics are played or inspected, and every relative link resolves. A few short commands run:
the worked example, the README's run drawn to PNG and its anatomy (the verdict the pages
quote), and the runs.csv example of docs/reproducing.md."""

from __future__ import annotations

import importlib.util
import json
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from idiotypic_robot.cli.main import build_parser

ROOT = Path(__file__).resolve().parents[1]
README = "README.md"
PAGES = {str(p.relative_to(ROOT)): p.read_text() for p in
         [ROOT / README, *sorted((ROOT / "docs").rglob("*.md")), ROOT / "worlds" / "README.md",
          ROOT / "config" / "experiments" / "README.md"]}
VENV_BIN = ".venv/bin/"
CLI = [sys.executable, "-m", "idiotypic_robot.cli.main"]
OPERATORS = {"&&", "||", ";", "|", "&", ">", ">>", "<"}
REDIRECTS = {">", ">>"}
# Commands for a full ROS 2 install (a page's "With a ROS 2 Jazzy install"): not runnable here.
FOR_ROS_INSTALL = {"ros2", "colcon", "pip", "source"}
ROS_SECTION = "## With a ROS 2 Jazzy install"
# What a block may run besides the venv's tools and `make`: shell built-ins and coreutils.
SHELL = {"mkdir", "export", "kill"}
# Options whose value is a file or folder a command writes (`--record` takes one optionally).
OUTPUT_OPTIONS = {"--out", "--output", "-o", "--png", "--save-paratope", "--record"}
STARTS = ("experiment", "calibrate", "evolve")  # a second start into the same --out is refused
PATH_SUFFIXES = (".yaml", ".yml", ".csv", ".json", ".mcap", ".png", ".db", ".md")


@dataclass
class Command:
    page: str
    argv: list[str]
    writes: list[str] = field(default_factory=list)  # redirection targets
    in_ros_section: bool = False

    def __str__(self) -> str:
        return f"{self.page}: {shlex.join(self.argv)}"


def shell_blocks(text: str) -> list[tuple[int, str]]:
    """(offset, text) of each fenced ```sh block and each indented block (after a blank line;
    4 spaces or more, as in a list item) of a page."""
    blocks = [(m.start(), m[1]) for m in re.finditer(r"^```sh\n(.*?)^```", text, re.M | re.S)]
    for match in re.finditer(r"(?:^\n)((^( {4,})\S.*\n)(?:^\3.*\n|^\n(?=\3))*)", text, re.M):
        indent = len(match[3])
        blocks.append((match.start(1),
                       "\n".join(line[indent:] for line in match[1].splitlines())))
    return sorted(blocks)


def _ros_section(text: str) -> tuple[int, int] | None:
    if ROS_SECTION not in text:
        return None
    start = text.index(ROS_SECTION)
    end = text.find("\n## ", start + 1)
    return start, len(text) if end < 0 else end


def commands(block: str, page: str = README, in_ros_section: bool = False) -> list[Command]:
    """Each simple command of a block: continuations joined, comments dropped, `for` loops
    taken once for each value, leading NAME=VALUE assignments dropped, split at && ; | & and
    redirections (whose targets are kept as what the command writes)."""
    out: list[Command] = []
    for line in block.replace("\\\n", " ").splitlines():
        lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
        lexer.whitespace_split, lexer.commenters = True, "#"
        words = list(lexer)
        if words[:1] == ["for"] and "do" in words:
            body = words[words.index("do") + 1:]
            for value in words[3:words.index(";")]:
                out += _split(body, {words[1]: value}, page, in_ros_section)
        else:
            out += _split(words, {}, page, in_ros_section)
    return out


def _split(words: list[str], loop: dict[str, str], page: str,
           in_ros_section: bool) -> list[Command]:
    out: list[Command] = []
    current = Command(page, [], in_ros_section=in_ros_section)
    target: str | None = None
    for word in [*words, ";"]:
        for name, value in loop.items():
            word = word.replace(f"${name}", value)
        if word in OPERATORS:
            if current.argv and current.argv != ["done"]:
                out.append(current)
                current = Command(page, [], in_ros_section=in_ros_section)
            target = word
            continue
        if target in REDIRECTS:  # the file of a redirection: written by the command before
            (out[-1] if out else current).writes.append(word)
            target = None
            continue
        target = None
        if not current.argv and re.fullmatch(r"[A-Z_][A-Z0-9_]*=\S*", word):
            continue  # NAME=VALUE before a command: its environment
        current.argv.append(word)
    return out


def page_commands(page: str) -> list[Command]:
    text = PAGES[page]
    section = _ros_section(text)
    found = []
    for offset, block in shell_blocks(text):
        inside = section is not None and section[0] <= offset < section[1]
        found += commands(block, page, inside)
    return found


ALL = [c for page in PAGES for c in page_commands(page)]
RUNNABLE = [c for c in ALL if not c.in_ros_section]
IDIOTYPIC = [c for c in RUNNABLE if c.argv[0] in ("idiotypic", VENV_BIN + "idiotypic")]


def _of(page: str) -> list[Command]:
    return [c for c in IDIOTYPIC if c.page == page]


def test_the_pages_have_commands() -> None:
    assert {c.page for c in IDIOTYPIC} >= {README, "docs/runs.md", "docs/topics.md",
                                         "docs/bags.md", "docs/reproducing.md"}


def test_the_readme_has_the_commands_a_newcomer_needs() -> None:
    readme = _of(README)
    named = {c.argv[1] for c in readme}
    assert {"explain", "run", "render", "anatomy", "launch", "topic", "bag", "experiment",
            "report"} <= named
    assert {c.argv[2] for c in readme if c.argv[1] == "bag"} >= {"info", "report"}
    assert any(c.argv[1] == "launch" and "--record" in c.argv for c in readme)
    assert {c.argv[2] for c in IDIOTYPIC if c.argv[1] == "topic"} >= {"list", "info", "hz",
                                                                       "echo"}
    assert all(c.argv[0] == VENV_BIN + "idiotypic" for c in IDIOTYPIC), \
        "say `.venv/bin/idiotypic`, as the README's top says"


@pytest.mark.parametrize("command", IDIOTYPIC, ids=[str(c)[:90] for c in IDIOTYPIC])
def test_every_idiotypic_command_parses(command: Command, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(ROOT)
    try:
        build_parser().parse_args(command.argv[1:])
    except SystemExit as exc:
        pytest.fail(f"{command}: {capsys.readouterr().err.strip()} ({exc.code})")


def test_every_command_is_one_a_fresh_shell_runs() -> None:
    """A venv tool by its path, `make`, or a shell built-in: never a bare `python`, `pytest` or
    `idiotypic`, which work only in an activated venv."""
    odd = [str(c) for c in RUNNABLE
           if not c.argv[0].startswith(VENV_BIN) and c.argv[0] not in SHELL | {"make"}]
    assert not odd, odd


def test_python_m_and_pytest_are_spelled_with_the_venv() -> None:
    """In the blocks and in the text (`python -m benchmarks world`): `.venv/bin/python -m`."""
    bare = [f"{page}: ...{text[max(0, m.start() - 30):m.end() + 30]!r}"
            for page, text in PAGES.items()
            for m in re.finditer(r"(?<![\w/.])python3? -m\b|(?:^|`)pytest(?= )", text, re.M)]
    assert not bare, bare


def test_ros_install_commands_stay_in_their_section() -> None:
    """`ros2` and `colcon` are not in the venv: only a page's section for a ROS 2 install may
    use them."""
    used = [str(c) for c in RUNNABLE if c.argv[0] in FOR_ROS_INSTALL]
    assert not used, used


def test_the_blocks_need_no_bash() -> None:
    """The blocks are `sh`: no brace expansion (`/sonar/rear_{0..7}` is one literal word in
    dash, a topic no bag has)."""
    braced = [w for c in ALL for w in c.argv if re.search(r"\{[^}]*(\.\.|,)[^}]*\}", w)]
    assert not braced, braced


def test_every_topic_it_plays_or_inspects_is_a_graph_topic() -> None:
    from idiotypic_robot.nodes.common import TOPICS

    named = []
    for c in IDIOTYPIC:
        argv = c.argv
        if argv[1:3] == ["bag", "play"] and "--topics" in argv:
            rest = argv[argv.index("--topics") + 1:]
            named += rest[:next((i for i, w in enumerate(rest) if w.startswith("-")), len(rest))]
        if argv[1] == "topic" and argv[2] in ("info", "hz", "echo"):
            named.append(argv[3])
    assert "/sonar/rear_7" in named
    assert set(named) <= set(TOPICS), sorted(set(named) - set(TOPICS))


def test_every_venv_tool_module_and_make_target_it_names_exists() -> None:
    tools = {c.argv[0] for c in RUNNABLE if c.argv[0].startswith(VENV_BIN)}
    assert VENV_BIN + "idiotypic" in tools
    for tool in tools:
        assert (ROOT / tool).is_file(), tool
    sys.path.insert(0, str(ROOT))  # `-m` finds the checkout's top-level packages (benchmarks)
    try:
        for c in RUNNABLE:
            if c.argv[0] == VENV_BIN + "python":
                assert c.argv[1] == "-m", str(c)
                assert importlib.util.find_spec(c.argv[2]) is not None, str(c)
    finally:
        sys.path.remove(str(ROOT))
    targets = set(re.findall(r"^([\w-]+):", (ROOT / "Makefile").read_text(), re.M))
    for c in RUNNABLE:
        if c.argv[0] == "make":
            assert set(c.argv[1:]) <= targets, str(c)


def _option_value(argv: list[str], option: str) -> str | None:
    if option not in argv:
        return None
    i = argv.index(option) + 1
    return argv[i] if i < len(argv) and not argv[i].startswith("-") else None


def outputs(c: Command) -> list[str]:
    """The files and folders a command writes (defaults of a bare `--record` and of `bag
    recover` are bags/..., git-ignored, and not listed)."""
    argv = c.argv
    if argv[0] == "mkdir":
        return [w.rstrip("/") + "/" for w in argv[1:] if not w.startswith("-")]
    written = [*c.writes]
    written += [v for o in OUTPUT_OPTIONS if (v := _option_value(argv, o))]
    if argv[0].endswith("idiotypic") and argv[1] == "report" and "--out" not in argv:
        written.append(argv[2])  # the report is written into the first results dir
    return written


def _path_like(word: str) -> str | None:
    """The relative path a word names, if it looks like one (name:=value: the value)."""
    if ":=" in word:
        word = word.split(":=", 1)[1]
    if word.startswith(("-", "/", "<")) or "://" in word or "$" in word:
        return None
    return word if "/" in word or word.endswith(PATH_SUFFIXES) else None


def _made_before(path: str, made: list[str]) -> bool:
    return any(path == m.rstrip("/") or path.startswith(m.rstrip("/") + "/") for m in made)


def test_every_file_a_command_reads_is_there_or_made_before_on_its_page() -> None:
    """A fresh shell on a clean clone, a page top to bottom: nothing read that the checkout or
    an earlier command of the page does not give."""
    missing = []
    for page in PAGES:
        made: list[str] = []
        for c in (c for c in RUNNABLE if c.page == page):
            written = outputs(c)
            for word in c.argv[1:]:
                path = _path_like(word)
                if path and path not in written and not (ROOT / path).exists() \
                        and not _made_before(path, made):
                    missing.append(f"{c}: {path}")
            made += written
    assert not missing, missing


def test_every_file_a_command_writes_is_scratch_or_git_ignored() -> None:
    """git status stays clean: outputs go to /tmp or a folder .gitignore names (tmp/, bags/,
    results/, build/), never beside the sources or over a committed file."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    written = {(str(c), path) for c in RUNNABLE for path in outputs(c)}
    absolute = [f"{c}: {p}" for c, p in written
                if p.startswith("/") and not p.startswith(("/tmp/", "/dev/"))]
    assert not absolute, f"not on a clean clone elsewhere: {absolute}"
    relative = sorted({p for _, p in written if not p.startswith("/")})
    done = subprocess.run(["git", "check-ignore", "--stdin"], cwd=ROOT, text=True,
                          input="\n".join(relative) + "\n", capture_output=True, timeout=60)
    assert done.returncode in (0, 1), done.stderr
    ignored = set(done.stdout.splitlines())
    kept = [f"{c}: {p}" for c, p in sorted(written) if not p.startswith("/") and p not in ignored]
    assert not kept, kept


def _starts() -> list[tuple[Command, str]]:
    """(command, place) of every new study, protocol or named recording."""
    found = []
    for c in IDIOTYPIC:
        if c.argv[1] in STARTS and "--resume" not in c.argv:
            found.append((c, _option_value(c.argv, "--out")))
        if c.argv[1] == "launch" and (path := _option_value(c.argv, "--record")):
            found.append((c, path))
    return found


def test_no_two_commands_start_results_in_the_same_place() -> None:
    """Followed top to bottom, a second new study, protocol or recording into the same place
    is refused ("already holds results", "exists"): a page starts each place once, only
    --resume reuses one, and a place two pages start is started by the same command."""
    starts = _starts()
    assert len(starts) >= 8
    for page in PAGES:
        places = [p for c, p in starts if c.page == page]
        assert len(places) == len(set(places)), (page, sorted(places))
    by_place: dict[str, set[tuple[str, ...]]] = {}
    for c, place in starts:
        by_place.setdefault(place, set()).add(tuple(c.argv))
    assert all(len(v) == 1 for v in by_place.values()), \
        {p: sorted(v) for p, v in by_place.items() if len(v) > 1}
    for c in IDIOTYPIC:
        if "--resume" in c.argv:
            assert (c.page, _option_value(c.argv, "--out")) in \
                {(s.page, p) for s, p in starts}, str(c)


LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def test_every_relative_link_resolves() -> None:
    files = [p for p in ROOT.rglob("*.md")
             if p.relative_to(ROOT).parts[0] not in
             {".venv", ".git", "build", "results", "tmp", "bags", "install", "log"}]
    assert ROOT / README in files and len(files) > len(PAGES) - 1
    broken = []
    for path in files:
        for m in LINK.finditer(path.read_text()):
            target = m[1].split("#", 1)[0]
            if not target or re.match(r"[a-z][a-z0-9+.-]*:", target):
                continue  # an anchor in the page, or a URL
            if not (path.parent / target).exists():
                broken.append(f"{path.relative_to(ROOT)}: {m[1]}")
    assert not broken, broken


def _one(fragment: str, page: str = README) -> list[str]:
    (found,) = [c.argv for c in _of(page) if fragment in shlex.join(c.argv)]
    return found


def test_the_worked_example_runs_as_written() -> None:
    out = subprocess.run([*CLI, *_one("explain --paratope")[1:]], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "WINNER" in out.stdout


def _verdicts() -> dict[str, str]:
    """The anatomy verdict each page quotes (its generated block), whitespace folded."""
    found = {}
    for page, text in PAGES.items():
        m = re.search(r"<!-- BEGIN GENERATED anatomy-verdict[^>]*-->\n```text\n(.*?)```", text,
                      re.S)
        if m:
            found[page] = " ".join(m[1].split())
    return found


def test_the_render_example_makes_its_own_run_file(tmp_path: Path) -> None:
    """The README's run, then its pictures and anatomy, in an empty folder: nothing the README
    does not make."""
    (tmp_path / "tmp").mkdir()  # the README's `mkdir -p tmp`
    run = _one("--timeout 300 --json")
    (written,) = [c.writes for c in _of(README) if c.argv == run]
    with (tmp_path / written[0]).open("w") as f:
        done = subprocess.run([*CLI, *run[1:]], cwd=tmp_path, stdout=f, text=True,
                              stderr=subprocess.PIPE, timeout=300)
    assert done.returncode == 0, done.stderr
    for fragment in ("--out tmp/run.png", "--out tmp/part.png"):
        out = subprocess.run([*CLI, *_one(fragment)[1:]], cwd=tmp_path, capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 0, out.stderr
    assert (tmp_path / "tmp" / "run.png").stat().st_size > 10_000
    assert (tmp_path / "tmp" / "part.png").stat().st_size > 10_000
    anatomy = subprocess.run([*CLI, *_one("anatomy tmp/run.json")[1:]], cwd=tmp_path,
                             capture_output=True, text=True, timeout=120)
    assert anatomy.returncode == 0, anatomy.stderr
    assert (tmp_path / "tmp" / "anatomy.png").stat().st_size > 10_000
    # the verdict the pages quote is this run's
    quoted = _verdicts()
    assert {README, "docs/runs.md"} <= set(quoted)
    first = " ".join(anatomy.stdout.splitlines()[0].split())
    assert all(v == first for v in quoted.values()), (first, quoted)


def test_the_runs_csv_example_gives_table_vii(tmp_path: Path, monkeypatch) -> None:
    """docs/reproducing.md's Python block, run on a report of made-up `main` runs, prints
    Table VII's S1 mean S of that report."""
    from idiotypic_robot.cli.main import main

    (code,) = [c for text in PAGES.values()
               for c in re.findall(r"^```python\n(.*?)^```", text, re.M | re.S)]
    results = _made_up_main_results(tmp_path)
    out_dir = tmp_path / "docs" / "paper-results"  # where the page reads the committed one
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
