"""What stands in for real-time running in the stage-2.0.1 profile (sim.yaml realtime_standin:
none, jitter, timing) perturbs timing only: no turn is ever added to a straight command, a
command starts late by at most command_jitter_ticks, readings are at most sensor_lag_ticks old,
and the draws depend only on (seed, tick)."""

from __future__ import annotations

import pytest

from idiotypic_robot.paths import world_path
from idiotypic_robot.sim import Simulator
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.world.files import load_world

TIMING = ("none", "jitter", "timing")


def sim(standin: str, seed: int, **changes) -> Simulator:
    params = SimParams.from_yaml(realtime_standin=standin, **changes)
    return Simulator(load_world(world_path("maze.yaml"), params), params, seed)


@pytest.mark.parametrize("standin", TIMING)
def test_no_turn_on_a_straight_command(standin):
    """Straight ahead from the start pose (heading 0, open space) for 2 s at 0.5 m/s, then
    back: the heading stays exactly 0 and y exactly the start's, for several seeds."""
    for seed in range(5):
        s = sim(standin, seed, command_jitter_ticks=3, sensor_lag_ticks=2)
        x0, y0, a0 = s.pose
        for v in (0.5, -0.5):
            for _ in range(20):
                s.step(v, 0.0)
                _, y, a = s.pose
                assert (y, a) == (y0, a0) and not s.stalled
        # 20 ticks forward, 20 back: with start delays d1, d2 the forward run lasts
        # 20 - d1 + d2 ticks, the reverse 20 - d2: 2 d2 - d1 ticks of 5 cm ahead
        ahead = (s.pose[0] - x0) / 0.05
        assert ahead == pytest.approx(round(ahead)) and -3 <= round(ahead) <= 6


def test_jitter_delays_each_new_command_by_at_most_its_ticks():
    delays = set()
    for seed in range(20):
        s = sim("jitter", seed, command_jitter_ticks=3)
        x0 = s.pose[0]
        ticks = 0
        while s.pose[0] == x0:
            s.step(0.5, 0.0)
            ticks += 1
        delays.add(ticks - 1)
    assert delays <= {0, 1, 2, 3} and len(delays) > 1


def test_timing_reads_the_sensors_late_by_at_most_the_lag():
    """Each tick's readings are the pose of 0..2 ticks before; the same seed, the same ages
    whether or not the earlier ticks were read."""
    ages = []
    read_every = sim("timing", 7, sensor_lag_ticks=2)
    read_some = sim("timing", 7, sensor_lag_ticks=2)
    poses = [read_every.pose]
    for tick in range(1, 60):
        read_every.step(0.5, 0.0)
        read_some.step(0.5, 0.0)
        poses.append(read_every.pose)
        seen = read_every.sense().pose
        age = [k for k in range(min(3, len(poses))) if poses[-1 - k] == seen]
        assert age, f"tick {tick}: readings of no recent pose"
        ages.append(age[0])
        if tick % 7 == 0:
            assert read_some.sense().pose == seen
    assert set(ages) == {0, 1, 2}


def test_none_is_exact_and_the_same_for_every_seed():
    runs = []
    for seed in (0, 1):
        s = sim("none", seed)
        for _ in range(30):
            s.step(0.5, 0.3)
        runs.append(s.pose)
    assert runs[0] == runs[1]
