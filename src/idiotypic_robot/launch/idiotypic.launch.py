"""The node graph of `idiotypic launch` for `ros2 launch` on a full ROS 2 install.

    ros2 launch idiotypic_robot idiotypic.launch.py world:=maze paratope:=P1 system:=S3

Starts sim_node, antigen_node and arbiter_node (and recorder_node with `record:=PATH`,
foxglove_node with `foxglove:=PORT`). The arguments are `idiotypic launch`'s options, named by
their option (`--real-time-factor` is `real_time_factor:=`); an argument left empty leaves
the node's value of config/params/ (or of `params:=FILE`). What `idiotypic launch` adds on top
(the end-of-run summary, --json, --domain-id, the foreign-graph guard) is the CLI's alone:
`ros2 launch` keeps the nodes running until Ctrl-C.

Every value is checked against the parameter table of the package (params/table.py) before
any node starts.
"""

from __future__ import annotations

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "idiotypic_robot"

# Launch argument -> its help; every one is an option of `idiotypic launch` (none: required).
ARGUMENTS = {
    "world": (None, "world: a name (maze, mirror: worlds/NAME.yaml) or a YAML file"),
    "paratope": (None, "starting paratope: a name (P1: config/paratope/P1.csv) or a CSV file"),
    "system": ("", "S1, S2 or S3 ('' = config/params/network.yaml)"),
    "seed": ("", "simulator noise seed, also the arbiter's ('' = config/params/graph.yaml)"),
    "weak": ("false", "true = weak learning scheme"),
    "idiotope": ("", "fixed or variable ('' = config/params/network.yaml)"),
    "k1": ("", "suppression weight (eq. 6)"),
    "b": ("", "concentration rate constant (eq. 8)"),
    "k2": ("", "death rate (eq. 8)"),
    "timeout": ("", "simulated s before the run ends unfinished"),
    "params": ("", "ROS 2 params file handed to every graph node"),
    "save_paratope": ("", "write the final paratope here ('' = no)"),
    "lockstep": ("", "true = the sim waits for the arbiter at every decision point"),
    "sensor_rate": ("", "tick or (with lockstep) decision"),
    "real_time_factor": ("", "simulated s per wall s; 0 = as fast as possible"),
    "record": ("", "record every topic to this MCAP file with recorder_node ('' = no)"),
    "foxglove": ("", "serve the run to Foxglove on this port ('' = no)"),
}

# Executable -> {parameter: the launch argument that sets it}; a node is started when it has
# no gate argument or its gate argument is set.
NODES = {
    "sim_node": {"world": "world", "seed": "seed", "lockstep": "lockstep",
                 "sensor_rate": "sensor_rate", "real_time_factor": "real_time_factor",
                 "timeout": "timeout"},
    "antigen_node": {},
    "arbiter_node": {"paratope_file": "paratope", "system": "system", "seed": "seed",
                     "learning": "weak", "idiotope": "idiotope", "k1": "k1", "b": "b",
                     "k2": "k2", "save_paratope_to": "save_paratope"},
    "recorder_node": {"output": "record"},
    "foxglove_node": {"port": "foxglove"},
}
GATES = {"recorder_node": "record", "foxglove_node": "foxglove"}
TAKES_PARAMS_FILE = ("sim_node", "antigen_node", "arbiter_node")


def _value(executable: str, parameter: str, text: str) -> object:
    """The argument's text as the parameter's value, checked against params/table.py."""
    from idiotypic_robot.params import table
    from idiotypic_robot.params.files import named_data_file, parse_yaml
    from idiotypic_robot.params.spec import check_value
    from idiotypic_robot.paths import PARATOPE_SUFFIX, WORLD_SUFFIX, config_path, world_path

    if parameter == "world":
        return str(named_data_file(text, world_path(), WORLD_SUFFIX, "world").resolve())
    if parameter == "paratope_file":
        folder = config_path("paratope")
        return str(named_data_file(text, folder, PARATOPE_SUFFIX, "paratope").resolve())
    value = parse_yaml(text, f"{parameter}:={text}")
    if parameter == "learning":
        return "weak" if value is True else "strong"
    spec = {s.name: s for s in table.node_specs(executable)}[parameter]
    return check_value(spec, value)


def _checked(executable: str, parameter: str, argument: str, text: str) -> object:
    """_value, its error as the launch argument's."""
    from idiotypic_robot.errors import InputError
    from idiotypic_robot.params.spec import ParameterError

    try:
        return _value(executable, parameter, text)
    except (InputError, ParameterError) as exc:
        raise RuntimeError(f"{argument}:={text}: {exc}") from None


def _nodes(context: object, *_args: object, **_kwargs: object) -> list[Node]:
    from idiotypic_robot.params import sim_time, table

    given = {name: LaunchConfiguration(name).perform(context).strip() for name in ARGUMENTS}
    files = [given["params"]] if given["params"] else []
    lockstep = _checked("sim_node", "lockstep", "lockstep", given["lockstep"]) \
        if given["lockstep"] else table.default("lockstep", table.SIM_NODE)
    actions = []
    for executable, parameters in NODES.items():
        if executable in GATES and not given[GATES[executable]]:
            continue
        # use_sim_time but for params.sim_time's clockless nodes (a clockless arbiter: no stale
        # stop either)
        values = sim_time.clock_parameters(executable, bool(lockstep))
        for parameter, argument in parameters.items():
            if not given[argument] or (argument == "weak" and given[argument] == "false"):
                continue
            values[parameter] = _checked(executable, parameter, argument, given[argument])
        actions.append(Node(package=PACKAGE, executable=executable, name=executable,
                            output="screen",
                            parameters=[*(files if executable in TAKES_PARAMS_FILE else []),
                                        values]))
    return actions


def generate_launch_description() -> LaunchDescription:
    declared = [DeclareLaunchArgument(name, description=text)
                if default is None else
                DeclareLaunchArgument(name, default_value=default, description=text)
                for name, (default, text) in ARGUMENTS.items()]
    return LaunchDescription([*declared, OpaqueFunction(function=_nodes)])
