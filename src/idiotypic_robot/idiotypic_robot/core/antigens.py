"""From raw sensors to the 8 antigens of Table I (reconstructed) and the dominant one."""

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from idiotypic_robot.core.sensing import SensorFrame, SensorSummary
from idiotypic_robot.core.tables import N_ANTIGENS, Antigen, read_antigens
from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.params.checks import check_fields
from idiotypic_robot.params.table import N_REAR_SONARS

N_SECTORS = 8
OBJECT_RIGHT, OBJECT_CENTRE, OBJECT_LEFT = 0, 1, 2
OPEN_SPACE, ENCLOSED, STALLED, BLOCKED_BEHIND, MARKER_SEEN = 3, 4, 5, 6, 7
STALL_ANTIGENS = (STALLED, BLOCKED_BEHIND)  # a period whose dominant is one is a stall (n_s)
LEFT_SECTORS, CENTRE_SECTORS = (0, 1, 2), (3, 4)  # 5-7 are the right sectors
MARKER_COLOR = 0x00FFFF  # cyan door markers


@dataclass(frozen=True, slots=True)
class Thresholds:
    """antigen_node parameters; their values live only in config/params/antigens.yaml."""

    object_distance: float
    average_threshold: float
    rear_distance: float
    marker_min_area: int
    rear_sonars: tuple[int, ...]  # which rear sonars (0-7) the "blocked behind" mean uses

    def __post_init__(self) -> None:
        check_fields(self, table.THRESHOLDS)
        indices = check_rear_sonars(self.rear_sonars, "antigen_node.rear_sonars")
        object.__setattr__(self, "rear_sonars", indices)  # a ROS int[] arrives as a list

    @classmethod
    def from_yaml(cls, path: str | Path | None = None, **overrides: float) -> "Thresholds":
        """config/params/antigens.yaml (or `path`, which must give every threshold), with
        keyword overrides (None = keep the file's)."""
        values = table.THRESHOLDS.load(path, **overrides)
        where = str(path if path is not None else table.THRESHOLDS.path)
        values["rear_sonars"] = check_rear_sonars(values["rear_sonars"],
                                                  f"{where}: antigen_node.rear_sonars")
        return cls(**values)


def check_rear_sonars(value: Any, where: str) -> tuple[int, ...]:
    """A non-empty list of distinct rear sonar indices 0-7, as a tuple (else InputError)."""
    items = list(value) if isinstance(value, list | tuple) else None
    if (not items or any(isinstance(i, bool) or not isinstance(i, int) for i in items)
            or not all(0 <= i < N_REAR_SONARS for i in items) or len(set(items)) != len(items)):
        raise InputError(f"{where}: {value!r} must be a non-empty list of distinct sonar "
                         f"indices 0-{N_REAR_SONARS - 1}")
    return tuple(int(i) for i in items)


def sector_of_beam(n_beams: int) -> np.ndarray:
    """Sector index (0 leftmost .. 7 rightmost) of each beam of a right-to-left scan."""
    angles = np.linspace(-90.0, 90.0, n_beams)
    return np.minimum(N_SECTORS - 1, ((90.0 - angles) // (180.0 / N_SECTORS)).astype(int))


_SECTOR_CACHE: dict[int, tuple[np.ndarray, np.ndarray]] = {}
_REAR_INDEX: dict[tuple[int, ...], np.ndarray] = {}
_sum = np.add.reduce  # ndarray.mean() is this sum / size (the same float operations)


def _sectors(n_beams: int) -> tuple[np.ndarray, np.ndarray]:
    cached = _SECTOR_CACHE.get(n_beams)
    if cached is None:
        sector = sector_of_beam(n_beams)
        counts = np.bincount(sector, minlength=N_SECTORS).astype(float)
        cached = _SECTOR_CACHE[n_beams] = (sector, counts)
    return cached


def summarise(
    frame: SensorFrame,
    marker_color: int = MARKER_COLOR,
    *,
    rear_sonars: Sequence[int] | None = None,
) -> SensorSummary:
    """The sensor summary: min reading and sector, max (mean) sector, average, rear mean.

    The rear mean is over the sonars `rear_sonars` names (all of them if None). Beams with no
    return (inf) or invalid (NaN) readings count as the sensor's maximum range.
    """
    ranges = np.asarray(frame.ranges, dtype=float)
    ranges = np.where(np.isfinite(ranges), ranges, frame.range_max)
    sector, counts = _sectors(ranges.size)
    means = np.bincount(sector, weights=ranges, minlength=N_SECTORS) / counts
    low = int(ranges.argmin())
    rear = np.asarray(frame.rear, dtype=float)
    if rear_sonars is not None:
        key = tuple(rear_sonars)
        index = _REAR_INDEX.get(key)
        if index is None:
            index = _REAR_INDEX[key] = np.array(key, dtype=np.intp)
        rear = rear[index]
    rear = np.where(np.isfinite(rear), rear, frame.sonar_max)
    markers = [b for b in frame.blobs if b.color == marker_color]
    marker = max(markers, key=lambda b: b.area) if markers else None
    return SensorSummary(
        min_range=float(ranges[low]),
        min_sector=int(sector[low]),
        max_sector=int(means.argmax()),
        average=float(_sum(ranges)) / ranges.size,
        rear_mean=float(_sum(rear)) / rear.size if rear.size else float(frame.sonar_max),
        stalled=bool(frame.stalled),
        marker=marker,
        image_width=frame.image_width,
        image_height=frame.image_height,
        pose=frame.pose,
        sector_means=tuple(means.tolist()),
        time_ns=frame.time_ns,
    )


def presenting(summary: SensorSummary, thresholds: Thresholds) -> np.ndarray:
    """Which of the 8 antigens present (3 and 4 are complementary: one always does)."""
    flags = np.zeros(N_ANTIGENS, dtype=bool)
    if summary.min_range < thresholds.object_distance:
        if summary.min_sector in LEFT_SECTORS:
            flags[OBJECT_LEFT] = True
        elif summary.min_sector in CENTRE_SECTORS:
            flags[OBJECT_CENTRE] = True
        else:
            flags[OBJECT_RIGHT] = True
    if summary.average >= thresholds.average_threshold:
        flags[OPEN_SPACE] = True
    else:
        flags[ENCLOSED] = True
    flags[STALLED] = summary.stalled
    flags[BLOCKED_BEHIND] = summary.rear_mean < thresholds.rear_distance
    flags[MARKER_SEEN] = (
        summary.marker is not None and summary.marker.area >= thresholds.marker_min_area
    )
    return flags


def dominant(flags: np.ndarray, antigens: tuple[Antigen, ...]) -> int:
    """The presenting antigen with the highest priority (smallest priority number)."""
    present = [a for a in antigens if flags[a.id]]
    if not present:
        raise ValueError("no antigen presents")  # cannot happen: 3 or 4 always presents
    return min(present, key=lambda a: a.priority).id


class Classifier:
    """Frame -> summary -> (presenting flags, dominant), tables and thresholds loaded once."""

    def __init__(
        self, thresholds: Thresholds | None = None, antigens: tuple[Antigen, ...] | None = None
    ) -> None:
        self.thresholds = thresholds or Thresholds.from_yaml()
        self.antigens = antigens or read_antigens()

    def summarise(self, frame: SensorFrame) -> SensorSummary:
        """The summary with the rear mean over the sonars the thresholds name."""
        return summarise(frame, rear_sonars=self.thresholds.rear_sonars)

    def classify(self, summary: SensorSummary) -> tuple[np.ndarray, int]:
        flags = presenting(summary, self.thresholds)
        return flags, dominant(flags, self.antigens)
