"""The stage-2.0.1 profile against values worked out by hand from Stage 2.0.1's source.

Blob finder (src/model_blobfinder.c): column s looks at heading + 30 - 0.75 s deg; a blob's
rows are those of a 0.6 m object at its centre column's range, 1 deg a row; area =
(right - left) x (bottom - top). Position model (src/model.c): one Euler step per 100 ms
update; a colliding move is redone in fifths and the last free fifth kept, stall set; a free
move clears stall; a zero command moves nothing and keeps it.
"""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from idiotypic_robot.paths import world_path
from idiotypic_robot.sim.contacts.stage201_exact import Stage201Contacts
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.sensors import blobfinder
from idiotypic_robot.sim.sensors.raycast import RayGeometry
from idiotypic_robot.sim.world.files import load_world
from idiotypic_robot.sim.world.model import Box, Pose

CYAN = 0x00FFFF


@pytest.fixture(scope="module")
def params() -> SimParams:
    p = SimParams.from_yaml()
    assert (p.contact_model, p.camera_model) == ("stage-2.0.1", "stage"), "the default profile"
    return p


def face(x: float, y: float, width: float, facing_deg: float) -> SimpleNamespace:
    return SimpleNamespace(position=(x, y), size=width, facing_deg=facing_deg)


def blobs_seen(params: SimParams, faces: list, cam=(0.0, 0.0, 0.0), rays=None):
    rays = rays if rays is not None else RayGeometry()
    hit, dist = blobfinder.column_hits(cam, params, rays, blobfinder.face_segments(faces))
    return [b for b, _ in blobfinder.blobs_from_columns(hit, dist, [CYAN] * len(faces), params)]


def test_column_angles_are_stages(params: SimParams):
    angles = np.degrees(blobfinder.column_angles(params))
    assert angles[0] == pytest.approx(30.0) and angles[1] == pytest.approx(29.25)
    assert angles[-1] == pytest.approx(-29.25)  # the fan is not symmetric, as in Stage


def test_largest_blob_at_two_metres(params: SimParams):
    """A line across the whole view 2 m ahead: every column sees it. Centre column 39 looks
    0.75 deg left, range 2 / cos(0.75 deg) = 2.00017 m; atan2(0.3, 2.00017) = 8.53 deg -> 8
    rows each way: top 22, bottom 38; area = (79 - 0) x (38 - 22) = 1264."""
    (blob,) = blobs_seen(params, [face(2.0, 0.0, 20.0, 180.0)])
    assert (blob.left, blob.right, blob.top, blob.bottom) == (0, 79, 22, 38)
    assert blob.area == 1264
    assert blob.range == pytest.approx(2.0 / math.cos(math.radians(0.75)), abs=1e-5)
    assert blob.y == 30.0


def test_small_marker_at_four_metres(params: SimParams):
    """A 0.25 m marker 4 m ahead spans +-1.79 deg: columns 38 (1.5 deg) to 42 (-1.5 deg);
    centre column 40 looks straight at it, 4 m; atan2(0.3, 4) = 4.29 deg -> 4 rows each way:
    top 26, bottom 34; area = (42 - 38) x (34 - 26) = 32: a small marker shows as a tall blob."""
    (blob,) = blobs_seen(params, [face(4.0, 0.0, 0.25, 180.0)])
    assert (blob.left, blob.right, blob.top, blob.bottom, blob.x) == (38, 42, 26, 34, 40.0)
    assert blob.area == 32
    assert blob.range == pytest.approx(4.0)


def test_one_column_blob_has_area_zero(params: SimParams):
    """0.01 m at 4 m covers one column (0.14 deg): right - left = 0, so the area is 0, and
    Stage still reports it (blob_min_area 0)."""
    (blob,) = blobs_seen(params, [face(4.0, 0.0, 0.01, 180.0)])
    assert blob.left == blob.right and blob.area == 0


def test_back_of_a_face_and_occlusion(params: SimParams):
    assert blobs_seen(params, [face(4.0, 0.0, 0.25, 0.0)]) == []  # seen from behind
    wall = RayGeometry()
    wall.add_polygon(((2.0, -1.0), (2.1, -1.0), (2.1, 1.0), (2.0, 1.0)))
    assert blobs_seen(params, [face(4.0, 0.0, 0.25, 180.0)], rays=wall) == []


def test_finish_range_bound(params: SimParams):
    """More than 1000 px needs bottom - top >= 13 (79 columns at most), i.e. 7 rows each way:
    atan2(0.3, r) >= 7 deg, r <= 0.3 / tan(7 deg) = 2.443 m."""
    assert blobfinder.max_finish_range(params, 1000) == pytest.approx(
        0.3 / math.tan(math.radians(7.0)))


def test_pioneer2dx_body(params: SimParams):
    """pioneer.inc's outline stretched to 0.44 x 0.33 m, drawn 0.04 m behind the centre."""
    xs = [x for x, _ in params.footprint]
    ys = [y for _, y in params.footprint]
    assert (min(xs), max(xs), min(ys), max(ys)) == pytest.approx((-0.26, 0.18, -0.165, 0.165))
    assert params.robot_radius == pytest.approx(math.hypot(0.26, 0.055))


def wall_ahead(params: SimParams, gap: float) -> Stage201Contacts:
    """A robot at the origin facing +x, its front (0.18 m ahead) `gap` from a wall's face."""
    world = load_world(world_path("maze.yaml"), params)
    face_x = 0.18 + gap
    world = replace(world, start=Pose(0.0, 0.0, 0.0), cylinders=(),
                    boxes=(Box((face_x + 0.5, 0.0), 1.0, 4.0, 0.0),), walls=world.walls[:0],
                    doorways=(), goal=replace(world.goal, line=((50.0, 50.0), (50.0, 51.0))))
    return Stage201Contacts(world, params)


def test_colliding_move_creeps_in_fifths(params: SimParams):
    """1 m/s for 0.1 s moves 0.1 m, but the wall is 0.05 m ahead: fifths of 0.02 m; the 3rd
    (0.06 m) would collide, so the 2nd (0.04 m) is kept, velocity zeroed, stall set."""
    base = wall_ahead(params, 0.05)
    assert base.step(1.0, 0.0) is True
    assert base.pose[0] == pytest.approx(0.04)
    assert base.velocity == (0.0, 0.0)
    assert base.step(1.0, 0.0) is True  # still pushing: stays within a fifth of the wall
    assert base.pose[0] == pytest.approx(0.04)


def test_stall_clears_on_a_free_move_not_on_a_zero_command(params: SimParams):
    base = wall_ahead(params, 0.05)
    base.step(1.0, 0.0)
    assert base.step(0.0, 0.0) is True  # nothing moves: the flag keeps its value
    assert base.step(-0.5, 0.0) is False  # a collision-free command clears it
    assert base.pose[0] == pytest.approx(0.04 - 0.05)
    assert base.velocity == (-0.5, 0.0)


def test_commands_run_unclamped_with_euler_steps(params: SimParams):
    """No clamp, no ramp: 3 m/s and 4 rad/s take effect at once; translation uses the heading
    from before the step."""
    base = wall_ahead(params, 50.0)
    base.step(3.0, 4.0)
    x, y, a = base.pose
    assert (x, y, a) == pytest.approx((0.3, 0.0, 0.4))
    base.step(3.0, 4.0)
    assert base.pose == pytest.approx((0.3 + 0.3 * math.cos(0.4), 0.3 * math.sin(0.4), 0.8))
