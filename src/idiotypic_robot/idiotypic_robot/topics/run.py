"""The run as its topics tell it: /arbiter/state, /odom and /run/status in, the summary out.

`idiotypic launch` feeds it the live messages (nodes.graph_monitor) and `idiotypic bag report`
the decoded messages of a recording (bag.report), so both print the summary `idiotypic run`
prints for the same run (`headless.metrics.run_summary`). No ROS import.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from idiotypic_robot.core.idiotope import VARIABLE
from idiotypic_robot.core.tables import N_ANTIBODIES, N_ANTIGENS
from idiotypic_robot.errors import InputError
from idiotypic_robot.headless.metrics import TRAJECTORY_DECIMALS, run_summary
from idiotypic_robot.params import table
from idiotypic_robot.topics.clock import NS, PHASE_ARBITRATE, TickClock, to_ns
from idiotypic_robot.topics.quaternion import yaw_of


def final_idiotope(state: Any) -> np.ndarray | None:
    """The idiotope an ArbiterState carries if it is a variable one (16 x 8), else None.

    States recorded before idiotypic_interfaces 0.2.0 have no idiotope fields: None.
    """
    if getattr(state, "idiotope_mode", None) != VARIABLE:
        return None
    return np.asarray(state.idiotope, dtype=float).reshape(N_ANTIBODIES, N_ANTIGENS)


class RunTopics:
    """The run as its topics tell it: /arbiter/state, /odom and /run/status messages in,
    the `idiotypic run` summary out. No ROS needed (bag reports feed it decoded messages)."""

    def __init__(self, clock: TickClock | None = None, every: int | None = None) -> None:
        self.every = int(table.default("arbitration_every")) if every is None else every
        self.clock = clock or TickClock.from_config()
        self.arbitrations: dict[int, Any] = {}
        self.learned: dict[int, float] = {}
        self.learning: set[int] = set()  # periods whose learning state came (reward or NaN)
        self.last_state: Any = None
        self.poses: dict[int, tuple[float, float, float]] = {}
        self.status: Any = None

    def on_state(self, msg: Any) -> None:
        if msg.phase == PHASE_ARBITRATE:
            self.arbitrations[msg.period] = msg
        else:
            self.learning.add(msg.period)
            if not math.isnan(msg.reward):
                self.learned[msg.period] = msg.reward
        self.last_state = msg

    def on_odom(self, msg: Any) -> None:
        tick = self.clock.tick_of(to_ns(msg.header.stamp))
        p = msg.pose.pose
        self.poses[tick] = (p.position.x, p.position.y, yaw_of(p.orientation))

    def on_status(self, msg: Any) -> None:
        self.status = msg

    def clock_rate(self) -> float:
        return NS / self.clock.dt_ns

    def selections(self) -> list[dict[str, Any]]:
        out = []
        for period in sorted(self.arbitrations):
            msg = self.arbitrations[period]
            out.append({
                "period": int(period),
                "t": round(self.clock.sim_seconds(to_ns(msg.header.stamp)), 6),
                "dominant": int(msg.dominant),
                "presenting": [i for i, f in enumerate(msg.presenting) if f],
                "stage1_winner": int(msg.stage1_winner),
                "winner": int(msg.winner),
                "reward": self.learned.get(period),
            })
        return out

    def trajectory(self) -> list[list[float]]:
        """[t, x, y, yaw, winner] after each step, the first five columns of the headless run's
        rows (the topics carry no refused flag: headless.metrics TRAJECTORY_COLUMNS)."""
        out = []
        dt = 1.0 / self.clock_rate()
        for k in sorted(self.poses):
            if k < 1:
                continue
            state = self.arbitrations.get((k - 1) // self.every)
            winner = int(state.winner) if state is not None else -1
            x, y, yaw = self.poses[k]
            out.append([round(v, TRAJECTORY_DECIMALS) for v in (k * dt, x, y, yaw)] + [winner])
        return out

    def summary(self, world: str, seed: int) -> dict[str, Any]:
        status, last = self.status, self.last_state
        if status is None or last is None:
            raise InputError("the run has no run status or arbiter state")
        return run_summary(
            self.selections(),
            t=round(float(status.time), 6),
            finished=bool(status.finished),
            world=world,
            system=last.system,
            seed=int(seed),
            weak=bool(last.weak),
            k1=last.k1,
            b=last.b,
            k2=last.k2,
            doorways_passed=int(status.doorways_passed),
            trajectory=self.trajectory(),
            final_paratope=np.asarray(last.paratope, dtype=float).reshape(N_ANTIBODIES, N_ANTIGENS),
            final_concentrations=np.asarray(last.concentrations, dtype=float),
            final_idiotope=final_idiotope(last),
            final_pose=self.poses[max(self.poses)] if self.poses else None,
        )
