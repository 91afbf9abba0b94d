"""Stage 2.0.1's occupancy raster (sim/contacts/raster.py, contact_model stage-2.0.1) against values
worked out by hand from its source (matrix.c stg_matrix_lines, raytrace.c itl_first_matching,
model.c stg_model_test_collision / stg_model_update_pose); the C walks against the Python
reference. Cells are 0.02 m; cell (i, j) spans [0.02 i, 0.02 (i + 1)) x [0.02 j, ...)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from idiotypic_robot.paths import world_path
from idiotypic_robot.sim.contacts import raster_reference as ref
from idiotypic_robot.sim.contacts.raster import Raster, world_raster
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.world.files import load_world

RES = 0.02
FOOT = SimParams.from_yaml().footprint  # pioneer2dx: lowest points at y = -0.165


def raster(python: bool = False) -> Raster:
    r = Raster((-1.0, -1.0, 3.0, 3.0), RES)
    if python:
        r._handle = None  # the reference walks
    return r


@pytest.fixture(params=["c", "python"])
def walks(request) -> bool:
    return request.param == "python"


def test_a_line_leaves_its_last_cell_to_the_next_edge():
    """Horizontal (0.005, 0.005) -> (0.095, 0.005): cells 0..3 are marked, then the point is
    at x = 0.08, under one cell (0.015 m) from the end, and the loop stops: cell 4 is not."""
    r = raster(python=True)
    cells = ref.render_line(r, 0.005, 0.005, 0.095, 0.005)
    assert cells == [(0, 0), (1, 0), (2, 0), (3, 0)]


def test_a_diagonal_line_is_walked_through_the_cells_it_crosses():
    """(0.01, 0.01) -> (0.05, 0.03), slope 0.5, c = 0.005. Cell (0, 0): the top edge y = 0.02
    is crossed at x = 0.03, outside it, so the right side x = 0.02, y = 0.015. Cell (1, 0):
    top crossed at x = 0.03, inside: (0.03, 0.02); 0.02 from the end in x: go on. Cell (1, 1):
    top at x = 0.07 outside, right side (0.04, 0.025), now within one cell of (0.05, 0.03) on
    both axes: stop. The end cell (2, 1) is left to the next edge."""
    r = raster(python=True)
    assert ref.render_line(r, 0.01, 0.01, 0.05, 0.03) == [(0, 0), (1, 0), (1, 1)]
    c = raster()
    c.add_polygon([(0.01, 0.01), (0.05, 0.03), (0.01, 0.03)])
    assert {(0, 0), (1, 0), (1, 1)} <= c.cells()


def test_an_edge_walk_tests_every_cell_to_its_end():
    """The collision walk (itl_first_matching, PointToPoint) of the same segment visits the
    end cell too: it goes on while the distance walked is below the segment's length."""
    r = raster(python=True)
    cells, found = ref.walk(r, 0.01, 0.01, math.atan2(0.02, 0.04), math.hypot(0.04, 0.02))
    assert found is None
    assert cells == [(0, 0), (1, 0), (1, 1), (2, 1)]


def wall_below(python: bool, face_y: float) -> Raster:
    """A wall whose top face is the line y = face_y, from x = -1 to 2.5."""
    r = raster(python)
    r.add_polygon([(-0.9, face_y - 0.2), (2.5, face_y - 0.2), (2.5, face_y), (-0.9, face_y)])
    return r


def test_a_laser_range_ends_at_a_cell_boundary(walks):
    """A wall face on x = 1.005 marks column 50 ([1.00, 1.02)); a ray from (0.5, 0.51) along
    +x enters that column at x = 1.00: range 0.5 m, not the 0.505 m of the exact line."""
    r = raster(walks)
    r.add_polygon([(1.005, 0.0), (1.2, 0.0), (1.2, 1.0), (1.005, 1.0)])
    assert (50, 25) in r.cells()
    assert r.scan(0.5, 0.51, 0.0, 0.0, 1, 8.0)[0] == pytest.approx(0.5, abs=1e-9)
    # back along -x from inside the box's far side: the face x = 1.2 marks column 60, entered
    # at its right edge x = 1.22 (a step left lands 1e-5 m past the edge)
    assert r.scan(2.0, 0.51, math.pi, 0.0, 1, 8.0)[0] == pytest.approx(0.78, abs=2e-5)


def test_a_body_flush_along_a_wall_drives_along_it_and_backs_away(walks):
    """Face y = 0.0199: the outline marks row 0 ([0, 0.02)). A body heading +x whose lowest
    edge is at y = 0.0202 (0.3 mm from the wall's line) lies in row 1: driving along the wall
    either way is free, and so is backing away from it after driving into it head-on."""
    r = wall_below(walks, 0.0199)
    y = 0.0202 + 0.165
    assert not r.body_hits(FOOT, 0.5, y, 0.0)
    pose = (0.5, y, 0.0)
    for v in (0.5, -0.5):
        for _ in range(10):
            pose, refused = r.update(FOOT, pose, v, 0.0, 0.1, 1000)
            assert not refused
        assert pose[1] == y and pose[2] == 0.0
    assert pose[0] == pytest.approx(0.5)
    # Head-on: heading -90 deg at 0.5 m/s from y = 0.4, steps of 0.05 m: 0.35, 0.30, 0.25
    # free; 0.20 (front face at y = 0.02) hits: the front-right chamfer edge (0.335, 0.0965)
    # -> (0.445, 0.02) leaves its last cell through that cell's bottom edge y = 0.02 just
    # short of its end, and the walk's 1e-5 m step down lands in row 0. Fifth-steps from 0.25:
    # 0.24, 0.23, 0.22, 0.21 free, 0.20 hits: the body stops at 0.21, 3 cm from the line.
    pose = (0.5, 0.4, -math.pi / 2.0)
    refused = False
    for _ in range(20):
        pose, refused = r.update(FOOT, pose, 0.5, 0.0, 0.1, 1000)
        if refused:
            break
    assert refused
    assert pose[1] == pytest.approx(0.21)
    before = pose[1]
    pose, refused = r.update(FOOT, pose, -0.5, 0.0, 0.1, 1000)
    assert not refused and pose[1] == pytest.approx(before + 0.05)


def test_a_body_1cm_from_a_wall_turns_2_degrees(walks):
    """Face y = -0.001 marks row -1 ([-0.02, 0)). A body heading +x with its lowest edge at
    y = 0.009 (1 cm from the line) turned 2 deg about its centre: its lowest point,
    (-0.183478, -0.165) turned, drops 0.183478 sin 2 + 0.165 (1 - cos 2) = 6.5 mm, to
    y = 0.0025, still in row 0: free either way. 10 deg drops it 3.3 cm: refused."""
    r = wall_below(walks, -0.001)
    y = 0.009 + 0.165
    for deg in (2.0, -2.0):
        pose, refused = r.update(FOOT, (0.5, y, 0.0), 0.0, math.radians(deg) / 0.1, 0.1, 1000)
        assert not refused and pose[2] == pytest.approx(math.radians(deg))
    pose, refused = r.update(FOOT, (0.5, y, 0.0), 0.0, math.radians(10.0) / 0.1, 0.1, 1000)
    assert refused and abs(pose[2]) < math.radians(10.0)


def test_a_circle_marks_the_cells_its_outline_crosses():
    """Radius 0.05 about (0.5, 0.5): (0.54, 0.5) lies in cell (27, 25), crossed; the centre
    cell (25, 25) is inside the outline, unmarked; (30, 25) starts at x = 0.60, outside."""
    r = raster()
    r.add_circle((0.5, 0.5), 0.05)
    cells = r.cells()
    assert (27, 25) in cells and (25, 25) not in cells and (30, 25) not in cells


def test_c_walks_match_the_reference_in_maze_world():
    """Random rays, scans and bodies all over Maze World: the Python fallback gives the C
    walks' ranges to the bit and the same body hits; Stage's literal walk (ref.ray) the same
    hits with ranges within 5 mm (it drifts 1e-5 m down at each downward cell crossing, which
    the C walk's jumps across free squares skip: at most 400 crossings in 8 m)."""
    world = load_world(world_path("maze.yaml"))
    c = world_raster(world)
    p = world_raster(world)
    p._handle, p._dirty = None, True
    assert np.array_equal(c.occ, p.occ)
    c._ready()
    p._ready()
    assert np.array_equal(c.dist, p.dist)
    rng = random.Random(4)
    x0, y0, x1, y1 = world.bounds
    gaps = []
    for k in range(400):
        x, y, a = rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi)
        rc, rp = c.scan(x, y, a, 0.0, 1, 8.0)[0], p.scan(x, y, a, 0.0, 1, 8.0)[0]
        assert rc == rp
        stage = ref.ray(p, x, y, a, 8.0)
        assert math.isinf(rc) == math.isinf(stage)
        if math.isfinite(rc):
            gaps.append(abs(rc - stage))
        assert c.body_hits(FOOT, x, y, a) == p.body_hits(FOOT, x, y, a)
        if k % 40 == 0:  # whole scans (bearings turned step by step) and sonar-like fans
            assert np.array_equal(c.scan(x, y, a, math.pi / 360, 361, 8.0),
                                  p.scan(x, y, a, math.pi / 360, 361, 8.0))
            ox, oy = x + np.linspace(-0.2, 0.2, 24), np.full(24, y)
            angles = a + np.linspace(-1.0, 1.0, 24)
            assert np.array_equal(c.cast_rays(ox, oy, angles, 5.0),
                                  p.cast_rays(ox, oy, angles, 5.0))
    assert max(gaps) < 0.005
