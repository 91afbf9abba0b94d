"""Simulated time <-> message stamps, and the phase of a tick.

Tick k of the simulator is stamped `clock_offset + k / control_rate` in integer nanoseconds,
so every process maps a stamp back to the same tick exactly.
"""

from __future__ import annotations

import struct
from typing import Any

from idiotypic_robot.params import table

NS = 1_000_000_000
PHASE_ARBITRATE, PHASE_LEARN, PHASE_CONTROL = 0, 1, 2  # = idiotypic_interfaces Antigens.PHASE_*


class TickClock:
    """Tick <-> stamp (integer nanoseconds): stamp = clock_offset + tick / control_rate."""

    def __init__(self, control_rate: float, clock_offset: float) -> None:
        self.dt_ns = round(NS / control_rate)
        self.offset_ns = round(clock_offset * NS)

    @classmethod
    def from_config(cls) -> TickClock:
        """The clock of the project's config/params (control.yaml, graph.yaml)."""
        return cls(table.default("control_rate"), table.default("clock_offset"))

    def stamp_ns(self, tick: int) -> int:
        return self.offset_ns + tick * self.dt_ns

    def tick_of(self, stamp_ns: int) -> int:
        return round((stamp_ns - self.offset_ns) / self.dt_ns)

    def sim_seconds(self, stamp_ns: int) -> float:
        return (stamp_ns - self.offset_ns) / NS


def cdr_stamp_ns(data: bytes) -> int:
    """The builtin_interfaces/Time a serialised message starts with: a rosgraph_msgs/Clock's, or
    the stamp of a std_msgs/Header (CDR: 4-byte encapsulation whose byte 1 is 1 for little
    endian, then int32 sec, uint32 nanosec). struct.error if the bytes are too short."""
    little = len(data) > 1 and data[1] & 1
    sec, nanosec = struct.unpack_from("<iI" if little else ">iI", data, 4)
    return sec * NS + nanosec


def to_ns(stamp: Any) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return stamp.sec * NS + stamp.nanosec


def set_stamp(stamp: Any, ns: int) -> None:
    """Integer nanoseconds -> a builtin_interfaces/Time (in place)."""
    stamp.sec, stamp.nanosec = divmod(ns, NS)


def phase_of(tick: int, arbitration_every: int, learning_offset: int) -> int:
    """ARBITRATE at the start of a period, LEARN `learning_offset` ticks later, else CONTROL."""
    k = tick % arbitration_every
    if k == 0:
        return PHASE_ARBITRATE
    if k == learning_offset:
        return PHASE_LEARN
    return PHASE_CONTROL
