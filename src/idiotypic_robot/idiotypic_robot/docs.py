"""The parts of README.md and worlds/README.md that repeat data, generated from the data.

    python -m idiotypic_robot.docs           # rewrite the generated blocks
    python -m idiotypic_robot.docs --check   # exit 1 naming every stale block

A generated block sits between `<!-- BEGIN GENERATED NAME ... -->` and `<!-- END GENERATED
NAME -->`: the world facts and layout (sim.world.doc, from worlds/*.yaml), the topic table
(nodes.common.TOPICS), each node's parameters (params.table with config/params defaults) and
the keys of a run summary (from a real run, described by SUMMARY_FIELDS).
test/test_docs.py checks that regenerating gives the committed files.
"""

from __future__ import annotations

import re
import sys
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path

from idiotypic_robot.argparsing import Parser
from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.paths import share_dir, world_path

WORLDS = ("maze.yaml", "mirror.yaml")
TOOL = "python -m idiotypic_robot.docs"
# Groups listed as one line in a node's parameter list, with a few example names.
SUMMARISED = {
    table.SIM: "every simulator value of config/params/sim.yaml (e.g. {names}) under its own "
               "name, with its range in idiotypic_robot.params.table",
    table.LEARNING: "every reward scale of config/params/learning.yaml (e.g. {names}) under its "
                    "own name (double, range {interval})",
}


# What each key of a run summary holds (`idiotypic run --json`, `launch --json`, `bag report`'s
# summary.json). The README's list is made from the keys a real run's summary has, in their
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


BLOCKS: dict[str, dict[str, Callable[[], str]]] = {
    "README.md": {
        "world-facts": world_facts,
        "topics": topic_table,
        "summary-fields": summary_fields,
        **{f"{n}-parameters": node_parameters(n) for n in table.GRAPH_NODES},
    },
    "worlds/README.md": {"world-facts": world_facts, "maze-layout": maze_layout},
}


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


def stale(root: Path | None = None, write: bool = False) -> list[str]:
    """Files whose generated blocks differ from what the data gives (rewritten if `write`)."""
    root = root or share_dir()
    out = []
    for rel, blocks in BLOCKS.items():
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


if __name__ == "__main__":
    sys.exit(main())
