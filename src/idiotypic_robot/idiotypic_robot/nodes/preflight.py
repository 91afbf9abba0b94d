"""A graph's node parameters checked before any process starts.

Each node checks its parameters when it starts (common.declare_parameters) and refuses a bad
one with one line and exit status 2, but by then the launcher has started the other nodes and
the recorder has created its file. `check_node_parameters` applies the very same specs (the
node's parameters of params.table, `table.node_specs`) and the same checks of the values'
meaning (loop timing, world and simulator parameters, paratope files) to what a node will be
given - params files (read as ROS applies them, params.files.read_section), then `-p`
overrides - so `idiotypic launch` refuses bad input up front, one line naming the node, the
parameter, the value and the file it came from.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.params.files import read_section
from idiotypic_robot.params.spec import ParameterError, check_value

BUILTIN = table.ROS_BUILTIN_PARAMS  # rclpy declares these itself
BUILTIN_PREFIXES = table.ROS_BUILTIN_PREFIXES


def _flatten(values: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested parameter mappings as ROS names them: {'colors': {'cyan': x}} -> colors.cyan."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def check_node_parameters(node: str, files: Sequence[str | Path],
                          overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Every parameter value `node` would start with; InputError (one line) if it would refuse
    one. `overrides` are the `-p` values (they win over the files)."""
    specs = {s.name: s for s in table.node_specs(node)}
    given: dict[str, tuple[Any, str]] = {}
    for path in files:
        for name, value in _flatten(read_section(path, node)).items():
            given[name] = (value, f" (in {path})")
    for name, value in overrides.items():
        given[name] = (value, "")
    values = {name: spec.default for name, spec in specs.items()}
    values["use_sim_time"] = False
    for name, (value, where) in sorted(given.items()):
        if name in BUILTIN or name.startswith(BUILTIN_PREFIXES):
            values[name] = value
            continue
        spec = specs.get(name)
        if spec is None:
            raise InputError(f"{node}: unknown parameter '{name}'{where}")
        try:
            values[name] = check_value(spec, value)
        except ParameterError as exc:
            raise InputError(f"{node}: {exc}{where}") from None
    try:
        _check_meaning(node, values, set(given))
    except InputError as exc:
        raise InputError(f"{node}: {exc}") from None
    return values


def _check_meaning(node: str, p: dict[str, Any], given: set[str]) -> None:
    """The checks each node makes on its values beyond their specs."""
    from idiotypic_robot.nodes import graph
    from idiotypic_robot.params.checks import check_timing

    if "learning_offset" in p:  # the graph nodes' loop timing (the recorder has none)
        check_timing(p)
    if node == "sim_node":
        _check_sim(p, given)
    elif node == "arbiter_node":
        from idiotypic_robot.core.network import NetworkParams
        from idiotypic_robot.core.tables import read_idiotope, read_paratope
        from idiotypic_robot.paths import config_path

        NetworkParams(system=p["system"], idiotope=p["idiotope"])  # variable needs S2/S3
        read_paratope(graph.resolve_file(p["paratope_file"]))
        read_idiotope(graph.resolve_file(p["idiotope_file"], config_path("idiotope.csv")))
    elif node == "recorder_node":
        from idiotypic_robot.nodes.recorder_node import (
            load_sim_params,
            parse_run_metadata,
            sensor_frames,
        )

        parse_run_metadata(p["run_metadata"])
        if p["tf_from_odom"]:
            sensor_frames(load_sim_params(p["sim_params_file"]), p["laser_frame"],
                          p["camera_frame"], p["sonar_frame_prefix"], p["laser_z"], p["sonar_z"])


def _check_sim(p: dict[str, Any], given: set[str]) -> None:
    from idiotypic_robot.nodes.sim_support import simulator_inputs
    from idiotypic_robot.sim import load_world

    if p.get("use_sim_time"):
        raise InputError("parameter 'use_sim_time' must be false for sim_node (the clock)")
    params, world = simulator_inputs(p, given)
    load_world(world, params)
