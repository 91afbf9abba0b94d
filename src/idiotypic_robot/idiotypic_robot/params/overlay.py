"""ROS 2 params files (`idiotypic launch --params`) as the config files a headless run reads.

`idiotypic run --params F` takes the very files `idiotypic launch --params F` hands to every
node of the graph, with the same precedence: the project's files of config/params/, then each
params file in order (a node's own section over `/**`, as ROS applies them), then the
command's options. `run_overlay` turns the files into replacement documents of config/params/
(paths.config_overlay), so the run's loaders (network, rewards, thresholds, loop timing,
simulator) read exactly the values the graph's nodes would start with.

Parameters that only the graph has (real-time factor, lockstep, QoS, ...) change nothing in a
headless run; `world`, `seed` and `paratope_file` are always set by the command's options, in
`launch` as in `run`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.params.files import read_section, resolve_file
from idiotypic_robot.params.group import Group
from idiotypic_robot.params.spec import ParameterError, check_value

ROS_PARAMS = "ros__parameters"


@dataclass
class Overlay:
    """What params files change in a headless run."""

    documents: dict[str, Any] = field(default_factory=dict)  # "params/X.yaml" -> document
    idiotope_file: str | None = None  # arbiter_node's idiotope_file, resolved (None: default)


def node_values(files: Sequence[str | Path], node: str) -> dict[str, Any]:
    """The parameters the files give `node` (later files win), each checked against the
    node's spec: InputError naming file, node, parameter and value."""
    entries = {e.name: (g, e) for g in table.NODE_GROUPS[node] for e in g.entries}
    values: dict[str, Any] = {}
    for path in files:
        for name, value in read_section(path, node).items():
            if name in table.ROS_BUILTIN_PARAMS or name.startswith(table.ROS_BUILTIN_PREFIXES):
                continue
            if name not in entries:
                raise InputError(f"{path}: {node}: unknown parameter '{name}'")
            _group, entry = entries[name]
            try:
                checked = _checked(entry, value)
            except ParameterError as exc:
                raise InputError(f"{path}: {node}: {exc}") from None
            if entry.nested and isinstance(values.get(name), Mapping):
                checked = {**values[name], **checked}
            values[name] = checked
    return values


def _checked(entry: Any, value: Any) -> Any:
    if not entry.nested:
        return check_value(entry, value)
    if not isinstance(value, Mapping):
        raise ParameterError(f"parameter '{entry.name}' must be a mapping of names, got "
                             f"{value!r}")
    return {str(k): check_value(entry, v) for k, v in value.items()}


def run_overlay(files: Sequence[str | Path]) -> Overlay:
    """The config documents and files of a headless run given the graph's params files."""
    overlay = Overlay()
    if not files:
        return overlay
    views = {node: node_values(files, node) for node in table.GRAPH_NODES}
    sim_file = views[table.SIM_NODE].get("sim_params_file")
    for group in table.GROUPS:
        given = _group_values(group, [n for n in table.GRAPH_NODES if n in group.nodes], views)
        base = resolve_file(sim_file) if group is table.SIM and sim_file else None
        if not given and base is None:
            continue
        values = group.load(base)  # the project's file, or sim_node's sim_params_file
        for name, value in given.items():
            values[name] = {**values[name], **value} if isinstance(value, dict) else value
        document = overlay.documents.setdefault(f"params/{group.file}", {})
        document.setdefault(group.section, {}).setdefault(ROS_PARAMS, {}).update(values)
    idiotope = views[table.ARBITER_NODE].get("idiotope_file")
    if idiotope:
        overlay.idiotope_file = str(resolve_file(idiotope))
    return overlay


def _group_values(group: Group, nodes: list[str], views: Mapping[str, dict[str, Any]]
                  ) -> dict[str, Any]:
    """The group's values the files set, as the first of its graph nodes sees them: for the
    loop timing every node reads, sim_node's (the clock that runs the loop and its timeout)."""
    if not nodes:
        return {}
    return {k: v for k, v in views[nodes[0]].items() if k in group.names}
