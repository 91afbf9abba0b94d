"""The parts of README.md and worlds/README.md that repeat data, generated from the data.

    python -m idiotypic_robot.docs           # rewrite the generated blocks
    python -m idiotypic_robot.docs --check   # exit 1 naming every stale block

A generated block sits between `<!-- BEGIN GENERATED NAME ... -->` and `<!-- END GENERATED
NAME -->`: the world facts and layout (sim.world_doc, from worlds/*.yaml), the topic table
(nodes.common.TOPICS) and each node's parameters (params.table with config/params defaults).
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


def _worlds() -> list:
    from idiotypic_robot.sim import load_world

    return [load_world(world_path(name)) for name in WORLDS]


def world_facts() -> str:
    from idiotypic_robot.sim import SimParams
    from idiotypic_robot.sim.world_doc import facts_table

    return facts_table(_worlds(), SimParams.from_yaml())


def maze_layout() -> str:
    from idiotypic_robot.sim.world_doc import layout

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
                specs = group.specs()
                counts = Counter(interval(s) for s in specs)
                usual = counts.most_common(1)[0][0]
                ranges = "; ".join([usual] + [f"`{s.name}` {interval(s)}" for s in specs
                                              if interval(s) != usual])
                names = ", ".join(f"`{s.name}`" for s in specs[:2])
                lines.append(f"- {SUMMARISED[group].format(names=names, interval=ranges)}")
            else:
                lines += [f"- {s.doc()}" for s in group.specs()]
        return "\n".join(lines)

    return render


BLOCKS: dict[str, dict[str, Callable[[], str]]] = {
    "README.md": {
        "world-facts": world_facts,
        "topics": topic_table,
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
