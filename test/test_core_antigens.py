"""Antigen classification (Table I, reconstructed) and behaviours (Table II)."""

import math

import numpy as np
import pytest

from idiotypic_robot.core.antigens import Classifier, Thresholds, sector_of_beam, summarise
from idiotypic_robot.core.behaviours import command
from idiotypic_robot.core.learning import RewardParams
from idiotypic_robot.core.sensing import Blob, SensorFrame, SensorSummary
from idiotypic_robot.core.tables import read_antibodies

TABLE = read_antibodies()
ALL_SONARS = tuple(range(8))
THRESHOLDS = Thresholds(object_distance=0.7, average_threshold=2.0, rear_distance=0.3,
                        marker_min_area=1, rear_sonars=ALL_SONARS)
CLASSIFIER = Classifier(THRESHOLDS)


def frame(ranges=None, rear=None, stalled=False, blobs=(), pose=(0.0, 0.0, 0.0)) -> SensorFrame:
    return SensorFrame(
        ranges=np.full(361, 5.0) if ranges is None else np.asarray(ranges, dtype=float),
        range_max=8.0,
        rear=np.full(8, 2.0) if rear is None else np.asarray(rear, dtype=float),
        stalled=stalled,
        blobs=tuple(blobs),
        pose=pose,
    )


def cyan(x: float, area: int = 100) -> Blob:
    return Blob(0x00FFFF, area, x, 30.0, int(x) - 5, int(x) + 5, 25, 35, 2.0)


def test_sector_layout_matches_spec():
    sector = sector_of_beam(361)
    assert sector[0] == 7 and sector[-1] == 0  # index 0 is the rightmost beam
    assert sector[180] in (3, 4)  # straight ahead is a front sector
    np.testing.assert_array_equal(np.unique(sector), np.arange(8))
    # sector k covers [90 - 22.5(k+1), 90 - 22.5k] deg
    angles = np.linspace(-90, 90, 361)
    for k in range(8):
        inside = angles[sector == k]
        assert inside.min() >= 90 - 22.5 * (k + 1) - 1e-9 and inside.max() <= 90 - 22.5 * k + 1e-9


@pytest.mark.parametrize(("beam", "antigen"), [(20, 0), (180, 1), (340, 2)])
def test_obstacle_antigens_by_side(beam, antigen):
    ranges = np.full(361, 5.0)
    ranges[beam] = 0.4
    flags, _ = CLASSIFIER.classify(summarise(frame(ranges)))
    assert flags[antigen] and flags[:3].sum() == 1


def test_open_and_enclosed_are_complementary():
    for level in (0.5, 1.99, 2.0, 7.0):
        flags, _ = CLASSIFIER.classify(summarise(frame(np.full(361, level))))
        assert flags[3] != flags[4]
        assert flags[3] == (level >= 2.0)


def test_inf_and_nan_count_as_max_range():
    ranges = np.full(361, np.inf)
    ranges[:10] = np.nan
    s = summarise(frame(ranges, rear=np.full(8, np.inf)))
    assert s.average == 8.0 and s.min_range == 8.0 and s.rear_mean == 5.0


def test_spec_dominance_examples():
    ranges = np.full(361, 5.0)
    ranges[180] = 0.3  # object centre (1), open space (3) by the average
    flags, d = CLASSIFIER.classify(summarise(frame(ranges, stalled=True)))
    assert sorted(np.flatnonzero(flags)) == [1, 3, 5] and d == 5
    ranges = np.full(361, 1.0)
    ranges[340] = 0.3  # object left (2), enclosed (4), marker (7)
    flags, d = CLASSIFIER.classify(summarise(frame(ranges, blobs=[cyan(40)])))
    assert sorted(np.flatnonzero(flags)) == [2, 4, 7] and d == 4


def test_blocked_behind_and_marker_colour():
    flags, d = CLASSIFIER.classify(summarise(frame(rear=np.full(8, 0.1))))
    assert flags[6] and d == 6
    red = Blob(0xFF0000, 500, 40, 30, 30, 50, 20, 40, 1.0)
    flags, _ = CLASSIFIER.classify(summarise(frame(blobs=[red])))
    assert not flags[7]


def test_blocked_behind_uses_the_named_rear_sonars():
    rear = np.full(8, 2.0)
    rear[2:6] = 0.1  # the four rear-facing sonars are close, the side ones are not
    assert not CLASSIFIER.classify(CLASSIFIER.summarise(frame(rear=rear)))[0][6]
    back = Classifier(Thresholds(object_distance=0.7, average_threshold=2.0, rear_distance=0.3,
                                 marker_min_area=1, rear_sonars=(2, 3, 4, 5)))
    s = back.summarise(frame(rear=rear))
    assert s.rear_mean == pytest.approx(0.1)
    flags, d = back.classify(s)
    assert flags[6] and d == 6
    assert summarise(frame(rear=rear)).rear_mean == pytest.approx((4 * 2.0 + 4 * 0.1) / 8)


def test_rear_sonar_indices_are_checked(tmp_path):
    from idiotypic_robot.errors import InputError

    base = ("antigen_node:\n  ros__parameters:\n    object_distance: 1.0\n"
            "    average_threshold: 1.5\n    rear_distance: 0.3\n    marker_min_area: 1\n")
    good = tmp_path / "good.yaml"
    good.write_text(base + "    rear_sonars: [3, 4]\n")
    assert Thresholds.from_yaml(good).rear_sonars == (3, 4)
    for bad in ("[]", "[8]", "[-1]", "[3, 3]", "[1.5]", "three", "[true]"):
        path = tmp_path / "bad.yaml"
        path.write_text(base + f"    rear_sonars: {bad}\n")
        with pytest.raises(InputError,
                           match=r"bad\.yaml: antigen_node.*rear_sonars.*(0-7|\[0, 7\]|int\[\])"):
            Thresholds.from_yaml(path)
    with pytest.raises(InputError, match="rear_sonars"):
        Thresholds(1.0, 1.5, 0.3, 1, (0, 9))


def test_the_shipped_default_uses_all_eight_sonars():
    assert Thresholds.from_yaml().rear_sonars == ALL_SONARS


def test_largest_marker_blob_is_kept():
    s = summarise(frame(blobs=[cyan(10, 50), cyan(60, 400), cyan(30, 20)]))
    assert s.marker is not None and s.marker.area == 400


def summary(**kw) -> SensorSummary:
    base = dict(min_range=1.0, min_sector=3, max_sector=6, average=3.0, rear_mean=2.0,
                stalled=False)
    base.update(kw)
    return SensorSummary(**base)


def test_fixed_behaviours():
    ab = {a.id: a for a in TABLE.antibodies}  # Table II as config/antibodies.yaml gives it
    v, w = command(0, summary(), TABLE)
    assert (v, w) == (ab[0].speed * TABLE.max_speed, 0.0) and v > 0
    v, w = command(6, summary(), TABLE)  # a spin turns; whether it also drives is Table II's
    assert v == pytest.approx(ab[6].speed * TABLE.max_speed) and v >= 0
    assert w == pytest.approx(math.radians(ab[6].turn_deg) / TABLE.period) and w < 0
    v, w = command(10, summary(), TABLE)
    assert v == pytest.approx(ab[10].speed * TABLE.max_speed) and v < 0
    assert w == pytest.approx(math.radians(ab[10].turn_deg) / TABLE.period) and w > 0


def test_wander_turns_toward_max_sector():
    _, w = command(3, summary(max_sector=0), TABLE)
    assert w == pytest.approx(math.radians(78.75))
    _, w = command(3, summary(max_sector=7), TABLE)
    assert w == pytest.approx(-math.radians(78.75))


def test_avoid_turns_away_from_minimum():
    _, w_left_obstacle = command(12, summary(min_sector=1), TABLE)
    _, w_right_obstacle = command(12, summary(min_sector=6), TABLE)
    assert w_left_obstacle < 0 < w_right_obstacle


def test_track_marker_turns_toward_blob():
    _, w_left = command(15, summary(marker=cyan(10)), TABLE)
    _, w_centre = command(15, summary(marker=cyan(40)), TABLE)
    _, w_right = command(15, summary(marker=cyan(70)), TABLE)
    assert w_left > 0 and w_centre == pytest.approx(0) and w_right < 0
    assert command(15, summary(), TABLE)[1] == 0.0


def test_thresholds_file_errors(tmp_path):
    from idiotypic_robot.errors import InputError

    bad = tmp_path / "t.yaml"
    bad.write_text("antigen_node:\n  ros__parameters:\n    object_distanse: 1.0\n")
    with pytest.raises(InputError, match="unknown parameter 'object_distanse'"):
        Thresholds.from_yaml(bad)
    bad.write_text("antigen_node:\n  ros__parameters:\n    object_distance: near\n")
    with pytest.raises(InputError, match="object_distance"):
        Thresholds.from_yaml(bad)
    bad.write_text("antigen_node:\n  ros__parameters:\n    object_distance: 1.0\n")
    with pytest.raises(InputError, match="missing parameter 'average_threshold'"):
        Thresholds.from_yaml(bad)


def test_reward_file_must_give_every_scale(tmp_path):
    from idiotypic_robot.errors import InputError

    bad = tmp_path / "l.yaml"
    bad.write_text("arbiter_node:\n  ros__parameters:\n    obstacle_gain: 0.5\n")
    with pytest.raises(InputError, match="missing parameter 'sector_change_divisor'"):
        RewardParams.from_yaml(bad)
