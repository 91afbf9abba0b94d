"""arbiter_node: /antigens -> the idiotypic network's choice, /cmd_vel and /arbiter/state.

At an ARBITRATE tick it runs core Arbiter.arbitrate on the summary the message carries and
publishes /arbiter/state (phase ARBITRATE, with the command, so a lockstep simulator drives
with exactly it: first, as that simulator waits for it), then /cmd_vel. At a LEARN tick it
scores the action (Arbiter.learn) and publishes /arbiter/state (phase LEARN, the reward).
Every /antigens message republishes the current command, feeding the simulator's /cmd_vel
watchdog at the control rate; a timer on the node clock (sim time with use_sim_time) stops the
robot when /antigens goes quiet for `stale_periods` arbitration periods (0: never; a lockstep
launch, whose sim watches /antigens itself, starts the node so and without use_sim_time: it
reads no clock then).
"""

from __future__ import annotations

import math
import os
import secrets
from pathlib import Path
from typing import Any

from idiotypic_robot.core.arbiter import Arbiter
from idiotypic_robot.core.idiotope import IdiotopeRates, initial_idiotope
from idiotypic_robot.core.learning import RewardParams
from idiotypic_robot.core.network import NetworkParams
from idiotypic_robot.core.tables import read_antibodies, read_paratope, write_matrix
from idiotypic_robot.errors import InputError
from idiotypic_robot.nodes import graph
from idiotypic_robot.nodes.common import (
    ManagedNode,
    ParamSpec,
    exit_process,
    qos_for,
    run_node,
)
from idiotypic_robot.nodes.conversions import fill_arbiter_state, summary_from_antigens
from idiotypic_robot.params import table
from idiotypic_robot.params.checks import check_timing

NODE = table.ARBITER_NODE
SUB_DEPTH = 100


def param_specs() -> list[ParamSpec]:
    """Network, reward scales, loop timing and the node's own (params.table, config/params)."""
    return table.node_specs(NODE)



class ArbiterNode(ManagedNode):
    def __init__(self) -> None:
        from geometry_msgs.msg import Twist

        from idiotypic_interfaces.msg import Antigens, ArbiterState, RunStatus

        super().__init__(NODE, param_specs())
        p = self.params
        check_timing(p)
        params = NetworkParams(system=p["system"], k1=p["k1"], b=p["b"], k2=p["k2"],
                               weak=p["learning"] == "weak", idiotope=p["idiotope"],
                               zero_match=p["zero_match"])
        rewards = RewardParams(**{name: p[name] for name in table.LEARNING.names})
        rates = IdiotopeRates(**{name: p[name] for name in table.IDIOTOPE.names})
        paratope = read_paratope(graph.resolve_file(p["paratope_file"]))
        idiotope_file = p["idiotope_file"]  # '' = Table IV (fixed) or a random start (variable)
        idiotope = initial_idiotope(params.idiotope, graph.resolve_file(idiotope_file)
                                    if idiotope_file else None, p["seed"])
        # The run seed (idiotypic launch passes sim_node's): the zero-match draws as headless.
        self.arbiter = Arbiter(paratope, idiotope, params, rewards, read_antibodies(), rates,
                               seed=p["seed"])
        self.period_s = p["arbitration_every"] / p["control_rate"]
        self.stale_ns = int(p["stale_periods"] * self.period_s * graph.NS)
        self.save_to = p["save_paratope_to"]
        self.saved = False
        self.last_reward = math.nan
        self.last_antigens_ns: int | None = None  # stamp of the last /antigens
        self.stopped = False

        self.twist = Twist()
        self.zero = Twist()
        self.state = ArbiterState()
        self.state.system = params.system
        self.state.weak = params.weak
        self.state.k1, self.state.b, self.state.k2 = params.k1, params.b, params.k2
        self.state.idiotope_mode = params.idiotope
        self.state.arbiter_id = p["arbiter_id"] or (
            f"{self.get_fully_qualified_name()}/{os.getpid()}-{secrets.token_hex(4)}")
        self.pub_cmd = self.create_publisher(Twist, "/cmd_vel", qos_for("/cmd_vel"))
        self.pub_state = self.create_publisher(ArbiterState, "/arbiter/state",
                                               qos_for("/arbiter/state"))
        self.create_subscription(Antigens, "/antigens", self._on_antigens, SUB_DEPTH)
        self.create_subscription(RunStatus, "/run/status", self._on_status,
                                 qos_for("/run/status"))
        if p["stale_periods"] != table.STALE_OFF:
            self.create_timer(self.period_s / 2.0, self._check_stale)
        self.announce_when_matched({"/cmd_vel": self.pub_cmd, "/arbiter/state": self.pub_state},
                                   p["start_subscribers"], p["ready_output"])
        self.get_logger().info(
            f"{params.system}, {p['learning']} learning, k1 {params.k1}, b {params.b}, "
            f"k2 {params.k2}, {params.idiotope} idiotope, zero match {params.zero_match}, "
            f"paratope {p['paratope_file']}")

    def _on_antigens(self, msg: Any) -> None:
        # The stamp (sim time of the tick), not the arrival time: the node clock may still be
        # catching up with /clock when the first message arrives.
        self.last_antigens_ns = graph.to_ns(msg.header.stamp)
        self.stopped = False
        if msg.phase == graph.PHASE_ARBITRATE:
            summary, flags, dominant = summary_from_antigens(msg)
            decision = self.arbiter.arbitrate(summary, flags, dominant)
            self.twist.linear.x, self.twist.angular.z = decision.linear, decision.angular
            self._publish_state(msg, decision.selection, graph.PHASE_ARBITRATE,
                                self.last_reward)
            self.pub_cmd.publish(self.twist)
            self.last_reward = math.nan
            return
        if msg.phase == graph.PHASE_LEARN:
            pending = self.arbiter.pending
            reward = math.nan
            if pending is not None:
                summary, _, _ = summary_from_antigens(msg)
                value = self.arbiter.learn(summary)
                reward = math.nan if value is None else float(value)
            self.last_reward = reward
            self.pub_cmd.publish(self.twist)
            self._publish_state(msg, pending, graph.PHASE_LEARN, reward)
            return
        self.pub_cmd.publish(self.twist)

    def _publish_state(self, msg: Any, selection: Any, phase: int, reward: float) -> None:
        s = self.state
        s.header.stamp = msg.header.stamp
        s.period, s.phase = msg.period, phase
        s.presenting = list(msg.presenting)
        fill_arbiter_state(s, selection, self.arbiter.concentrations, self.arbiter.paratope,
                           reward, self.arbiter.idiotope)
        s.linear, s.angular = self.twist.linear.x, self.twist.angular.z
        self.pub_state.publish(s)

    def _check_stale(self) -> None:
        if self.last_antigens_ns is None or self.stopped:
            return
        if self.get_clock().now().nanoseconds - self.last_antigens_ns > self.stale_ns:
            self.get_logger().warning(
                f"no /antigens for {self.params['stale_periods']} periods: stopping the robot",
                throttle_duration_sec=5.0)
            self.twist.linear.x = self.twist.angular.z = 0.0
            self.pub_cmd.publish(self.zero)
            self.stopped = True

    def _on_status(self, msg: Any) -> None:
        if (msg.finished or msg.timed_out) and not self.saved:
            self._save()

    def _save(self) -> None:
        if not self.save_to:
            return
        try:
            write_matrix(Path(self.save_to), self.arbiter.paratope,
                         f"Final paratope of an arbiter_node run ({self.arbiter.params.system}).")
            self.saved = True
        except InputError as exc:
            self.get_logger().error(str(exc))

    def on_stop(self) -> None:
        self.pub_cmd.publish(self.zero)
        self._save()


def main(argv: list[str] | None = None) -> int:
    return run_node(ArbiterNode, argv, prog=NODE, executor_factory=graph.fast_executor,
                    preload=("geometry_msgs.msg.Twist", "idiotypic_interfaces.msg.ArbiterState",
                             "rosgraph_msgs.msg.Clock"))


if __name__ == "__main__":
    exit_process(main())
