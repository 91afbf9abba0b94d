"""Every parameter of params.table: the nodes, the core dataclasses (and their params files),
the CLI and the protocol checker accept and refuse the same values.

For each parameter the probes are its range's ends, the values just outside them (and an open
end itself), a value inside, a value of the wrong type and an unknown choice. Every surface
that takes the parameter gives its verdict on every probe; the verdicts must be equal.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from idiotypic_robot.cli.main import build_parser
from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.params.checks import check_timing
from idiotypic_robot.params.spec import check_value
from idiotypic_robot.paths import config_path, world_path

ENTRIES = [(g, e) for g in table.GROUPS for e in g.entries]
TIMING = ("arbitration_every", "learning_offset")


def probes(entry: table.Entry) -> list[Any]:
    """Values at and around the edges of `entry`'s range, and of the wrong type."""
    base = entry.type.removesuffix("[]")
    out: list[Any] = []
    if entry.range is not None:
        low, high = entry.range
        for end, outward, inward in ((low, -math.inf, math.inf), (high, math.inf, -math.inf)):
            if math.isinf(end):
                continue
            if base == "int":
                out += [int(end), int(end) + (1 if outward > 0 else -1)]
            else:
                out += [float(end), math.nextafter(end, outward), math.nextafter(end, inward)]
        if not math.isinf(high) and not math.isinf(low):
            out.append((low + high) / 2 if base == "double" else int((low + high) // 2))
    wrong = {"double": ["abc", True], "int": [2.5, "abc", True], "string": [3],
             "bool": ["yes", 1]}[base]
    out += wrong
    if entry.choices:
        out += [*entry.choices, "S9"]
    if entry.type.endswith("[]"):
        out = [[v] for v in out if not isinstance(v, list)] + [1.0]
    return out


def verdict(fn: Callable[[], Any]) -> bool:
    """True if `fn` accepts (returns), False if it refuses with a one-line error."""
    try:
        fn()
    except InputError as exc:
        assert "\n" not in str(exc)
        return False
    except SystemExit as exc:  # argparse: one-line usage error, status 2
        assert exc.code == 2
        return False
    return True


# ---- surfaces -------------------------------------------------------------------------------

def node_verdicts(group: table.Group, entry: table.Entry, value: Any) -> dict[str, bool]:
    """What each node that declares the parameter does with `-p NAME:=value` at start: its
    declared spec's check, then (graph nodes) the loop-timing rule, as in their __init__."""
    from idiotypic_robot.nodes import (
        antigen_node,
        arbiter_node,
        foxglove_node,
        recorder_node,
        sim_node,
    )

    modules = {"sim_node": sim_node, "antigen_node": antigen_node,
               "arbiter_node": arbiter_node, "recorder_node": recorder_node,
               "foxglove_node": foxglove_node}
    out = {}
    for node in group.nodes:
        specs = {s.name: s for s in modules[node].param_specs()}

        def start(specs: dict = specs, node: str = node) -> None:
            checked = check_value(specs[entry.name], value)
            if node in table.GRAPH_NODES:
                check_timing({**{n: specs[n].default for n in TIMING}, entry.name: checked})

        out[f"node {node}"] = verdict(start)
    return out


def core_verdicts(group: table.Group, entry: table.Entry, value: Any,
                  tmp: Path) -> dict[str, bool]:
    """The core dataclass built with the value, and its loader reading a params file with it."""
    from idiotypic_robot.core.antigens import Thresholds
    from idiotypic_robot.core.config import network_params
    from idiotypic_robot.core.learning import RewardParams
    from idiotypic_robot.core.network import NetworkParams
    from idiotypic_robot.headless.runner import LoopTiming
    from idiotypic_robot.sim import SimParams

    name = entry.name
    loaders: dict[str, tuple[Callable[[], Any], Callable[[Path], Any]]] = {
        "network.yaml": (lambda: NetworkParams(**{name: value}), network_params),
        "learning.yaml": (lambda: RewardParams(**{**table.LEARNING.load(), name: value}),
                          RewardParams.from_yaml),
        "antigens.yaml": (lambda: Thresholds(**{**table.THRESHOLDS.load(), name: value}),
                          Thresholds.from_yaml),
        "control.yaml": (lambda: LoopTiming(**{**table.CONTROL.load(), name: value}),
                         LoopTiming.from_yaml),
        "sim.yaml": (lambda: dataclasses.replace(SimParams.from_yaml(), **{name: value}),
                     SimParams.from_yaml),
    }
    out = {}
    values = dict(group.load())
    values[name] = value
    path = tmp / group.file
    path.write_text(yaml.safe_dump({group.section: {"ros__parameters": values}}))
    build, load = loaders.get(group.file, (None, lambda p: group.load(p)))
    if build is not None and name != "learning":  # NetworkParams holds it as `weak`
        out["dataclass"] = verdict(build)
    out[f"file {group.file}"] = verdict(lambda: load(path))
    return out


def _cli_text(value: Any) -> str | None:
    """`value` as typed on a command line (None: text cannot be of another type)."""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return value
    return None


CLI = {  # parameter -> command lines that set it (OPTION, then the value)
    "system": [["run", "--system"], ["explain", "--system"], ["launch", "--system"]],
    "k1": [["run", "--k1"], ["explain", "--k1"], ["launch", "--k1"]],
    "b": [["run", "--b"], ["explain", "--b"], ["launch", "--b"]],
    "k2": [["run", "--k2"], ["explain", "--k2"], ["launch", "--k2"]],
    "seed": [["run", "--seed"], ["launch", "--seed"], ["demo", "--seed"]],
    "timeout": [["run", "--timeout"], ["launch", "--timeout"], ["demo", "--timeout"]],
    "real_time_factor": [["launch", "--real-time-factor"]],
    **{name: [["anatomy", "--" + name.replace("_", "-")]] for name in table.ANATOMY.names},
}
REQUIRED = {"run": ["--world", "w.yaml", "--paratope", "p.csv"],
            "launch": ["--world", "w.yaml", "--paratope", "p.csv"],
            "explain": ["--paratope", "p.csv", "--antigens", "1"], "demo": [],
            "anatomy": ["run.json"]}


def cli_verdicts(entry: table.Entry, value: Any) -> dict[str, bool]:
    text = _cli_text(value)
    if text is None or entry.name not in CLI:
        return {}
    parser = build_parser()
    return {f"cli {' '.join(cmd)}": verdict(
        lambda cmd=cmd: parser.parse_args([cmd[0], *REQUIRED[cmd[0]], cmd[1], text]))
        for cmd in CLI[entry.name]}


PROTOCOL = {"system": "system", "k1": "k1", "b": "b", "k2": "k2", "timeout": "timeout",
            "seed": "seeds", "learning": "weak"}


def protocol_verdicts(entry: table.Entry, value: Any) -> dict[str, bool]:
    from idiotypic_robot.experiments.protocol import build_protocol, load_settings

    key = PROTOCOL.get(entry.name)
    if key is None:
        return {}
    if key == "seeds":
        value = [value]
    elif key == "weak":  # the protocol's face of the learning scheme
        value = {"weak": True, "strong": False}.get(value, value)
    group = {"id": "g", "system": "S3", "world": "maze.yaml", "paratopes": ["P1"], "seeds": 1,
             key: value}
    doc = {"name": "probe", "phi": 9.0, "groups": [group]}
    settings = load_settings()
    return {"protocol": verdict(lambda: build_protocol(json.loads(json.dumps(doc)),
                                                       "probe.yaml", settings))}


# ---- the test -----------------------------------------------------------------------------------

@pytest.mark.parametrize(("group", "entry"), ENTRIES,
                         ids=[f"{g.file}:{e.name}" for g, e in ENTRIES])
def test_every_surface_agrees(group: table.Group, entry: table.Entry, tmp_path: Path) -> None:
    if entry.nested:  # colors: each name is a string parameter colors.NAME on the node
        entry = dataclasses.replace(entry, name="colors.cyan", nested=False)
        values = probes(entry)
        specs = {s.name: s for s in group.specs()}
        for value in values:
            assert verdict(lambda v=value: check_value(specs["colors.cyan"], v)) == \
                verdict(lambda v=value: check_value(entry, v))
        return
    for value in probes(entry):
        seen = {**node_verdicts(group, entry, value), **core_verdicts(group, entry, value,
                                                                       tmp_path),
                **cli_verdicts(entry, value), **protocol_verdicts(entry, value)}
        assert len(set(seen.values())) == 1, f"{entry.name} = {value!r}: {seen}"


def test_every_parameter_is_walked_and_declared_by_a_node() -> None:
    names = {(g.file, g.section, e.name) for g, e in ENTRIES}
    assert len(names) == len(ENTRIES) > 100
    declared = {s.name for node in table.NODE_GROUPS for s in table.node_specs(node)}
    assert {e.name for g, e in ENTRIES if not e.nested and g.nodes} <= declared
    assert set(CLI) | set(PROTOCOL) <= {e.name for _, e in ENTRIES}


def test_the_probes_hit_both_verdicts() -> None:
    """The walk would prove nothing if every probe were accepted (or refused)."""
    k2 = table.entry("k2")
    accepted = [v for v in probes(k2) if verdict(lambda v=v: check_value(k2, v))]
    assert 0.0 in accepted and math.nextafter(1.0, 0.0) in accepted
    assert 1.0 not in accepted and -5e-324 not in accepted and "abc" not in accepted
    assert world_path("maze.yaml").is_file() and config_path("params").is_dir()
