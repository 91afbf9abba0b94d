"""Stage-like contacts (contact_model: stage, the aria-p3dx profile's): a ramped substep that
would overlap is refused.

As Stage's position model: the pose stays, the stall flag is set, nothing slides. The robot
may close the last gap with smaller (accepted) steps as its wheels ramp up from rest again.
"""

import math
import re

import pytest
from test_sim_physics import HALF_L, sim_at
from test_sim_world import ARIA as PARAMS

from idiotypic_robot.errors import InputError
from idiotypic_robot.sim import SimParams, contacts
from idiotypic_robot.sim import geometry as geo
from idiotypic_robot.sim.params import CONTACT_MODELS
from idiotypic_robot.sim.world import model as wmod

HALF_W = PARAMS.robot_width / 2
PARTITION_FACE = 4.925  # room A side of the partition at x = 5 (0.15 m thick)
TOP_FACE = 3.9  # inner face of the top outer wall (0.2 m thick, centre line y = 4)


def stage_at(x, y, yaw_deg, obstacles=(), **changes):
    return sim_at(x, y, yaw_deg, obstacles, contact_model="stage", **changes)


def overlapping(sim) -> bool:
    """Does the footprint overlap anything solid (touching does not count)?"""
    x, y, yaw = sim.pose
    foot = geo.box_corners((x, y), PARAMS.robot_length, PARAMS.robot_width, yaw)
    polys = list(wmod.static_polygons(sim.world))
    polys += [wmod.blocking_polygon(sim.world, i) for i in range(sim.doorways_passed)]
    return (any(geo.convex_overlap(foot, poly) for poly in polys)
            or any(geo.circle_polygon_overlap(c.center, c.radius, foot)
                   for c in sim.world.cylinders))


def push(sim, v, w, ticks):
    """Drive, checking the footprint never overlaps; (pose, stalled) after each tick."""
    out = []
    for _ in range(ticks):
        sim.step(v, w)
        assert not overlapping(sim)
        out.append((sim.pose, sim.stalled))
    return out


def first_stall(trace):
    return next(i for i, (_, stalled) in enumerate(trace) if stalled)


def test_straight_into_a_wall_the_pose_stays_and_the_robot_is_stalled():
    v = 1.0
    trace = push(stage_at(2.0, 0.8, 0.0), v, 0.0, 60)
    k = first_stall(trace)
    (x, y, yaw), _ = trace[k]
    # the refused step (at most v x substep_dt long) was not taken
    assert PARTITION_FACE - v * PARAMS.substep_dt - 1e-9 <= x + HALF_L <= PARTITION_FACE
    assert all(stalled for _, stalled in trace[k:])  # pushing on: stalled every tick
    assert all(p[1] == y and p[2] == yaw for p, _ in trace[k:])  # nothing moves sideways
    final = trace[-1][0]
    assert final[0] + HALF_L > PARTITION_FACE - 1e-3  # it closed the gap ...
    assert all(p == final for p, _ in trace[-20:])  # ... and then stays exactly where it is


@pytest.mark.parametrize("approach_deg", [30.0, 60.0])
def test_at_an_angle_into_a_wall_there_is_no_sliding(approach_deg):
    trace = push(stage_at(1.0, 3.0, approach_deg), 1.0, 0.0, 60)
    k = first_stall(trace)
    (x0, y0, yaw), _ = trace[k]
    assert all(stalled for _, stalled in trace[k:])
    for (x, y, a), _ in trace[k:]:
        assert a == yaw
        # any later motion is along the heading (closing the gap), never along the wall
        assert abs((x - x0) * math.sin(yaw) - (y - y0) * math.cos(yaw)) < 1e-9
        assert math.hypot(x - x0, y - y0) < PARAMS.substep_dt * 1.0 + 1e-9
    assert all(p == trace[-1][0] for p, _ in trace[-20:])


def test_the_physics_option_slides_along_the_wall_as_before():
    sim = sim_at(1.0, 3.0, 30.0, contact_model="physics")
    poses = [p for p, _ in push_physics(sim, 1.0, 0.0, 60)]
    # a corner touches the top wall: centre at 3.9 - (hl sin 30 + hw cos 30) = 3.588
    touching = [p for p in poses if p[1] > TOP_FACE - 0.313]
    assert touching and touching[-1][0] - touching[0][0] > 0.3  # it slid along the wall


def push_physics(sim, v, w, ticks):
    out = []
    for _ in range(ticks):
        sim.step(v, w)
        out.append((sim.pose, sim.stalled))
    return out


def test_reversing_away_frees_the_robot():
    sim = stage_at(2.0, 0.8, 0.0)
    push(sim, 1.0, 0.0, 40)
    assert sim.stalled
    x_blocked = sim.pose[0]
    trace = push(sim, -0.5, 0.0, 5)
    assert not any(stalled for _, stalled in trace)
    assert trace[0][0][0] < x_blocked  # the first tick already backs away
    assert trace[-1][0][0] < x_blocked - 0.05


def test_spinning_next_to_a_wall_is_refused_when_the_corners_would_hit():
    gap = 0.005  # m between the robot's left side and the top wall
    y = TOP_FACE - HALF_W - gap
    near = stage_at(2.0, y, 0.0)
    trace = push(near, 0.0, math.radians(45), 10)
    assert all(stalled for _, stalled in trace[1:])
    assert all(p[:2] == (2.0, y) for p, _ in trace)  # a spin never moves the centre
    # the corners, 0.2555 m ahead and behind the centre, hit after about gap / 0.2555 rad
    assert abs(trace[-1][0][2]) < 2 * gap / HALF_L
    free = stage_at(2.0, 2.0, 0.0)
    push(free, 0.0, math.radians(45), 10)
    assert not free.stalled and free.pose[2] > 0.5  # the same spin in the open turns


@pytest.mark.parametrize(("x", "y", "yaw", "obstacles"), [
    (3.5, 2.0, 0.0, []),  # the 0.05 m goal board, through the doorway
    (3.5, 2.0, 20.0, []),  # the doorway jamb at an angle
    (1.0, 1.0, 10.0, [{"type": "box", "center": [3.5, 1.3], "size": [0.3, 0.8],
                       "yaw_deg": 45.0}]),  # a box corner first
    (1.0, 1.2, 0.0, [{"type": "cylinder", "center": [3.5, 1.0], "radius": 0.15}]),
])
def test_no_tunnelling_or_overlap_at_two_metres_per_second(x, y, yaw, obstacles):
    sim = stage_at(x, y, yaw, obstacles)
    trace = push(sim, 2.0, 0.0, 50)
    assert any(stalled for _, stalled in trace)
    assert sim.pose[0] < 8.0  # never through the goal board


def test_a_closed_doorway_stops_a_stage_robot_at_two_metres_per_second():
    sim = stage_at(3.5, 2.0, 0.0)
    while not sim.doorways_passed:
        sim.step(0.8, 0.0)
    for _ in range(60):
        sim.step(0.0, math.pi / 2)
        if abs(abs(sim.pose[2]) - math.pi) < 0.02:
            break
    trace = push(sim, 2.0, 0.0, 40)
    assert sim.stalled and min(p[0] for p, _ in trace) > 5.025 + HALF_L - 1e-9


def test_a_commanded_stop_against_a_wall_is_not_a_stall():
    sim = stage_at(2.0, 0.8, 0.0)
    push(sim, 1.0, 0.0, 40)
    assert sim.stalled
    push(sim, 0.0, 0.0, 2)
    assert not sim.stalled and sim.velocity == (0.0, 0.0)


def test_contact_model_is_a_declared_choice(tmp_path):
    assert SimParams.from_yaml().contact_model == "stage-2.0.1"  # the default in sim.yaml
    assert SimParams.profile("aria-p3dx").contact_model == "stage"
    assert set(contacts.MODELS) == set(CONTACT_MODELS)
    with pytest.raises(InputError, match=r"contact_model' = 'bullet' is not one of "
                                         + re.escape(", ".join(CONTACT_MODELS))):
        SimParams.from_yaml(contact_model="bullet")
