"""`--foxglove [PORT]` of `idiotypic launch` and `idiotypic bag play` (the Foxglove viewer).

launch: one more process, foxglove_node, subscribed to every graph topic; the port is checked
before any node starts, so a port in use is one error line and exit status 2.
"""

from __future__ import annotations

import argparse

from idiotypic_robot.cli.argtypes import port_number
from idiotypic_robot.cli.child_commands import node_command
from idiotypic_robot.cli.supervisor import ProcessSpec

BRIDGE = "foxglove_node"


def default_port() -> int:
    from idiotypic_robot.bag.foxglove_server import foxglove_params

    return int(foxglove_params()["port"])


def add_argument(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument(
        "--foxglove", nargs="?", type=port_number, const=-1, default=None, metavar="PORT",
        help=f"{what} on a Foxglove WebSocket server at ws://127.0.0.1:PORT (default port "
        "from config/params/foxglove.yaml when given without a value; 0 = any free port)")


def requested_port(args: argparse.Namespace) -> int | None:
    """The --foxglove port (the configured default for a bare --foxglove), None if absent."""
    port = getattr(args, "foxglove", None)
    if port is None:
        return None
    return default_port() if port == -1 else port


def launch_specs(args: argparse.Namespace) -> list[ProcessSpec]:
    """foxglove_node for `idiotypic launch --foxglove`; InputError if the port is taken."""
    from idiotypic_robot.bag.foxglove_server import check_port, foxglove_params

    port = requested_port(args)
    if port is None:
        return []
    check_port(str(foxglove_params()["host"]), port)
    from idiotypic_robot.cli.launch_nodes import PROGRESS_TOPIC, RECORDER_DRAIN, paced_readers

    # Stopped before the graph's writers, as the recorder is (cli/launch.py stop_drains), with
    # the recorder's drain time: what a fast lockstep run queued still reaches the clients.
    ros = ["-p", "use_sim_time:=true", "-p", f"port:={port}", "-p",
           f"drain_time:={RECORDER_DRAIN!r}"]
    if BRIDGE in paced_readers(args):  # a lockstep sim paces itself on the bridge
        ros += ["-p", f"progress_topic:={PROGRESS_TOPIC.format(node=BRIDGE)}"]
    return [ProcessSpec(BRIDGE, node_command(BRIDGE, ros_args=ros))]
