"""Channels the Foxglove server derives from graph topics for the layout (config/foxglove/).

Foxglove's 3D panel draws poses but keeps no history, and a message path cannot index an array
by another field, so the server adds two channels of its own (they exist only on the WebSocket,
never on the ROS graph):

- the trail: `visualization_msgs/msg/Marker` segments of the robot's path from /odom, one new
  id per segment (the 3D panel keeps every id); a client that subscribes late first gets the
  whole path so far as one line strip;
- the winner: JSON {period, phase, winner, t1, tg} from /arbiter/state, the selected antibody's
  antigen stimulation T1 and total strength Tg.

Decoding uses the same full definitions the schemas carry (mcap_ros2's dynamic CDR codec).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

from idiotypic_robot.bag.msgdefs import full_definition

MARKER_TYPE = "visualization_msgs/msg/Marker"
ODOM_TYPE = "nav_msgs/msg/Odometry"
ARBITER_TYPE = "idiotypic_interfaces/msg/ArbiterState"
LINE_STRIP, LINE_LIST = 4, 5  # visualization_msgs/Marker types
HISTORY_NS, SEGMENT_NS = "trajectory_history", "trajectory"
WINNER_SCHEMA = {
    "title": "idiotypic/WinnerStrength",
    "type": "object",
    "properties": {
        "period": {"type": "integer", "description": "arbitration period index"},
        "phase": {"type": "integer", "description": "0 = arbitration, 1 = learning point"},
        "winner": {"type": "integer", "description": "the antibody selected to act"},
        "t1": {"type": "number", "description": "the winner's antigen stimulation T1"},
        "tg": {"type": "number", "description": "the winner's total strength Tg"},
    },
}


@cache
def decoder(type_name: str) -> Any:
    """CDR bytes -> message object for `type_name`, built from its full definition."""
    from mcap_ros2._dynamic import generate_dynamic

    return generate_dynamic(type_name, full_definition(type_name).text)[type_name]


@cache
def encoder(type_name: str) -> Any:
    """dict -> CDR bytes for `type_name`, built from its full definition."""
    from mcap_ros2._dynamic import serialize_dynamic

    return serialize_dynamic(type_name, full_definition(type_name).text)[type_name]


@dataclass(frozen=True)
class TrailStyle:
    min_step: float  # m between two trail points
    width: float  # m
    color: tuple[float, float, float, float]  # r, g, b, a

    @classmethod
    def from_params(cls, min_step: float, width: float, color: Sequence[float]) -> TrailStyle:
        from idiotypic_robot.errors import InputError

        if len(color) != 4 or not all(0.0 <= float(c) <= 1.0 for c in color):
            raise InputError(f"trail_color: expected 4 numbers in [0, 1] (r, g, b, a), got "
                             f"{list(color)!r}")
        if not (min_step >= 0 and width > 0 and math.isfinite(min_step + width)):
            raise InputError(f"trail_min_step {min_step} / trail_width {width}: need >= 0 / > 0")
        r, g, b, a = (float(c) for c in color)
        return cls(float(min_step), float(width), (r, g, b, a))


class Trail:
    """The robot's path from odometry, as Marker messages (CDR)."""

    def __init__(self, style: TrailStyle) -> None:
        self.style = style
        self.points: list[tuple[float, float, float]] = []
        self.frame = "odom"
        self.stamp_ns = 0

    def reset(self) -> None:
        """Forget the path (playback jumped in time)."""
        self.points.clear()

    def _marker(self, ns: str, marker_id: int, kind: int,
                points: Sequence[tuple[float, float, float]]) -> bytes:
        sec, nsec = divmod(self.stamp_ns, 1_000_000_000)
        r, g, b, a = self.style.color
        return encoder(MARKER_TYPE)({
            "header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": self.frame},
            "ns": ns, "id": marker_id, "type": kind, "action": 0,
            "scale": {"x": self.style.width, "y": 0.0, "z": 0.0},
            "color": {"r": r, "g": g, "b": b, "a": a},
            "points": [{"x": x, "y": y, "z": z} for x, y, z in points],
        })

    def add_odometry(self, data: bytes) -> bytes | None:
        """A new segment if the robot moved at least min_step since the last point."""
        odom = decoder(ODOM_TYPE)(data)
        p = odom.pose.pose.position
        point = (float(p.x), float(p.y), float(p.z))
        self.frame = odom.header.frame_id or self.frame
        self.stamp_ns = int(odom.header.stamp.sec) * 1_000_000_000 + int(odom.header.stamp.nanosec)
        if not self.points:
            self.points.append(point)
            return None
        last = self.points[-1]
        if math.dist(last[:2], point[:2]) < self.style.min_step:
            return None
        self.points.append(point)
        return self._marker(SEGMENT_NS, len(self.points) - 1, LINE_LIST, [last, point])

    def history(self) -> bytes | None:
        """The whole path so far as one line strip (for a client that subscribes late)."""
        if len(self.points) < 2:
            return None
        return self._marker(HISTORY_NS, 0, LINE_STRIP, self.points)


def winner_strength(data: bytes, definition: str | None = None) -> bytes:
    """JSON {period, phase, winner, t1, tg} of an ArbiterState (CDR) of the full definition
    `definition` (a bag's own; default today's)."""
    from idiotypic_robot.bag.compat import decoder_for

    state = (decoder(ARBITER_TYPE) if definition is None
             else decoder_for(ARBITER_TYPE, definition))(data)
    w = int(state.winner)
    return json.dumps({"period": int(state.period), "phase": int(state.phase), "winner": w,
                       "t1": float(state.t1[w]), "tg": float(state.tg[w])}).encode()
