"""The parts of README.md, docs/*.md and worlds/README.md that repeat data, generated from it.

    .venv/bin/python -m idiotypic_robot.docs           # rewrite the generated blocks
    .venv/bin/python -m idiotypic_robot.docs --check   # exit 1 naming every stale block

A generated block sits between `<!-- BEGIN GENERATED NAME ... -->` and `<!-- END GENERATED
NAME -->`. BLOCKS says which page holds which block:

- README.md: what `make demo`'s run prints (the demo's run, headless: a lockstep graph run
  gives the same summary), the anatomy verdict of the README's example run, and the headline
  results against the paper (docs.results, from docs/paper-results/report.json, the committed
  report);
- docs/reproducing.md: every result claim (docs.comparison: ours beside the paper's with a
  computed verdict, and which measures agree; docs.results: what Figs. 3, 5 and 6 show);
- docs/calibration.md: the study's trials and the adopted S1 against the paper's and the
  acceptance (docs.calibration, from docs/calibration/s1/ and report.json);
- docs/beyond.md: the generalisation, idiotope and evolved protocols' tables and outcomes
  (docs.beyond, from docs/beyond/*/runs.csv);
- docs/speed.md, reproducing.md, calibration.md, beyond/evolved-paratopes.md: every speed
  figure, quoted from the kept `make bench` record with its date and load (docs.speed);
- docs/runs.md: the keys of a run summary (from a real run, described by SUMMARY_FIELDS);
- docs/contacts.md and worlds/README.md: the world facts (sim.world.doc, from worlds/*.yaml),
  and in worlds/README.md the layout sketch;
- docs/topics.md: the topic table (nodes.common.TOPICS);
- docs/parameters.md: each node's parameters (params.table with config/params defaults) and
  the settings of the launcher, the topic tools and `idiotypic anatomy`;
- docs/testing.md: the test catalogue (each test file git tracks, its docstring's first
  paragraph).

The speed table of docs/speed.md is written by benchmarks/speed_table.py from a `make bench`
record, which then rewrites the speed blocks here. test/test_docs.py checks that regenerating
gives the committed files; test_docs_results.py and test_docs_speed.py that the words say what
the data does.
"""

from __future__ import annotations

import ast
import re
import shlex
import sys
import tempfile
import textwrap
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path

from idiotypic_robot.argparsing import Parser
from idiotypic_robot.docs import beyond, calibration, comparison, results, speed
from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.paths import share_dir, world_path

WORLDS = ("maze.yaml", "mirror.yaml")
TOOL = ".venv/bin/python -m idiotypic_robot.docs"
# Groups listed as one line in a node's parameter list, with a few example names.
SUMMARISED = {
    table.SIM: "every simulator value of config/params/sim.yaml (e.g. {names}) under its own "
               "name, with its range in idiotypic_robot.params.table",
    table.LEARNING: "every reward scale of config/params/learning.yaml (e.g. {names}) under its "
                    "own name (double, range {interval})",
}


# What each key of a run summary holds (`idiotypic run --json`, `launch --json`, `bag report`'s
# summary.json). docs/runs.md's list is made from the keys a real run's summary has, in their
# order; a key without a line here is an error (test/test_docs.py).
SUMMARY_FIELDS = {
    "finished": "true if the robot reached the goal",
    "t": "simulated s at the end (the timeout when unfinished)",
    "stalls": "n_s, the stall selections",
    "score": "S = (phi n_s + t) / 2",
    "phi": "the phi S uses (config/score.yaml)",
    "good": "S below good_score (config/score.yaml); null for an unfinished run",
    "bad": "S above bad_score; null for an unfinished run",
    "periods": "arbitration periods run",
    "rates": "reinforcement success, antibody change, idiotypic difference and "
             "success-when-different, `overall` and during `stalls`, in percent",
    "stall_selections": "[period, antibody] of each stall selection",
    "long_stall_sequences": "each run of consecutive stall periods longer than one",
    "long_stall_summary": "their count, mean length, repeats and change rate",
    "world": "the world's name",
    "system": "S1, S2 or S3",
    "seed": "the simulator noise seed",
    "weak": "true with the weak learning scheme",
    "k1": "the network's suppression weight",
    "b": "the concentration rate constant",
    "k2": "the death rate",
    "doorways_passed": "doorways the robot went through",
    "selections": "period, t, dominant, presenting, stage-1 winner, winner and reward of "
                  "each arbitration",
    "trajectory": "[t, x, y, yaw, antibody, refused] per tick (refused: 1 if the contact model "
                  "refused part of the tick's move; a launch's or bag's summary has the first "
                  "five)",
    "final_paratope": "the 16 x 8 paratope at the end (the start of a Mirror World run)",
    "final_concentrations": "the 16 concentrations at the end",
    "final_pose": "[x, y, yaw] of the robot at the end (m, rad; the calibration's progress "
                  "term reads it)",
    "idiotope": "`variable` (a fixed-idiotope summary has no `idiotope` key)",
    "final_idiotope": "the 16 x 8 idiotope at the end (variable idiotope only)",
}


def summary_keys() -> list[str]:
    """The keys of a real run summary: one simulated second of a variable-idiotope S3 run
    (the only kind whose summary has every key)."""
    from idiotypic_robot.headless.runner import run_headless
    from idiotypic_robot.paths import config_path

    summary = run_headless({"world": str(world_path(WORLDS[0])), "system": "S3",
                            "paratope": str(config_path("paratope", "P1.csv")), "timeout": 1.0,
                            "idiotope_mode": "variable"})
    return list(summary)


def summary_fields() -> str:
    keys = summary_keys()
    missing = [k for k in keys if k not in SUMMARY_FIELDS]
    if missing:
        raise InputError(f"run summary key {missing[0]!r} has no line in docs.SUMMARY_FIELDS")
    return "\n".join(f"- `{key}`: {SUMMARY_FIELDS[key]}" for key in keys)


def _worlds() -> list:
    from idiotypic_robot.sim import load_world

    return [load_world(world_path(name)) for name in WORLDS]


def world_facts() -> str:
    from idiotypic_robot.sim import SimParams
    from idiotypic_robot.sim.world.doc import facts_table

    return facts_table(_worlds(), SimParams.from_yaml())


def maze_layout() -> str:
    from idiotypic_robot.sim.world.doc import layout

    return "```\n" + layout(_worlds()[0]) + "\n```"


def topic_table() -> str:
    from idiotypic_robot.nodes.common import topic_table_markdown

    return topic_table_markdown()


def node_parameters(node: str) -> Callable[[], str]:
    """The markdown list of `node`'s parameters (summarised groups as one line each)."""

    def render() -> str:
        from idiotypic_robot.params.spec import interval

        lines = []
        for group in table.NODE_GROUPS[node]:
            if group in SUMMARISED:
                # numbers summarised; the few choices (strings) listed in full
                specs = [s for s in group.specs() if not s.choices]
                others = [s for s in group.specs() if s.choices]
                counts = Counter(interval(s) for s in specs)
                usual = counts.most_common(1)[0][0]
                ranges = "; ".join([usual] + [f"`{s.name}` {interval(s)}" for s in specs
                                              if interval(s) != usual])
                names = ", ".join(f"`{s.name}`" for s in specs[:2])
                lines.append(f"- {SUMMARISED[group].format(names=names, interval=ranges)}")
                lines += [f"- {s.doc()}" for s in others]
            else:
                lines += [f"- {s.doc()}" for s in group.specs()]
        return "\n".join(lines)

    return render


def group_settings(group: table.Group) -> Callable[[], str]:
    """The markdown list of one params.table group's settings (the launcher's, the topic
    tools', anatomy's: no node declares them)."""
    return lambda: "\n".join(f"- {s.doc()}" for s in group.specs())


def recorder_parameters() -> str:
    return "\n".join(f"- {s.doc()}" for s in table.node_specs(table.RECORDER_NODE))


def foxglove_parameters() -> str:
    """foxglove_node's own parameters, then the recorder's it shares (foxglove_node.SHARED)."""
    from idiotypic_robot.nodes.foxglove_node import SHARED

    shared = [s for s in table.node_specs(table.RECORDER_NODE) if s.name in SHARED]
    return "\n".join(f"- {s.doc()}" for s in table.node_specs(table.FOXGLOVE_NODE) + shared)


def _cli(argv: list[str]) -> str:
    """What `idiotypic ARGV` prints on stdout: the command as a user types it, in a process of
    its own (docs and cli are independent layers, neither imports the other)."""
    import subprocess

    done = subprocess.run([sys.executable, "-m", "idiotypic_robot.cli", *argv], cwd=share_dir(),
                          capture_output=True, text=True, timeout=600)
    if done.returncode:
        raise InputError(f"idiotypic {shlex.join(argv)}: exit {done.returncode}: "
                         f"{done.stderr.strip()}")
    return done.stdout


def _text(lines: str) -> str:
    return "```text\n" + lines.rstrip("\n") + "\n```"


# The run of `make demo` (`idiotypic demo`'s defaults: world, system, paratope, seed; a test
# checks they are cli/demo.py's), headless: a lockstep graph run gives the same summary
# (test/test_graph_lockstep.py).
DEMO_RUN = ["run", "--world", "maze", "--system", "S3", "--paratope", "P4", "--seed", "2"]


def demo_summary() -> str:
    """The summary `make demo`'s graph run prints."""
    return _text(_cli(DEMO_RUN))


# The README's example run (its `idiotypic run ... --json > tmp/run.json`), whose anatomy
# verdict the README quotes; test/test_readme.py runs the README's commands and compares.
EXAMPLE_RUN = ["run", "--world", "maze", "--paratope", "P1", "--seed", "1", "--timeout", "300",
               "--json"]


def anatomy_verdict() -> str:
    """The first line of `idiotypic anatomy` on EXAMPLE_RUN's summary, wrapped."""
    summary = _cli(EXAMPLE_RUN)
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run.json"
        run.write_text(summary)
        verdict = _cli(["anatomy", str(run)]).splitlines()[0]
    return _text(textwrap.fill(verdict, 92))


def test_files() -> list[Path]:
    """The test files the catalogue lists: test/test_*.py as git tracks them (so a test file
    still being written, not yet added, does not make the committed pages stale), or every one
    in the folder outside a git checkout."""
    import subprocess

    folder = share_dir() / "test"
    try:
        done = subprocess.run(["git", "ls-files", "-z", "--", "test_*.py"], cwd=folder,
                              capture_output=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        done = None
    if done is not None and done.returncode == 0:
        return sorted(folder / name for name in done.stdout.decode().split("\0")
                      if name and (folder / name).is_file())
    return sorted(folder.glob("test_*.py"))


def test_catalogue() -> str:
    """One line per test file: its name (linked) and its docstring's first paragraph."""
    folder = share_dir() / "test"
    files = test_files()
    if not files:
        raise InputError(f"{folder}: no test files (the catalogue is made in a checkout)")
    lines = []
    for path in files:
        text = path.read_text()
        doc = ast.get_docstring(ast.parse(text))
        if not doc:
            raise InputError(f"{path}: no docstring (the test catalogue quotes it)")
        first = " ".join(doc.split("\n\n")[0].split())
        alone = " (`alone`)" if "mark.alone" in text else ""
        lines.append(f"- [`{path.name}`](../test/{path.name}){alone}: {first}")
    return "\n".join(lines)


BLOCKS: dict[str, dict[str, Callable[[], str]]] = {
    "README.md": {
        "demo-summary": demo_summary,
        "anatomy-verdict": anatomy_verdict,
        "headline-results": results.headline_results,
    },
    "docs/reproducing.md": {
        "paper-comparison": comparison.paper_comparison,
        "sweeps": results.sweeps,
        "agreement": comparison.agreement,
    },
    "docs/calibration.md": {"study": calibration.study, "acceptance": calibration.acceptance},
    "docs/beyond.md": {"generalisation": beyond.generalisation, "idiotope": beyond.idiotope,
                       "evolved": beyond.evolved},
    "docs/runs.md": {"summary-fields": summary_fields, "anatomy-verdict": anatomy_verdict},
    "docs/contacts.md": {"world-facts": world_facts},
    "docs/topics.md": {"topics": topic_table},
    "docs/parameters.md": {
        **{f"{n}-parameters": node_parameters(n) for n in table.GRAPH_NODES},
        "recorder_node-parameters": recorder_parameters,
        "foxglove_node-parameters": foxglove_parameters,
        "launch-settings": group_settings(table.LAUNCH),
        "topic-settings": group_settings(table.TOPIC_TOOLS),
        "anatomy-settings": group_settings(table.ANATOMY),
    },
    "docs/testing.md": {"test-catalogue": test_catalogue},
    "worlds/README.md": {"world-facts": world_facts, "maze-layout": maze_layout},
}
for _page, _blocks in speed.blocks().items():
    BLOCKS.setdefault(_page, {}).update(_blocks)


def _pattern(name: str) -> re.Pattern[str]:
    return re.compile(rf"(<!-- BEGIN GENERATED {re.escape(name)}\b[^>]*-->\n)(.*?)"
                      rf"(<!-- END GENERATED {re.escape(name)} -->)", re.S)


def regenerate(text: str, blocks: dict[str, Callable[[], str]], where: str) -> str:
    """`text` with every named block's content replaced by its generator's output."""
    for name, make in blocks.items():
        pattern = _pattern(name)
        if not pattern.search(text):
            raise InputError(f"{where}: no generated block {name!r} "
                             f"(<!-- BEGIN GENERATED {name} --> ... <!-- END GENERATED {name} -->)")
        body = make().rstrip("\n") + "\n"
        text = pattern.sub(lambda m, body=body: m[1] + body + m[3], text)
    return text


def stale(root: Path | None = None, write: bool = False,
          only: dict[str, dict[str, Callable[[], str]]] | None = None) -> list[str]:
    """Files whose generated blocks differ from what the data gives (rewritten if `write`);
    `only` some of BLOCKS (benchmarks.speed_table: speed.blocks())."""
    root = root or share_dir()
    out = []
    for rel, blocks in (BLOCKS if only is None else only).items():
        path = root / rel
        try:
            text = path.read_text()
        except OSError as exc:
            raise InputError(f"{path}: cannot read ({exc.strerror})") from None
        fresh = regenerate(text, blocks, str(path))
        if fresh != text:
            out.append(rel)
            if write:
                path.write_text(fresh)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = Parser(prog=TOOL, description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report stale files")
    args = parser.parse_args(argv)
    try:
        files = stale(write=not args.check)
    except InputError as exc:
        print(f"{TOOL}: error: {exc}", file=sys.stderr)
        return 2
    if args.check and files:
        print(f"{TOOL}: stale generated blocks in {', '.join(files)} (run `{TOOL}`)",
              file=sys.stderr)
        return 1
    for rel in files:
        print(f"rewrote {rel}")
    return 0

