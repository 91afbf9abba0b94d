"""Which nodes run on the sim's /clock: what both launchers (cli/launch_nodes.py and
launch/idiotypic.launch.py) give each node about time, and the /clock reader count the
sim's start gate derives from it."""

from __future__ import annotations

from idiotypic_robot.params.table import ANTIGEN_NODE, ARBITER_NODE, SIM_NODE, STALE_OFF

# The nodes both launchers start without use_sim_time (every other one runs on the sim's
# /clock): the clock itself, and antigen_node, which keeps no time (its /antigens carry its
# sensors' stamp), so it is spared a /clock message every tick.
CLOCKLESS_NODES = (SIM_NODE, ANTIGEN_NODE)
# In lockstep the arbiter as well: its one use of a clock is its stale stop, and there the sim
# waits for every answer and itself ends a run whose /antigens stop (sync_timeout), so a
# lockstep launch starts it without use_sim_time and with that stop off (STALE_OFF).
LOCKSTEP_CLOCKLESS_NODES = (*CLOCKLESS_NODES, ARBITER_NODE)


def clockless_nodes(lockstep: bool) -> tuple[str, ...]:
    """The nodes a launch starts without use_sim_time (CLOCKLESS_NODES, in lockstep
    LOCKSTEP_CLOCKLESS_NODES)."""
    return LOCKSTEP_CLOCKLESS_NODES if lockstep else CLOCKLESS_NODES


def clock_parameters(node: str, lockstep: bool) -> dict[str, object]:
    """What both launchers give `node` about time: use_sim_time unless it is clockless, and a
    clockless arbiter its stale stop off."""
    clockless = node in clockless_nodes(lockstep)
    values: dict[str, object] = {"use_sim_time": not clockless}
    if clockless and node == ARBITER_NODE:
        values["stale_periods"] = STALE_OFF
    return values
