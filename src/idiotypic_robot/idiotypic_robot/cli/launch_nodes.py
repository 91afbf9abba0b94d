"""What `idiotypic launch` gives each process: the node graph's command lines and `-p`
values, the recorder's (`--record`), and the run metadata a recording carries.

Everything here is computed from the parsed options before any process starts (the launcher
checks the values with each node's own specs first, cli/launch_guard.py).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from idiotypic_robot.cli.child_commands import node_command
from idiotypic_robot.cli.supervisor import ProcessSpec
from idiotypic_robot.topics.names import N_REAR_SONARS, SONAR_TOPIC

GRAPH_NODES = ("sim_node", "antigen_node", "arbiter_node")
READY_TOPIC = "/launch/ready"  # the monitor's "connected" signal the sim waits for at tick 0
RECORDER_READY_TOPIC = "/launch/recorder_ready"  # monitor ready and every topic recorded
RECORDER = "recorder_node"
AUTO_BAG = "\0auto"  # --record without a value: bags/<world>-<system>-<time>.mcap
RECORDER_DRAIN = 10.0  # wall s the recorder may spend taking queued messages at the end
# A lockstep sim paces itself on the recorder's and the bridge's progress (hidden topics).
PROGRESS_TOPIC = "/launch/_progress/{node}"
GATE_TOPIC = "/launch/_ready/{node}"  # a node's writers have matched their readers (hidden)


def start_gates(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    """No fixed settle before tick 0: a reader misses only what a writer sent before it had
    matched that reader, so each node's writers must have matched every reader the launch
    starts (the sim's, the launcher's monitor, the recorder and the bridge if there): the sim
    checks its own (start_subscribers), antigen_node and arbiter_node say so on a hidden
    latched topic (their ready_output) the sim waits for, with the monitor's (ready_topic); the
    recorder then needs no settle of its own either. Each node's start_subscribers of the
    --params files are kept. The counts are the launch's readers of each topic as `topic info
    -v` lists them in a recording run (a node on sim time, one not in params.sim_time
    clockless_nodes, reads /clock too, so a recorder or a bridge reads it twice);
    test_start_gates.py has them."""
    from idiotypic_robot.cli.foxglove_options import requested_port
    from idiotypic_robot.params.sim_time import clockless_nodes
    from idiotypic_robot.params.table import ANTIGEN_NODE, ARBITER_NODE, SIM_NODE

    taps = bool(getattr(args, "record_path", None)) + (requested_port(args) is not None)
    lockstep = bool(args.lockstep)  # node_overrides gives the sim -p lockstep from the flag
    clockless = clockless_nodes(lockstep)
    on_sim_time = sum(n not in clockless for n in (ANTIGEN_NODE, ARBITER_NODE))
    sensors = ["/scan", "/blobs", "/stall", *(SONAR_TOPIC.format(i) for i in range(N_REAR_SONARS))]
    sim = [f"/odom:{2 + taps}", f"/run/status:{2 + taps}",  # the monitor, antigen | arbiter
           f"/clock:{on_sim_time + 2 * taps}",  # a tap's node is on sim time, with its reader
           *(f"{t}:{1 + taps}" for t in sensors)]  # the antigen node
    wanted = {SIM_NODE: ",".join(sim),
              ANTIGEN_NODE: f"/antigens:{1 + lockstep + taps}",  # the arbiter, the sim
              ARBITER_NODE: f"/arbiter/state:{2 + taps},/cmd_vel:{1 + taps}"}  # sim, monitor
    gates: dict[str, dict[str, Any]] = {}
    for node, ours in wanted.items():
        given = str(used_value(args, "start_subscribers", node, None)).strip()
        gates[node] = {"start_subscribers": ",".join(filter(None, [given, ours]))}
        if node != SIM_NODE:
            gates[node]["ready_output"] = GATE_TOPIC.format(node=node)
    return gates


def paced_readers(args: argparse.Namespace) -> list[str]:
    """The readers of this launch that must see every message: in lockstep, the recorder
    (--record) and the Foxglove bridge (--foxglove)."""
    from idiotypic_robot.cli.foxglove_options import BRIDGE, requested_port

    if not args.lockstep:  # the sim's lockstep is the flag's (node_overrides passes it)
        return []
    return ([RECORDER] if getattr(args, "record_path", None) else []) + (
        [BRIDGE] if requested_port(args) is not None else [])


def _resolved(path: str, what: str) -> str:
    from idiotypic_robot.errors import InputError

    p = Path(path).expanduser()
    if not p.is_file():
        raise InputError(f"{what} {path}: no such file")
    return str(p.resolve())

def _ros_value(value: Any) -> str:
    """A -p value that ROS parses back to exactly `value` (YAML scalar or flow list)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_ros_value(v) for v in value) + "]"
    return _yaml_string(str(value))

def ros_arguments(files: Sequence[str], overrides: Mapping[str, Any]) -> list[str]:
    """`--ros-args` of a node: the params files, then one -p per override."""
    out: list[str] = []
    for f in files:
        out += ["--params-file", f]
    for name, value in overrides.items():
        out += ["-p", f"{name}:={_ros_value(value)}"]
    return out

def node_overrides(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    """The -p values `idiotypic launch` gives each graph node (checked by preflight first)."""
    from idiotypic_robot.params.sim_time import clock_parameters
    from idiotypic_robot.params.table import ANTIGEN_NODE, ARBITER_NODE

    # Recording: the recorder passes the monitor's "ready" on once it records every topic.
    ready = RECORDER_READY_TOPIC if getattr(args, "record_path", None) else READY_TOPIC
    sim: dict[str, Any] = {"world": _resolved(args.world, "--world"), "seed": int(args.seed),
                           "lockstep": bool(args.lockstep), "ready_topic": ready,
                           "arbiter_id": args.arbiter_id}
    gates = start_gates(args)
    sim.update(gates["sim_node"], start_settle=0.0, ready_topic=",".join(
        [ready, gates["antigen_node"]["ready_output"], gates["arbiter_node"]["ready_output"]]))
    paced = paced_readers(args)
    if paced:
        sim["pace_topics"] = ",".join(PROGRESS_TOPIC.format(node=n) for n in paced)
    if args.timeout is not None:
        sim["timeout"] = float(args.timeout)
    if args.real_time_factor is not None:
        sim["real_time_factor"] = float(args.real_time_factor)
    if getattr(args, "sensor_rate", None):
        sim["sensor_rate"] = args.sensor_rate
    lockstep = bool(args.lockstep)
    arbiter: dict[str, Any] = {**clock_parameters(ARBITER_NODE, lockstep),
                               "paratope_file": _resolved(args.paratope, "--paratope"),
                               "arbiter_id": args.arbiter_id, "seed": int(args.seed)}
    if args.system:
        arbiter["system"] = args.system
    if args.idiotope:
        arbiter["idiotope"] = args.idiotope
    if args.weak:
        arbiter["learning"] = "weak"
    for key in ("k1", "b", "k2"):
        value = getattr(args, key)
        if value is not None:
            arbiter[key] = float(value)
    antigen = {**clock_parameters(ANTIGEN_NODE, lockstep), **gates["antigen_node"]}
    return {"sim_node": sim, "antigen_node": antigen,
            "arbiter_node": {**arbiter, **gates["arbiter_node"]}}

def params_files(args: argparse.Namespace) -> list[str]:
    return [_resolved(f, "--params") for f in args.params]

def graph_process_specs(args: argparse.Namespace) -> list[ProcessSpec]:
    """The three node processes with the arguments of `idiotypic launch`."""
    files = params_files(args)
    return [ProcessSpec(name, node_command(name, ros_args=ros_arguments(files, values)))
            for name, values in node_overrides(args).items()]

def used_value(args: argparse.Namespace, name: str, node: str, given: Any) -> Any:
    """The value of parameter `name` that `node` runs with in this launch: the option's
    (`given`, unless None), else the last --params file that sets it, else the project's."""
    from idiotypic_robot.errors import InputError
    from idiotypic_robot.params import table
    from idiotypic_robot.params.files import read_section
    from idiotypic_robot.params.spec import ParameterError, check_value

    value, source = given, f"--{name.replace('_', '-')}"
    if value is None:
        value, source = table.default(name, node), "the project's params"
        for path in args.params:  # later files override earlier ones
            section = read_section(path, node)
            if name in section:
                value, source = section[name], f"--params {path}: {node}"
    try:
        return check_value(table.entry(name, node), value)
    except ParameterError as exc:
        raise InputError(f"{source}: {exc}") from None

def sensor_rate(args: argparse.Namespace) -> str:
    """sim_node's sensor_rate in this launch (what a recording's metadata says)."""
    from idiotypic_robot.params.table import SIM_NODE

    return str(used_value(args, "sensor_rate", SIM_NODE, getattr(args, "sensor_rate", None)))

def run_metadata(args: argparse.Namespace) -> dict[str, str]:
    """What a recording says about its run: the value used for every option, defaults and
    --params files resolved (strings, as MCAP metadata holds them)."""
    from idiotypic_robot.params.table import ARBITER_NODE, SIM_NODE
    from idiotypic_robot.sim import load_world

    def arbiter(name: str, given: Any) -> Any:
        return used_value(args, name, ARBITER_NODE, given)

    def sim(name: str, given: Any) -> Any:
        return used_value(args, name, SIM_NODE, given)

    return {
        "world": load_world(args.world).name, "world_file": _resolved(args.world, "--world"),
        "seed": str(args.seed), "system": arbiter("system", args.system),
        "weak": str(arbiter("learning", "weak" if args.weak else None) == "weak"),
        "idiotope": arbiter("idiotope", args.idiotope),
        "paratope_file": _resolved(args.paratope, "--paratope"),
        "lockstep": str(bool(args.lockstep)), "sensor_rate": sensor_rate(args),
        "timeout": repr(float(sim("timeout", args.timeout))),
        "real_time_factor": repr(float(sim("real_time_factor", args.real_time_factor))),
        "ros_domain_id": os.environ.get("ROS_DOMAIN_ID", "0") or "0",
        **{key: repr(float(arbiter(key, getattr(args, key)))) for key in ("k1", "b", "k2")},
    }

def prepare_record(args: argparse.Namespace) -> None:
    """Resolve `--record` to `args.record_path` and check it can be written (exit 2 if not)."""
    args.record_path = None
    if not getattr(args, "record", None):
        return
    from datetime import datetime

    from idiotypic_robot.bag.writer import check_output
    from idiotypic_robot.core.config import network_params
    from idiotypic_robot.sim import load_world

    path = args.record
    if path == AUTO_BAG:
        system = network_params(system=args.system, k1=args.k1, b=args.b, k2=args.k2,
                                weak=args.weak).system
        world = load_world(args.world).name
        path = f"bags/{world}-{system}-{datetime.now():%Y%m%d-%H%M%S}.mcap"
    args.record_path = str(check_output(path).resolve())

def _yaml_string(text: str) -> str:
    """A -p value that ROS parses as this exact string (single-quoted YAML scalar)."""
    return "'" + text.replace("'", "''") + "'"

def recorder_overrides(args: argparse.Namespace) -> dict[str, Any] | None:
    """recorder_node's -p values for `--record` (None without it)."""
    import json

    from idiotypic_robot.nodes.common import TOPICS

    if not getattr(args, "record_path", None):
        return None
    meta = run_metadata(args)
    return {"use_sim_time": True, "output": args.record_path, "wait_topics": sorted(TOPICS),
            "ready_input": READY_TOPIC, "ready_output": RECORDER_READY_TOPIC,
            "exclude": ["/parameter_events", READY_TOPIC, RECORDER_READY_TOPIC],
            "drain_time": RECORDER_DRAIN, "run_metadata": json.dumps(meta),
            "ready_settle": 0.0,  # the writers' own gates cover it (start_gates)
            "progress_topic": PROGRESS_TOPIC.format(node=RECORDER)
            if RECORDER in paced_readers(args) else "",
            # log time = simulated time of publication: a replay by log time moves as the run did
            "log_time": "publication"}

def recorder_specs(args: argparse.Namespace) -> list[ProcessSpec]:
    """recorder_node for `--record`: every topic, sim time, part of the sim's start gate."""
    values = recorder_overrides(args)
    if values is None:
        return []
    # The recorder gets no --params files: those are the graph nodes' parameters.
    return [ProcessSpec(RECORDER, node_command("recorder_node",
                                               ros_args=ros_arguments([], values)))]
