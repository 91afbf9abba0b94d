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
