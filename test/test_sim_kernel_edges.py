"""The fast ray kernels (C, numba) against the numpy reference on edge cases, bit for bit.

Beside the random poses of test_sim_kernels.py: empty geometries, origins on vertices, on edges
and inside shapes, beams along edges, fans across the -pi/pi seam, ranges that reach nothing,
one ray or none, NaN faces (passed doorways), rays parallel to a face, and the blob finder's
face columns at random. One difference, between numba and the reference too: the sign of a
zero distance from a polygon's corner (same_but_zero_signs). A kernel set that cannot be
loaded here skips.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from idiotypic_robot.sim.sensors import ray_reference, raycast
from idiotypic_robot.sim.sensors.raycast import RayGeometry


def _kernels(name: str):
    try:
        return pytest.param(raycast.load_kernels(name), id=name)
    except ImportError as exc:
        return pytest.param(None, id=name, marks=pytest.mark.skip(reason=f"{name}: {exc}"))


FAST = [_kernels(name) for name in ("c", "numba")]
SQUARE = ((1.0, -1.0), (2.0, -1.0), (2.0, 1.0), (1.0, 1.0))


def _shapes() -> dict[str, RayGeometry]:
    empty = RayGeometry()
    walls = RayGeometry()
    walls.add_polygon(SQUARE)
    walls.add_polygon(((-3.0, -3.0), (-2.0, -3.0), (-2.0, 3.0), (-3.0, 3.0)))
    discs = RayGeometry()
    discs.add_circle((0.0, 2.0), 0.5)
    discs.add_circle((-1.5, -1.5), 0.25)
    both = RayGeometry()
    both.add_polygon(SQUARE)
    both.add_circle((0.0, 2.0), 0.5)
    both.add_circle((0.0, -2.0), 1e-9)  # a point-like circle
    return {"empty": empty, "walls": walls, "discs": discs, "both": both}


SHAPES = _shapes()
ORIGINS = [
    (0.0, 0.0), (1.0, -1.0), (1.0, 0.0), (1.5, 0.0),  # free, vertex, on an edge, inside
    (0.0, 1.5), (0.0, 2.0), (3.0, 1.0), (-2.5, 0.0), (0.0, -2.0),  # on/in circles, behind
]
STARTS = [0.0, -math.pi / 2.0, math.pi - 0.01, -math.pi, math.pi, 3.0 * math.pi,
          math.atan2(1.0, 1.0) - 0.5]


VERTEX = (1.0, -1.0)  # a corner of SQUARE


def same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def same_but_zero_signs(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit-identical except that a hit at distance 0 may be +0.0 in one and -0.0 in the other.

    A ray cast from a polygon's corner meets both of the corner's edges at distance 0, one as
    +0.0, the other as -0.0; the kernels keep the first edge's (strict <), the reference's
    numpy min over the edges returns whichever its reduction order gives. Only there."""
    return (a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
            and same(np.where(a == 0.0, 0.0, a), np.where(b == 0.0, 0.0, b)))


@pytest.mark.parametrize("fast", FAST)
@pytest.mark.parametrize("shape", SHAPES)
def test_scan_edge_cases(fast, shape: str) -> None:
    g = SHAPES[shape]
    for ox, oy in ORIGINS:
        for start in STARTS:
            for step, count in ((math.pi / 360.0, 361), (0.01, 80), (0.25, 2), (0.5, 7)):
                for rmax in (8.0, 1.0, 1e-6, 0.0):
                    args = (ox, oy, start, step, count, rmax)
                    assert same(fast.scan(g, *args), ray_reference.scan(g, *args)), args


@pytest.mark.parametrize("fast", FAST)
def test_scan_beams_along_edges_and_through_vertices(fast) -> None:
    """Beams aimed exactly at corners and along the square's edge lines."""
    g = SHAPES["both"]
    for ox, oy in ((0.0, -1.0), (0.0, 1.0), (3.0, -1.0), (0.5, 0.5)):
        for cx, cy in (*SQUARE, (0.0, 2.0)):
            aim = math.atan2(cy - oy, cx - ox)
            for count, step in ((3, 0.1), (181, math.pi / 180.0)):
                start = aim - (count - 1) * step / 2.0
                args = (ox, oy, start, step, count, 10.0)
                assert same(fast.scan(g, *args), ray_reference.scan(g, *args)), args


@pytest.mark.parametrize("fast", FAST)
@pytest.mark.parametrize("shape", SHAPES)
def test_cast_rays_edge_cases(fast, shape: str) -> None:
    g = SHAPES[shape]
    rng = np.random.default_rng(3)
    for ox, oy in ORIGINS:
        for n in (0, 1, 2, 9):
            angles = rng.uniform(-4.0, 4.0, n)
            if n:
                angles[0] = 0.0  # along the x axis: parallel to two of the square's edges
            xs, ys = np.full(n, ox), np.full(n, oy)
            spread_x = xs + rng.normal(0.0, 0.3, n)
            for lim in (5.0, 0.0, rng.uniform(0.0, 3.0, n), np.inf):
                for cull in (True, False) if n else (False,):  # no rays: no bounding box
                    for a, b in ((xs, ys), (spread_x, ys)):
                        got = fast.cast_rays(g, a, b, angles, lim, cull)
                        ref = ray_reference.cast_rays(g, a, b, angles, lim, cull)
                        check = same_but_zero_signs if (ox, oy) == VERTEX else same
                        assert check(got, ref), (shape, ox, oy, n, cull)


@pytest.mark.parametrize("fast", FAST[:1])  # (numba would compile a variant per array kind)
def test_cast_rays_takes_any_array_it_is_given(fast) -> None:
    """The C wrapper: lists, read-only, strided and float32 inputs read as the reference
    reads them."""
    g = SHAPES["both"]
    ox = np.linspace(-0.5, 0.5, 12)
    oy = np.zeros(12)
    angles = np.linspace(-3.0, 3.0, 12)
    ref = ray_reference.cast_rays(g, ox, oy, angles, 6.0)
    frozen = ox.copy()
    frozen.flags.writeable = False
    assert same(fast.cast_rays(g, frozen, oy, angles, 6.0), ref)
    assert same(fast.cast_rays(g, list(ox), list(oy), list(angles), 6.0), ref)
    wide = np.repeat(ox, 2)[::2]  # strided view
    assert same(fast.cast_rays(g, wide, oy, angles, 6.0), ref)
    narrow = angles.astype(np.float32)
    assert same(fast.cast_rays(g, ox, oy, narrow, 6.0),
                ray_reference.cast_rays(g, ox, oy, narrow.astype(np.float64), 6.0))


def _faces(rng: np.random.Generator, n: int) -> np.ndarray:
    mid = rng.uniform(-4.0, 4.0, (n, 2))
    phi = rng.uniform(-math.pi, math.pi, n)
    half = rng.uniform(0.0, 1.0, n)
    nx, ny = np.cos(phi), np.sin(phi)
    faces = np.stack([mid[:, 0] + ny * half, mid[:, 1] - nx * half,
                      mid[:, 0] - ny * half, mid[:, 1] + nx * half, nx, ny], axis=1)
    faces[rng.random(n) < 0.2] = np.nan  # passed doorways' markers
    return faces


@pytest.mark.parametrize("fast", FAST)
def test_face_columns_are_identical(fast) -> None:
    rng = np.random.default_rng(17)
    width = 80
    bearing = 0.5 - 1.0 / width * np.arange(width)
    for k in range(1500):
        faces = _faces(rng, int(rng.integers(0, 8)))
        cx, cy, yaw = rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0), rng.uniform(-4.0, 4.0)
        heading = yaw + bearing
        solid = np.where(rng.random(width) < 0.3, np.inf, rng.uniform(0.0, 6.0, width))
        if k % 5 == 0 and len(faces):  # a column ray parallel to the first face
            heading[0] = math.atan2(faces[0, 3] - faces[0, 1], faces[0, 2] - faces[0, 0])
        args = (faces, cx, cy, math.cos(yaw), math.sin(yaw), np.cos(heading), np.sin(heading),
                solid, 5.0, 1e-3)
        got, ref = fast.face_columns(*args), ray_reference.face_columns(*args)
        assert same(got[0], ref[0].astype(np.int64)) and same(got[1], ref[1]), k


@pytest.mark.parametrize("fast", FAST)
def test_pixel_columns_edges(fast) -> None:
    """Faces wholly above or below the image, zero span, columns at the image's edges."""
    for c0, c1 in ((0, 0), (0, 79), (79, 79), (10, 12)):
        for ua, span in ((c0 - 0.5, 0.0), (c0 - 0.5, c1 - c0 + 1.0), (-3.0, 90.0)):
            for f_top, f_bottom in ((40.0, -40.0), (100.0, 90.0), (-90.0, -100.0), (0.0, 0.0)):
                for wa, wb in ((1.0, 1.0), (0.05, 40.0), (40.0, 0.05)):
                    args = (c0, c1, ua, span, wa, wb, 30.0, f_top, f_bottom, 60)
                    got, ref = fast.pixel_columns(*args), ray_reference.pixel_columns(*args)
                    assert got == ref and [type(v) for v in got] == [type(v) for v in ref], args
