"""Antibody id + sensor summary -> (linear m/s, angular rad/s) for one arbitration period."""

import math

from idiotypic_robot.core.antigens import N_SECTORS
from idiotypic_robot.core.sensing import SensorSummary
from idiotypic_robot.core.tables import Antibody, AntibodyTable

SECTOR_WIDTH_DEG = 180.0 / N_SECTORS


def sector_bearing_deg(sector: int) -> float:
    """Bearing of a laser sector's centre, + = left (sector 0 is the leftmost)."""
    return 90.0 - SECTOR_WIDTH_DEG * (sector + 0.5)


def turn_deg(antibody: Antibody, summary: SensorSummary, table: AntibodyTable) -> float:
    """Heading change (deg, + = left) the antibody asks for over one period."""
    if antibody.target == "max_sector":
        return sector_bearing_deg(summary.max_sector)
    if antibody.target == "away_from_min":
        # Obstacle on the left half (sectors 0-3): turn right, else turn left.
        away_left = sector_bearing_deg(summary.min_sector) < 0.0
        return abs(antibody.turn_deg) if away_left else -abs(antibody.turn_deg)
    if antibody.target == "marker":
        if summary.marker is None:
            return 0.0
        half = summary.image_width / 2.0
        offset = (half - summary.marker.x) / half  # +1 at the left edge, -1 at the right
        return table.track_turn_deg * max(-1.0, min(1.0, offset))
    return antibody.turn_deg


def command(antibody_id: int, summary: SensorSummary, table: AntibodyTable) -> tuple[float, float]:
    """(v, w) held for the whole period: the speed fraction of M and the turn spread over it."""
    antibody = table.antibodies[antibody_id]
    linear = antibody.speed * table.max_speed
    angular = math.radians(turn_deg(antibody, summary, table)) / table.period
    return linear, angular
