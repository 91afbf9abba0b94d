"""Stage 2.0.1's blob finder (sim.yaml `camera_model: stage`).

Stage's blobfinder casts one ray per image column across the camera's field of view (column s
at heading + fov/2 - s fov/width, column 0 the left edge) and keeps the colour of what each ray
hits first. Adjacent columns of one colour make a blob. A blob's
height does not come from the object: it is drawn for a fixed-height object
(`blob_object_height`, 0.6 m in Stage) at the blob's range, half-height in rows
int(atan2(h / 2, range) / (fov / image height)), clipped to the image. Its area is
(right - left) x (bottom - top), so a blob one column wide has area 0, and a large area is only
possible close by.

Here the coloured things are the world's marker faces (doorway markers and the goal line),
each a segment seen from its front side only; walls, obstacles and closed doorways occlude
them. Column 0 is the left edge of the image (Player's convention).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache

import numpy as np

from idiotypic_robot.core.sensing import Blob
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.sensors.raycast import RayGeometry, kernels

FACE_EPS = 1e-3  # m: a face is seen when nearer than the solid hit plus this (its own board)


def column_angles(params: SimParams) -> np.ndarray:
    """Bearing of each image column's ray relative to the heading (+ = left), column 0 first."""
    return _column_angles(params.camera_width, params.camera_fov_deg)


def _column_angles(w: int, fov_deg: float) -> np.ndarray:
    fov = math.radians(fov_deg)
    return fov / 2.0 - fov / w * np.arange(w)


@cache
def _columns(w: int, fov_deg: float) -> tuple[np.ndarray, float, float]:
    """column_angles (read-only), the step between columns and the rightmost bearing."""
    angles = _column_angles(w, fov_deg)
    angles.flags.writeable = False
    step = angles[0] - angles[1] if w > 1 else 0.0
    return angles, step, angles[-1]


def face_segments(faces: Sequence) -> np.ndarray:
    """Rows (x1, y1, x2, y2, nx, ny) of each face: its end points and front normal.

    `faces` are objects with `position`, `size` (face width) and `facing_deg`, such as
    sim.world.model.Marker; the goal line is given as one such face spanning the line."""
    rows = []
    for f in faces:
        phi = math.radians(f.facing_deg)
        nx, ny = math.cos(phi), math.sin(phi)
        half = f.size / 2.0
        mx, my = f.position
        rows.append((mx + ny * half, my - nx * half, mx - ny * half, my + nx * half, nx, ny))
    return np.array(rows, dtype=float).reshape(-1, 6)


def column_hits(cam: tuple[float, float, float], params: SimParams, rays: RayGeometry,
                faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(index of the face each column sees, -1 for none; its range in m) for one image."""
    cx, cy, yaw = cam
    angles, step, rightmost = _columns(params.camera_width, params.camera_fov_deg)
    w = len(angles)
    rng_max = params.camera_range_max
    # The solid world along each column (scan goes counter-clockwise: right to left); a scan's
    # ranges are finite or +inf.
    solid = rays.scan(cx, cy, yaw + rightmost, step, w, rng_max)[::-1].copy()  # contiguous
    heading = yaw + angles
    return kernels().face_columns(faces, cx, cy, math.cos(yaw), math.sin(yaw), np.cos(heading),
                                  np.sin(heading), solid, rng_max, FACE_EPS)


def blobs_from_columns(face: np.ndarray, dist: np.ndarray, colors: Sequence[int],
                       params: SimParams) -> list[tuple[Blob, frozenset[int]]]:
    """Blobs of the columns as Stage 2.0.1 groups them, each with the faces it covers.

    Stage's run rule: a blob goes on while this column or the next has its colour, so a gap of
    one column (of anything) is bridged and the blob's right edge is the last column of its
    colour; the column after a blob is skipped. The range is that of the blob's centre column
    (int division), or of its left column when the centre saw no colour. The rows are those of
    a blob_object_height object at that range, camera_fov_deg / camera_height_px per row,
    clipped to the image; y is the middle row; area = (right - left) x (bottom - top).
    """
    height = params.camera_height_px
    mid = height // 2
    rad_per_row = math.radians(params.camera_fov_deg) / height
    seen = face.tolist()
    if max(seen, default=-1) < 0:
        return []  # no colour in any column: no blob
    col = [colors[f] if f >= 0 else -1 for f in seen]
    w = len(col)
    out: list[tuple[Blob, frozenset[int]]] = []
    s = 0
    while s < w:
        c = col[s]
        if c < 0:
            s += 1
            continue
        left = s
        while (s < w and col[s] == c) or (s + 1 < w and col[s + 1] == c):
            s += 1
        right = s - 1
        centre = left + (right - left) // 2
        r = float(dist[centre]) if face[centre] >= 0 else float(dist[left])
        half = int(math.atan2(params.blob_object_height / 2.0, r) / rad_per_row)
        top, bottom = max(0, mid - half), min(height - 1, mid + half)
        area = (right - left) * (bottom - top)
        faces = frozenset(int(f) for f in face[left:right + 1].tolist() if f >= 0)
        blob = Blob(color=c, area=area, x=float(centre), y=float(mid), left=left, right=right,
                    top=top, bottom=bottom, range=float(np.float32(r)))
        if area >= params.blob_min_area:
            out.append((blob, faces))
        s += 1  # Stage's loop steps past the column after the blob
    return out


def max_finish_range(params: SimParams, area: float) -> float:
    """Range (m) beyond which no blob can exceed `area` px: the widest blob spans
    camera_width - 1 columns, so it needs more than area / that rows, and its rows shrink with
    range."""
    height = params.camera_height_px
    cols = max(1, params.camera_width - 1)
    rows = math.floor(area / cols) + 1  # fewest rows (bottom - top) that can exceed `area`
    if rows > height - 1:
        return 0.0
    half = math.ceil(rows / 2.0)  # bottom - top = 2 x half-height before clipping
    deg_per_row = params.camera_fov_deg / height
    return params.blob_object_height / 2.0 / math.tan(math.radians(half * deg_per_row))
