"""Reinforcement scoring (paper section V-E, SPEC section 6): every term's sign and quantity."""

import dataclasses
import math
import re

import pytest

from idiotypic_robot.core.learning import (
    RewardParams,
    measured_speed,
    score,
    tracking_score,
)
from idiotypic_robot.core.sensing import Blob, SensorSummary
from idiotypic_robot.core.tables import read_antibodies
from idiotypic_robot.errors import InputError
from idiotypic_robot.paths import config_path

TABLE = read_antibodies()
AB = TABLE.antibodies
M = TABLE.max_speed
# The measured reading of "faster antibodies" (learning.yaml speed_reading: measured); the
# antibody reading has its own tests below.
PARAMS = dataclasses.replace(RewardParams.from_yaml(), speed_reading="measured")
HALF_S = 0.5  # the scoring interval the tests use
HALF_NS = 500_000_000
FORWARD_FAST, CRAWL, SPIN, REVERSE_FAST, TRACK = AB[0], AB[8], AB[6], AB[13], AB[15]
assert REVERSE_FAST.type == "reverse" and FORWARD_FAST.type != "reverse"


def summary(**kw) -> SensorSummary:
    base = dict(min_range=1.0, min_sector=3, max_sector=6, average=3.0, rear_mean=2.0,
                stalled=False)
    base.update(kw)
    return SensorSummary(**base)


def pair(before=None, after=None, dx=0.0, yaw=0.0):
    """Readings half a period apart; the robot moved `dx` metres along its heading `yaw`."""
    b = summary(pose=(1.0, 2.0, yaw), **(before or {}))
    a = summary(pose=(1.0 + dx * math.cos(yaw), 2.0 + dx * math.sin(yaw), yaw),
                time_ns=HALF_NS, **(after or {}))
    return b, a


def r(dominant, antibody, before, after, params=PARAMS, weak=False):
    return score(dominant, antibody, before, after, params, M, weak=weak)


def cyan(x: float, rng: float = 2.0, area: int = 100) -> Blob:
    return Blob(0x00FFFF, area, x, 30.0, int(x) - 5, int(x) + 5, 25, 35, rng)


NO_GLOBAL = dataclasses.replace(PARAMS, global_gain=0.0)


# ---- dominant 0, 1, 2 -----------------------------------------------------------------------

@pytest.mark.parametrize("dominant", [0, 1, 2])
def test_obstacle_linear_in_the_change_of_the_minimum_reading(dominant):
    up = r(dominant, CRAWL, *pair({"min_range": 0.5}, {"min_range": 0.7}), NO_GLOBAL)
    up2 = r(dominant, CRAWL, *pair({"min_range": 0.5}, {"min_range": 0.9}), NO_GLOBAL)
    down = r(dominant, CRAWL, *pair({"min_range": 0.7}, {"min_range": 0.5}), NO_GLOBAL)
    assert up == pytest.approx(PARAMS.obstacle_gain * 0.2) and up > 0
    assert up2 == pytest.approx(2 * up)
    assert down == pytest.approx(-up)
    # the antibody's nominal speed plays no part
    assert r(dominant, FORWARD_FAST, *pair({"min_range": 0.5}, {"min_range": 0.7}),
             NO_GLOBAL) == pytest.approx(up)


def test_obstacle_score_divided_when_the_minimum_sector_changes():
    same = r(1, CRAWL, *pair({"min_range": 0.5}, {"min_range": 0.7}), NO_GLOBAL)
    moved = r(1, CRAWL, *pair({"min_range": 0.5}, {"min_range": 0.7, "min_sector": 5}),
              NO_GLOBAL)
    assert moved == pytest.approx(same / PARAMS.sector_change_divisor)


def test_obstacle_reverse_antibodies_get_an_extra_penalty():
    before, after = pair({"min_range": 0.5}, {"min_range": 0.7})
    forward = r(0, CRAWL, before, after, NO_GLOBAL)
    reverse = r(0, REVERSE_FAST, before, after, NO_GLOBAL)
    assert reverse == pytest.approx(forward - PARAMS.obstacle_reverse_penalty)
    assert PARAMS.obstacle_reverse_penalty > 0


# ---- dominant 4 -----------------------------------------------------------------------------

def test_enclosed_linear_in_the_change_of_average_reading():
    one = r(4, CRAWL, *pair({"average": 1.0}, {"average": 1.2}), NO_GLOBAL)
    two = r(4, CRAWL, *pair({"average": 1.0}, {"average": 1.4}), NO_GLOBAL)
    down = r(4, CRAWL, *pair({"average": 1.2}, {"average": 1.0}), NO_GLOBAL)
    assert one == pytest.approx(PARAMS.enclosed_gain * 0.2) and one > 0
    assert two == pytest.approx(2 * one) and down == pytest.approx(-one)


def test_enclosed_reverse_antibodies_that_reduced_the_average_are_penalised_further():
    opened = pair({"average": 1.0}, {"average": 1.2})
    closed = pair({"average": 1.2}, {"average": 1.0})
    assert r(4, REVERSE_FAST, *opened) == pytest.approx(r(4, CRAWL, *opened))
    assert r(4, REVERSE_FAST, *closed) == pytest.approx(
        r(4, CRAWL, *closed) - PARAMS.enclosed_reverse_penalty)


# ---- the global term ------------------------------------------------------------------------

@pytest.mark.parametrize(("dominant", "weak"), [(d, False) for d in range(8)] + [(1, True)])
def test_change_in_average_is_a_global_term_for_every_dominant(dominant, weak):
    flat = pair({"average": 2.0}, {"average": 2.0}, dx=0.3)
    more = pair({"average": 2.0}, {"average": 2.5}, dx=0.3)
    gain = PARAMS.global_gain + (PARAMS.enclosed_gain if dominant == 4 and not weak else 0.0)
    diff = r(dominant, CRAWL, *more, weak=weak) - r(dominant, CRAWL, *flat, weak=weak)
    assert diff == pytest.approx(gain * 0.5) and PARAMS.global_gain > 0


# ---- dominant 5, 6 --------------------------------------------------------------------------

@pytest.mark.parametrize("dominant", [5, 6])
def test_trapped_linear_in_the_distance_travelled(dominant):
    one = r(dominant, REVERSE_FAST, *pair(dx=-0.2), NO_GLOBAL)
    two = r(dominant, REVERSE_FAST, *pair(dx=-0.4), NO_GLOBAL)
    assert one == pytest.approx(PARAMS.move_gain * 0.2) and one > 0
    assert two == pytest.approx(2 * one)
    # the quantity is the displacement, whichever way and whatever the antibody
    assert r(dominant, FORWARD_FAST, *pair(dx=0.2, yaw=2.0), NO_GLOBAL) == pytest.approx(one)


@pytest.mark.parametrize("dominant", [5, 6])
def test_trapped_fixed_penalty_for_failing_to_move(dominant):
    still = r(dominant, FORWARD_FAST, *pair(dx=0.0), NO_GLOBAL)
    barely = r(dominant, FORWARD_FAST, *pair(dx=PARAMS.move_threshold * 0.5), NO_GLOBAL)
    assert still == barely == pytest.approx(-PARAMS.no_move_penalty) and still < 0
    # turning on the spot travels no distance
    b = summary(pose=(1.0, 2.0, 0.0))
    a = summary(pose=(1.0, 2.0, 0.8), time_ns=HALF_NS)
    assert r(dominant, SPIN, b, a, NO_GLOBAL) == pytest.approx(-PARAMS.no_move_penalty)


def test_trapped_moving_counts_even_if_still_stalled():
    moved = r(5, REVERSE_FAST, *pair({"stalled": True}, {"stalled": True}, dx=-0.3), NO_GLOBAL)
    assert moved == pytest.approx(PARAMS.move_gain * 0.3)


# ---- dominant 3, 7 --------------------------------------------------------------------------

def test_speed_is_measured_from_odometry():
    b, a = pair(dx=0.4, yaw=1.0)
    assert measured_speed(b, a) == pytest.approx(0.4 / HALF_S)
    b, a = pair(dx=-0.3, yaw=-2.5)
    assert measured_speed(b, a) == pytest.approx(-0.3 / HALF_S)
    with pytest.raises(ValueError, match="later second reading"):
        measured_speed(summary(), summary())


@pytest.mark.parametrize("dominant", [3, 7])
def test_fast_reward_is_ratio_orientated_in_the_measured_speed(dominant):
    ratio = 0.6  # of M over the half period
    one = r(dominant, CRAWL, *pair(dx=ratio * M * HALF_S), NO_GLOBAL)
    two = r(dominant, CRAWL, *pair(dx=2 * ratio * M * HALF_S * 0.8), NO_GLOBAL)
    assert one == pytest.approx(PARAMS.fast_reward * ratio) and one > 0
    assert two == pytest.approx(one * 2 * 0.8)  # linear in speed (ratio 0.96)


@pytest.mark.parametrize("dominant", [3, 7])
def test_pushing_into_a_wall_at_full_nominal_speed_is_not_fast(dominant):
    blocked = r(dominant, FORWARD_FAST, *pair({"stalled": True}, {"stalled": True}, dx=0.0),
                NO_GLOBAL)
    slow = -PARAMS.slow_penalty_fraction * PARAMS.fast_reward * PARAMS.fast_speed
    assert blocked == pytest.approx(slow) and blocked <= 0
    # a slow antibody that the odometry shows moving fast is rewarded as fast
    assert r(dominant, CRAWL, *pair(dx=M * HALF_S), NO_GLOBAL) == pytest.approx(
        PARAMS.fast_reward)


def test_slow_penalty_is_small_beside_every_fast_reward(tmp_path):
    slow = -r(3, CRAWL, *pair(dx=0.0), NO_GLOBAL)
    # just above the threshold (the measured ratio of exactly fast_speed may round below it)
    slowest_fast = r(3, CRAWL, *pair(dx=PARAMS.fast_speed * M * HALF_S * (1 + 1e-9)), NO_GLOBAL)
    assert 0 < slow < slowest_fast
    with pytest.raises(InputError, match=r"slow_penalty_fraction.* out of range \[0.0, 1.0\)"):
        dataclasses.replace(PARAMS, slow_penalty_fraction=1.0)
    text = config_path("params", "learning.yaml").read_text()
    bad = tmp_path / "learning.yaml"
    bad.write_text(re.sub(r"slow_penalty_fraction: \S+", "slow_penalty_fraction: 3.0", text))
    with pytest.raises(InputError,
                       match=r"learning.yaml: arbiter_node: parameter 'slow_penalty_fraction'"):
        RewardParams.from_yaml(bad)


def test_negative_speeds_reduce_the_score():
    still = r(3, REVERSE_FAST, *pair(dx=0.0), NO_GLOBAL)
    back = r(3, REVERSE_FAST, *pair(dx=-0.25 * M * HALF_S), NO_GLOBAL)
    back2 = r(3, REVERSE_FAST, *pair(dx=-0.5 * M * HALF_S), NO_GLOBAL)
    assert back == pytest.approx(still - PARAMS.negative_speed_gain * 0.25)
    assert back2 - still == pytest.approx(2 * (back - still)) and back2 < back < still


def test_marker_kept_in_sight_is_rewarded_further():
    none = r(7, TRACK, *pair(dx=0.3), NO_GLOBAL)
    seen = r(7, TRACK, *pair({"marker": cyan(70, 2.0)}, {"marker": cyan(75, 2.0)}, dx=0.3),
             NO_GLOBAL)
    assert seen - none == pytest.approx(PARAMS.in_sight_reward) and PARAMS.in_sight_reward > 0


def test_moving_directly_toward_the_marker_scores_even_more():
    def marker_score(x_after, range_after):
        return r(7, TRACK, *pair({"marker": cyan(40, 2.0)},
                                 {"marker": cyan(x_after, range_after)}, dx=0.3), NO_GLOBAL)

    toward = marker_score(40, 1.7)  # centred and nearer
    in_sight = marker_score(40, 2.0)  # centred, no nearer
    off = marker_score(75, 1.7)  # nearer but off to the side
    assert toward - in_sight == pytest.approx(PARAMS.straight_reward)
    assert PARAMS.straight_reward > 0
    assert off == pytest.approx(in_sight)


def test_losing_a_close_marker_is_penalised():
    near = PARAMS.close_distance * 0.9
    far = PARAMS.close_distance * 1.5
    none = r(7, TRACK, *pair(dx=0.3), NO_GLOBAL)
    lost_near = r(7, TRACK, *pair({"marker": cyan(40, near)}, {}, dx=0.3), NO_GLOBAL)
    lost_far = r(7, TRACK, *pair({"marker": cyan(40, far)}, {}, dx=0.3), NO_GLOBAL)
    assert lost_near == pytest.approx(none - PARAMS.lost_penalty) and PARAMS.lost_penalty > 0
    assert lost_far == pytest.approx(none)


# ---- weak scheme ----------------------------------------------------------------------------

@pytest.mark.parametrize("dominant", range(8))
def test_weak_scheme_applies_the_tracking_rule_to_every_antigen(dominant):
    before, after = pair({"min_range": 0.3, "average": 1.0},
                         {"min_range": 0.9, "average": 1.1}, dx=0.0)
    weak = r(dominant, CRAWL, before, after, weak=True)
    expected = tracking_score(before, after, PARAMS, M, CRAWL) + PARAMS.global_gain * 0.1
    assert weak == pytest.approx(expected)
    # what the obstacle did plays no part (the strong scheme's obstacle rule would reward it)
    same_min = pair({"min_range": 0.3, "average": 1.0}, {"min_range": 0.3, "average": 1.1})
    assert r(dominant, CRAWL, *same_min, weak=True) == pytest.approx(weak)


# ---- "faster antibodies" read as the antibody's own Table II speed -------------------------

BY_ANTIBODY = dataclasses.replace(NO_GLOBAL, speed_reading="antibody")


@pytest.mark.parametrize("dominant", [3, 7])
def test_antibody_reading_rewards_the_antibodys_own_speed(dominant):
    """Forward fast (speed 1.0 x M) is fast whatever the odometry showed, even pushing into a
    wall; crawl (0.1) is slow even if it was carried along; reverse is reduced by its speed."""
    blocked = r(dominant, FORWARD_FAST, *pair(dx=0.0), BY_ANTIBODY)
    assert blocked == pytest.approx(BY_ANTIBODY.fast_reward * FORWARD_FAST.speed)
    assert blocked > 0
    carried = r(dominant, CRAWL, *pair(dx=M * HALF_S), BY_ANTIBODY)
    slow = -BY_ANTIBODY.slow_penalty_fraction * BY_ANTIBODY.fast_reward * BY_ANTIBODY.fast_speed
    assert CRAWL.speed < BY_ANTIBODY.fast_speed and carried == pytest.approx(slow)
    assert carried < 0
    back = r(dominant, REVERSE_FAST, *pair(dx=0.0), BY_ANTIBODY)
    assert back == pytest.approx(slow - BY_ANTIBODY.negative_speed_gain * -REVERSE_FAST.speed)


def test_speed_reading_is_a_declared_choice():
    assert RewardParams.from_yaml().speed_reading in ("antibody", "measured")
    with pytest.raises(InputError, match=r"speed_reading.*not one of measured, antibody"):
        dataclasses.replace(PARAMS, speed_reading="nominal")


# ---- the parameters file --------------------------------------------------------------------

def test_every_scale_in_learning_yaml_quotes_the_paper():
    lines = config_path("params", "learning.yaml").read_text().splitlines()
    keys = {}
    for i, line in enumerate(lines):
        m = re.match(r"    (\w+): ", line)
        if m and not line.strip().startswith("#"):
            above = []
            j = i - 1
            while j >= 0 and lines[j].strip().startswith("#"):
                above.append(lines[j])
                j -= 1
            keys[m.group(1)] = " ".join(above)
    assert set(keys) == {f.name for f in dataclasses.fields(RewardParams)}
    for key, comment in keys.items():
        assert '"' in comment, f"{key} has no quotation from the paper above it"
    for gone in ("collision_penalty", "off_course_penalty"):
        assert gone not in keys
