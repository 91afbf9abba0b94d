"""What sim_node, antigen_node, arbiter_node and `idiotypic launch` share.

- Parameters: every node declares its parameters of params.table (defaults from
  config/params/*.yaml; the `/**` sections of control.yaml and graph.yaml are shared by every
  node, so one params file can be handed to all).
- File parameters resolved from the cwd or the package's share directory; the fast executor.
- Imported here for the nodes: simulated time <-> stamps and the tick's phase
  (topics.clock), quaternion yaw (topics.quaternion) and the message conversions
  (nodes.conversions).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from idiotypic_robot.nodes.conversions import (  # noqa: F401 - the nodes' names for them
    blob_from_msg,
    blob_to_msg,
    fill_antigens,
    summary_from_antigens,
)
from idiotypic_robot.params.files import resolve_file  # noqa: F401 - the nodes' name for it
from idiotypic_robot.params.table import (  # noqa: F401 - the nodes' names for them
    SENSOR_AT_DECISIONS,
    SENSOR_EVERY_TICK,
    SENSOR_RATES,
)
from idiotypic_robot.topics.clock import (  # noqa: F401 - the nodes' names for them
    NS,
    PHASE_ARBITRATE,
    PHASE_CONTROL,
    PHASE_LEARN,
    TickClock,
    phase_of,
    set_stamp,
    to_ns,
)
from idiotypic_robot.topics.quaternion import set_yaw, yaw_of  # noqa: F401


def fast_executor(context: Any = None) -> Any:
    """rclpy's C++ EventsExecutor (far less per-callback overhead than the Python executors);
    IDIOTYPIC_EXECUTOR=single selects the SingleThreadedExecutor instead."""
    import io
    import os

    from rclpy.executors import SingleThreadedExecutor

    if os.environ.get("IDIOTYPIC_EXECUTOR", "events") == "single":
        return SingleThreadedExecutor(context=context)
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:  # older rclpy
        return SingleThreadedExecutor(context=context)
    try:
        return EventsExecutor(context=context)
    except io.UnsupportedOperation:  # it enables faulthandler, which needs a real stderr
        return SingleThreadedExecutor(context=context)


class LoopExecutor:
    """The fast executor driven by a node's own loop, from `spin_once` (the call run_node
    makes in its loop): a node with `advance(executor)` (the sim's ticks, the recorder's
    periodic jobs) gets the inner executor, whose own spin_once runs the callbacks that
    arrived (<= its timeout); other nodes are spun as by the inner executor alone. Periodic
    work done there needs no timer: rclpy's EventsExecutor does not run steady-clock timers
    while it waits."""

    def __init__(self, inner: Callable[[], Any] = fast_executor) -> None:
        self._inner = inner()
        self._looping: Any = None

    def add_node(self, node: Any) -> bool:
        if hasattr(node, "advance"):
            self._looping = node
        return bool(self._inner.add_node(node))

    def spin_once(self, timeout_sec: float | None = None) -> None:
        if self._looping is None:
            self._inner.spin_once(timeout_sec)
        else:
            self._looping.advance(self._inner)

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        return bool(self._inner.shutdown(timeout_sec))


class Periodic:
    """Jobs run every `period` wall s from a node's own loop (its `advance`, under
    LoopExecutor): `run_due()` calls those whose time has come and returns the wall s until
    the next one is due."""

    def __init__(self) -> None:
        self._jobs: dict[Callable[[], Any], list[float]] = {}  # job: [period, next due]

    def add(self, period: float, job: Callable[[], Any]) -> None:
        self._jobs[job] = [period, time.monotonic() + period]

    def cancel(self, job: Callable[[], Any]) -> None:
        self._jobs.pop(job, None)

    def run_due(self) -> float:
        now = time.monotonic()
        for job, timing in list(self._jobs.items()):
            if now >= timing[1] and job in self._jobs:
                timing[1] = now + timing[0]
                job()
        return min((t[1] for t in self._jobs.values()), default=now + 1.0) - time.monotonic()
