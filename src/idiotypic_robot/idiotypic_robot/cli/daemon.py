"""`idiotypic daemon status|start|stop`: the graph daemon of this environment's ROS domain
and discovery range, as `ros2 daemon` (nodes/graph_daemon.py; cli/daemon_client.py).

Exit status: 0, or 1 for `status` when no daemon is running.
"""

from __future__ import annotations

import argparse
import os
from typing import Any

from idiotypic_robot.cli import daemon_client


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "daemon", help="the graph daemon the topic tools ask (one per ROS domain)",
        description="The graph daemon keeps the ROS graph between `idiotypic topic` calls, "
        "as the ros2 daemon does: one per ROS_DOMAIN_ID and discovery range, started by the "
        "first topic call, gone after daemon_idle_timeout s unused (config/params/graph.yaml, "
        "section idiotypic_topic). `idiotypic topic ... --no-daemon` discovers afresh.")
    sub = parser.add_subparsers(dest="daemon_command", required=True, metavar="SUBCOMMAND")
    for name, text in (("status", "is the daemon of this domain running (exit 1 if not)"),
                       ("start", "start it if it is not running"),
                       ("stop", "stop it")):
        sub.add_parser(name, help=text).set_defaults(func=run)


def _where() -> str:
    env = daemon_client.environment()
    return (f"ROS_DOMAIN_ID {env.get('ROS_DOMAIN_ID', '') or '0'}, "
            f"{env.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '') or 'SYSTEM_DEFAULT'}")


def describe(reply: dict[str, Any]) -> str:
    trusted = "its graph trusted" if reply.get("trusted") else "still discovering"
    return (f"The daemon is running ({_where()}; pid {reply['pid']}, up {reply['up']:.1f} s, "
            f"{trusted}, idle {reply['idle_for']:.1f} s of {reply['idle_timeout']:g})")


def run(args: argparse.Namespace) -> int:
    if args.daemon_command == "status":
        reply = daemon_client.status()
        print(describe(reply) if reply else f"The daemon is not running ({_where()})")
        return 0 if reply else 1
    if args.daemon_command == "stop":
        pid = daemon_client.stop()
        print(f"The daemon has been stopped (pid {pid})" if pid
              else f"The daemon is not running ({_where()})")
        return 0
    reply = daemon_client.status()
    if reply is None:
        daemon_client.start(daemon_client.environment(os.environ))
        reply = daemon_client.wait_until_up()
        if reply is None:
            print(f"The daemon did not start ({_where()}); see "
                  f"{daemon_client.socket_path(daemon_client.environment()).with_suffix('.log')}")
            return 1
        print(f"The daemon has been started ({_where()}; pid {reply['pid']})")
        return 0
    print(describe(reply))
    return 0
