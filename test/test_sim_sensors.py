"""Laser, sonar and blob camera against analytic values; occlusion; fast scan == reference."""

import itertools
import math

import numpy as np
import pymunk
import pytest
from test_sim_physics import drive, sim_at
from test_sim_world import ARIA as PARAMS

from idiotypic_robot.paths import world_path
from idiotypic_robot.sim import Simulator, load_world
from idiotypic_robot.sim.world.model import build_ray_geometry, clearance, static_polygons

EXACT = {"laser_noise_std": 0.0}


def test_laser_facing_a_wall_matches_geometry():
    sim = sim_at(2.5, 2.0, 90.0, **EXACT)  # facing +y: the top wall's face is at y = 3.9
    f = sim.sense()
    assert f.ranges.shape == (361,)
    assert f.range_max == 8.0
    angles = np.linspace(-math.pi / 2, math.pi / 2, 361)
    front = np.abs(angles) <= math.radians(30)
    assert np.allclose(f.ranges[front], 1.9 / np.cos(angles[front]), atol=1e-9)
    assert f.ranges[180] == pytest.approx(1.9)
    # index 0 is the right-hand beam (REP-103): east, through the doorway to the goal board
    assert f.ranges[0] == pytest.approx(7.975 - 2.5)
    # the last beam is the left-hand one: west wall face at x = 0.1
    assert f.ranges[360] == pytest.approx(2.4)


def test_no_return_is_inf_and_noise_is_bounded():
    sim = sim_at(2.5, 2.0, 90.0, laser_range_max=1.0, laser_noise_std=0.0)
    assert np.isinf(sim.sense().ranges).all()
    noisy = sim_at(2.5, 2.0, 90.0, laser_noise_std=0.01).sense().ranges
    exact = sim_at(2.5, 2.0, 90.0, **EXACT).sense().ranges
    diff = noisy - exact
    assert 0.005 < diff.std() < 0.015
    assert np.abs(diff).max() < 0.06
    assert np.isfinite(noisy).all()


def test_rear_sonars_match_geometry():
    sim = sim_at(2.5, 1.0, 0.0, **EXACT)  # facing +x; bottom wall face y=0.1, west face x=0.1
    rear = sim.sense().rear
    assert rear.shape == (8,)
    assert rear[0] == pytest.approx(1.0 - 0.136 - 0.1)  # heading -90 deg: straight down
    assert rear[7] == pytest.approx(3.9 - 1.0 - 0.136)  # heading +90 deg: straight up
    assert rear[3] == pytest.approx(2.5 - 0.255 - 0.1)  # heading -170: the cone's 180 deg ray
    assert rear[4] == pytest.approx(2.5 - 0.255 - 0.1)
    assert sim.sense().sonar_max == 5.0
    far = sim_at(2.5, 0.6, 0.0, sonar_range_max=0.4, **EXACT).sense().rear
    assert far[0] == pytest.approx(0.6 - 0.136 - 0.1)
    assert np.isinf(far[1:]).all()


def door_blob(sim):
    """The doorway marker's blob (the goal marker in room B is seen through the gap too)."""
    near = [b for b in sim.sense().blobs if b.range < 5.0]
    return near[0] if near else None


def test_blob_seen_and_grows_as_the_robot_approaches():
    sim = sim_at(1.0, 2.0, 0.0, **EXACT)  # facing the doorway marker at (4.915, 2, h 0.8)
    blobs = sim.sense().blobs
    assert len(blobs) == 2 and blobs[0].area >= blobs[1].area  # largest first
    blob = door_blob(sim)
    assert blob.color == 0x00FFFF
    assert blob.x == pytest.approx(39.5, abs=0.6)  # straight ahead
    assert blob.y < 30  # above the camera
    assert blob.left <= blob.x <= blob.right and blob.top <= blob.y <= blob.bottom
    assert blob.range == pytest.approx(4.915 - 1.0 - PARAMS.camera_x)
    areas = [blob.area]
    while sim.pose[0] < 3.0:
        drive(sim, 0.5, 0.0, 3)
        areas.append(door_blob(sim).area)
    assert len(areas) >= 8
    # pixel counts are whole numbers: never shrinking, and growing overall
    assert all(b >= a for a, b in itertools.pairwise(areas)), areas
    assert areas[-1] > 2 * areas[0] and len(set(areas)) >= 4, areas
    # the doorway marker hangs above the camera: close in, it is cut by the image's top edge
    while door_blob(sim).range > 0.9:
        drive(sim, 0.3, 0.0, 1)
    close = door_blob(sim)
    assert close.top == 0 and close.bottom < 29


def test_blob_turns_with_the_robot():
    left = door_blob(sim_at(1.0, 2.0, -15.0, **EXACT))
    right = door_blob(sim_at(1.0, 2.0, 15.0, **EXACT))
    # turned right (yaw -15), the marker appears left of centre, and vice versa
    assert left.x < 39.5 < right.x
    assert sim_at(1.0, 2.0, 90.0, **EXACT).sense().blobs == ()  # out of the field of view


def test_blob_occlusion():
    crate = {"type": "box", "center": [3.0, 2.0], "size": [0.3, 0.3], "yaw_deg": 0.0}
    assert sim_at(1.0, 2.0, 0.0).sense().blobs
    assert door_blob(sim_at(1.0, 2.0, 0.0, obstacles=[crate])) is None
    # a thin post hides part of the marker: smaller, still seen
    post = {"type": "cylinder", "center": [3.0, 2.07], "radius": 0.03}
    whole = door_blob(sim_at(1.0, 2.0, 0.0))
    part = door_blob(sim_at(1.0, 2.0, 0.0, obstacles=[post]))
    assert 0 < part.area < whole.area
    # the goal marker in room B, seen through the doorway but not through the wall
    sim = sim_at(1.0, 2.0, 0.0)
    assert any(b.range > 6 for b in sim.sense().blobs)
    yaw = math.degrees(math.atan2(2.0 - 3.5, 7.97 - 1.0))
    sim = sim_at(1.0, 3.5, yaw)
    assert all(b.range < 6 for b in sim.sense().blobs)


def test_goal_area_and_passed_markers():
    sim = sim_at(3.5, 2.0, 0.0, **EXACT)
    assert sim.goal_area() == 0  # too far away to matter
    for _ in range(100):
        sim.step(0.5, 0.0)
        if sim.doorways_passed:
            break
    # the passed doorway's marker faces the room behind: never reported again
    assert all(b.range > 1.0 for b in sim.sense().blobs)
    assert len(sim.sense().blobs) == 1


def test_fast_scan_matches_reference_and_pymunk():
    world = load_world(world_path("maze.yaml"), PARAMS)
    rays = build_ray_geometry(world, 2)
    space = pymunk.Space()
    for poly in static_polygons(world):
        space.add(pymunk.Poly(space.static_body, poly))
    for cyl in world.cylinders:
        space.add(pymunk.Circle(space.static_body, cyl.radius, cyl.center))
    from idiotypic_robot.sim.world.model import blocking_polygon
    for i in range(2):
        space.add(pymunk.Poly(space.static_body, blocking_polygon(world, i)))
    rng = np.random.default_rng(1)
    rel = np.linspace(-math.pi / 2, math.pi / 2, 361)
    done = 0
    while done < 40:
        x, y = rng.uniform(0.3, 17.7), rng.uniform(0.3, 11.7)
        if clearance(world, np.array([x]), np.array([y]), 2)[0] < 0.3:
            continue
        yaw = rng.uniform(-math.pi, math.pi)
        fast = rays.scan(x, y, yaw - math.pi / 2, math.pi / 360, 361, 8.0)
        ref = rays.cast_fan(x, y, yaw + rel, 8.0)
        assert np.array_equal(np.isinf(fast), np.isinf(ref))
        assert np.allclose(fast[np.isfinite(fast)], ref[np.isfinite(ref)], atol=1e-9)
        for k in range(0, 361, 24):
            a = yaw + rel[k]
            hit = space.segment_query_first((x, y), (x + 8 * math.cos(a), y + 8 * math.sin(a)),
                                            0.0, pymunk.ShapeFilter())
            want = math.inf if hit is None else hit.alpha * 8.0
            assert fast[k] == pytest.approx(want, abs=1e-6)
        done += 1


def test_sensor_frame_fields():
    world = load_world(world_path("maze.yaml"), PARAMS)
    sim = Simulator(world, PARAMS, seed=0)
    f = sim.sense()
    assert (f.image_width, f.image_height) == (80, 60)
    start = world.start
    assert f.pose == sim.pose == pytest.approx((start.x, start.y, math.radians(start.yaw_deg)))
    assert not f.stalled and sim.room == "A" and sim.doorways_passed == 0
    assert not f.ranges.flags.writeable
