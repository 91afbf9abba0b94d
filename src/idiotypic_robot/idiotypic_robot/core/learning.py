"""Reinforcement scoring of the winning antibody half a period after it acts (SPEC section 6).

Every term is one sentence of the paper's section V-E; config/params/learning.yaml quotes it
next to the scale it uses. The action is judged "by re-reading the sensor values": what the
robot did is measured from the two readings (odometry, laser, camera). Two properties of the
antibody itself are used: whether it is a reverse antibody (dominant 0-2 and 4), and, where
learning.yaml's speed_reading says so, its own signed speed for "rewards faster antibodies"
(dominant 3/7). The score r_f is added to P[winner, dominant] by network.reinforce (eq. 15).
"""

import math
from dataclasses import dataclass
from pathlib import Path

from idiotypic_robot.core.antigens import (
    BLOCKED_BEHIND,
    ENCLOSED,
    OBJECT_CENTRE,
    OBJECT_LEFT,
    OBJECT_RIGHT,
    STALLED,
)
from idiotypic_robot.core.sensing import SensorSummary
from idiotypic_robot.core.tables import Antibody
from idiotypic_robot.params import table
from idiotypic_robot.params.checks import check_fields

OBSTACLE_ANTIGENS = (OBJECT_RIGHT, OBJECT_CENTRE, OBJECT_LEFT)
TRAPPED_ANTIGENS = (STALLED, BLOCKED_BEHIND)
REVERSE = "reverse"  # the antibody type (config/antibodies.yaml) the text calls "reverse"
NS = 1_000_000_000


@dataclass(frozen=True, slots=True)
class RewardParams:
    """Scales of every scoring term; their values live only in config/params/learning.yaml."""

    obstacle_gain: float
    sector_change_divisor: float
    obstacle_reverse_penalty: float
    enclosed_gain: float
    enclosed_reverse_penalty: float
    global_gain: float
    move_gain: float
    move_threshold: float
    no_move_penalty: float
    fast_speed: float
    fast_reward: float
    slow_penalty_fraction: float
    in_sight_reward: float
    straight_reward: float
    centre_fraction: float
    lost_penalty: float
    close_distance: float
    negative_speed_gain: float
    speed_reading: str

    def __post_init__(self) -> None:
        check_fields(self, table.LEARNING)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> "RewardParams":
        """config/params/learning.yaml (or `path`, which must give every scale)."""
        return cls(**table.LEARNING.load(path))


# ---- what the two readings measured -------------------------------------------------------

def travelled(before: SensorSummary, after: SensorSummary) -> float:
    """Odometry distance between the two readings (m)."""
    return math.hypot(after.pose[0] - before.pose[0], after.pose[1] - before.pose[1])


def elapsed(before: SensorSummary, after: SensorSummary) -> float:
    """Simulated seconds between the two readings."""
    dt_ns = after.time_ns - before.time_ns
    if dt_ns <= 0:
        raise ValueError(f"scoring needs a later second reading (time difference {dt_ns} ns)")
    return dt_ns / NS


def measured_speed(before: SensorSummary, after: SensorSummary) -> float:
    """Forward speed (m/s, negative = backwards) the odometry shows between the two readings."""
    dx, dy = after.pose[0] - before.pose[0], after.pose[1] - before.pose[1]
    turn = math.remainder(after.pose[2] - before.pose[2], math.tau)
    heading = before.pose[2] + turn / 2.0
    return (dx * math.cos(heading) + dy * math.sin(heading)) / elapsed(before, after)


# ---- the rules -----------------------------------------------------------------------------

def speed_ratio(antibody: Antibody, before: SensorSummary, after: SensorSummary,
                params: RewardParams, max_speed: float) -> float:
    """The signed speed, as a ratio of M, that 'faster antibodies' is judged by: measured by
    odometry between the two readings, or the antibody's own (learning.yaml speed_reading)."""
    if params.speed_reading == "antibody":
        return antibody.speed
    return measured_speed(before, after) / max_speed


def tracking_score(
    before: SensorSummary, after: SensorSummary, params: RewardParams, max_speed: float,
    antibody: Antibody,
) -> float:
    """The dominant-3/7 rule: reward speed, keeping the marker in sight, heading at it."""
    speed = speed_ratio(antibody, before, after, params, max_speed)
    if speed >= params.fast_speed:  # rewarded more when it travels fast than when slow
        score = params.fast_reward * speed
    else:  # a small penalty: a fraction < 1 of the smallest fast reward
        score = -params.slow_penalty_fraction * params.fast_reward * params.fast_speed
    if before.marker is not None and after.marker is not None:
        score += params.in_sight_reward
        offset = abs(after.marker.x - after.image_width / 2.0)
        centred = offset < params.centre_fraction * after.image_width
        if centred and after.marker.range < before.marker.range:  # directly toward it
            score += params.straight_reward
    elif before.marker is not None and before.marker.range <= params.close_distance:
        score -= params.lost_penalty  # close to a marker, then lost sight of it
    if speed < 0.0:  # reduced for negative speeds
        score -= params.negative_speed_gain * -speed
    return score


def score(
    dominant: int,
    antibody: Antibody,
    before: SensorSummary,
    after: SensorSummary,
    params: RewardParams,
    max_speed: float,
    weak: bool = False,
) -> float:
    """r_f for the antibody that acted on `dominant` (strong scheme, or weak with `weak`).

    `max_speed` is M (m/s), the speed the 3/7 rule's speed ratio is measured against.
    """
    reverse = antibody.type == REVERSE
    change_in_average = after.average - before.average
    if weak:  # the door tracking part of the algorithm applied to all antigens
        r = tracking_score(before, after, params, max_speed, antibody)
    elif dominant in OBSTACLE_ANTIGENS:
        r = params.obstacle_gain * (after.min_range - before.min_range)
        if after.min_sector != before.min_sector:
            r /= params.sector_change_divisor
        if reverse:
            r -= params.obstacle_reverse_penalty
    elif dominant == ENCLOSED:
        r = params.enclosed_gain * change_in_average
        if reverse and change_in_average < 0.0:
            r -= params.enclosed_reverse_penalty
    elif dominant in TRAPPED_ANTIGENS:
        distance = travelled(before, after)
        r = params.move_gain * distance if distance > params.move_threshold else (
            -params.no_move_penalty)
    else:  # open space (3) or door marker seen (7)
        r = tracking_score(before, after, params, max_speed, antibody)
    return r + params.global_gain * change_in_average
