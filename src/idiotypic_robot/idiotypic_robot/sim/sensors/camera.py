"""Pinhole blob camera: square markers on walls -> Player-style blobs in an 80 x 60 image.

A marker is a vertical square (side `size`, centre at `height` above the floor) standing at
`position` with its face towards `facing`. It projects to a trapezoid with vertical sides; the
blob is the set of pixel centres inside it (so `area` is a pixel count, as Player's blobfinder
reports). Occlusion: `marker_samples` points across the marker are tested with rays from the
camera; the blob covers the visible part only. Pixel coordinates: column 0 is the left edge of
the image, row 0 the top; x and y are the mean pixel indices of the blob.
"""

from __future__ import annotations

import math

import numpy as np

from idiotypic_robot.core.sensing import Blob
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.sensors.raycast import RayGeometry, kernels

NEAR = 0.02  # m, nearest depth the camera images
OCCLUSION_SLACK_PX = 2  # see occluded_area_bound


def project_marker(marker, cam_x: float, cam_y: float, cam_yaw: float, params: SimParams,
                   geometry: RayGeometry | None) -> Blob | None:
    """The blob a marker makes in the image, or None if it is not seen.

    `marker` is any object with position, height, size, facing_deg and color_value (see
    sim.world.model.Marker). `geometry=None` skips the occlusion test.
    """
    return project_markers([marker], (cam_x, cam_y, cam_yaw), params, geometry)[0][0]


def project_markers(markers, cam: tuple[float, float, float], params: SimParams,
                    geometry: RayGeometry | None, extra_rays: tuple | None = None
                    ) -> tuple[list[Blob | None], np.ndarray | None]:
    """Blobs of several markers, with all occlusion rays cast in one batch.

    `extra_rays` (ox, oy, angles, max_range arrays) are cast in the same batch (the simulator
    adds its sonar rays) and their distances returned second.
    """
    cands = [_prepare(m, cam, params) for m in markers]
    live = [i for i, c in enumerate(cands) if c is not None]
    extra_hits = None
    spans = {i: (cands[i][0], cands[i][1]) for i in live}
    if geometry is not None and (live or extra_rays is not None):
        k = params.marker_samples
        cx, cy = cam[0], cam[1]
        # One row per live marker: lo, hi, p1 (x, y), p2 (x, y), face normal (x, y).
        table = np.array([(c[0], c[1], *c[2], *c[3], c[4], c[5]) for c in map(cands.__getitem__,
                          live)], dtype=float).reshape(-1, 8)
        lo, hi, p1x, p1y, p2x, p2y, nx, ny = table.T
        fr = _linspaces(lo, hi, k)  # row j: the sample fractions across marker j's face
        # Sample points slightly in front of the face: the wall carrying it never occludes.
        dx = (p1x[:, None] + fr * (p2x - p1x)[:, None] + (nx * 1e-3)[:, None] - cx).ravel()
        dy = (p1y[:, None] + fr * (p2y - p1y)[:, None] + (ny * 1e-3)[:, None] - cy).ravel()
        n_samples = dx.size
        oxs, oys = [np.full(n_samples, cx)], [np.full(n_samples, cy)]
        angs, lims = [np.arctan2(dy, dx)], [np.hypot(dx, dy)]
        n_extra = 0
        if extra_rays is not None:
            ex, ey, ea, el = extra_rays
            n_extra = len(ea)
            oxs.append(ex)
            oys.append(ey)
            angs.append(ea)
            lims.append(el)
        lim = np.concatenate(lims)
        hit = geometry.cast_rays(np.concatenate(oxs), np.concatenate(oys),
                                 np.concatenate(angs), lim)
        if n_extra:
            extra_hits = hit[len(hit) - n_extra:]
        visible = ~(hit[:n_samples] < lim[:n_samples] - 1e-6).reshape(-1, k)
        for j, i in enumerate(live):
            if not visible[j].any():
                spans[i] = None
                continue
            idx = np.flatnonzero(visible[j])
            a, b = cands[i][0], cands[i][1]
            step = (b - a) / (k - 1)
            spans[i] = (max(a, float(fr[j, idx[0]]) - step / 2.0),
                        min(b, float(fr[j, idx[-1]]) + step / 2.0))
    out: list[Blob | None] = [None] * len(markers)
    for i in live:
        if spans[i] is not None:
            out[i] = _rasterise(markers[i], cands[i], *spans[i], params)
    return out, extra_hits


def occluded_area_bound(marker, cam: tuple[float, float, float], params: SimParams
                        ) -> int | None:
    """An upper bound on the marker's blob area under any occlusion; None if it is not seen.

    Occlusion only narrows the visible span of the face, so its blob lies inside the
    unoccluded blob's bounding box; the bound widens that box by OCCLUSION_SLACK_PX on every
    side so that rounding (a pixel centre within 1e-12 px of a blob edge) cannot break it. When
    the unoccluded face covers no pixel the bound is the whole image.
    """
    cand = _prepare(marker, cam, params)
    if cand is None:
        return None  # the occluded projection starts from the same test
    width, height = params.camera_width, params.camera_height_px
    blob = _rasterise(marker, cand, cand[0], cand[1], params)
    if blob is None:
        return width * height
    pad = 2 * OCCLUSION_SLACK_PX
    return (min(width, blob.right - blob.left + 1 + pad)
            * min(height, blob.bottom - blob.top + 1 + pad))


def _linspaces(lo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """Row j is np.linspace(lo[j], hi[j], k), value for value (its per-row arithmetic)."""
    if k < 2:
        return np.array([np.linspace(a, b, k) for a, b in zip(lo, hi, strict=True)]
                        ).reshape(len(lo), k)
    delta = hi - lo
    i = np.arange(k, dtype=float)
    step = delta / (k - 1)
    y = i[None, :] * step[:, None]
    zero = step == 0  # linspace's path for a zero (denormal) step
    if zero.any():
        y[zero] = (i / (k - 1))[None, :] * delta[zero, None]
    y += lo[:, None]
    y[:, -1] = hi
    return y


def _prepare(marker, cam: tuple[float, float, float], params: SimParams):
    """Cheap geometric tests; the marker face's end points in the camera frame, or None."""
    cam_x, cam_y, cam_yaw = cam
    mx, my = marker.position
    phi = math.radians(marker.facing_deg)
    nx, ny = math.cos(phi), math.sin(phi)
    # Only the front face is coloured.
    if nx * (cam_x - mx) + ny * (cam_y - my) <= 0.0:
        return None
    rng = math.hypot(mx - cam_x, my - cam_y)
    if rng > params.camera_range_max:
        return None
    half = marker.size / 2.0
    # End points across the marker's face, from its left edge (seen from the front) to its right.
    tx, ty = -ny, nx
    p1 = (mx - tx * half, my - ty * half)
    p2 = (mx + tx * half, my + ty * half)
    c, s = math.cos(cam_yaw), math.sin(cam_yaw)
    d1x, d1y = p1[0] - cam_x, p1[1] - cam_y
    d2x, d2y = p2[0] - cam_x, p2[1] - cam_y
    f1, l1 = c * d1x + s * d1y, -s * d1x + c * d1y  # forward, left
    f2, l2 = c * d2x + s * d2y, -s * d2x + c * d2y
    if f1 <= NEAR and f2 <= NEAR:
        return None
    lo, hi = 0.0, 1.0  # fraction of the face between p1 and p2 in front of the camera
    if f1 < NEAR:
        lo = (NEAR - f1) / (f2 - f1)
    elif f2 < NEAR:
        hi = (NEAR - f1) / (f2 - f1)
    focal = params.focal_px
    cu = params.camera_width / 2.0
    ua = _column(f1 + lo * (f2 - f1), l1 + lo * (l2 - l1), cu, focal)
    ub = _column(f1 + hi * (f2 - f1), l1 + hi * (l2 - l1), cu, focal)
    if max(ua, ub) < 0.0 or min(ua, ub) > params.camera_width:
        return None  # wholly outside the horizontal field of view
    return (lo, hi, p1, p2, nx, ny, f1, l1, f2, l2, rng)


def _rasterise(marker, cand, lo: float, hi: float, params: SimParams) -> Blob | None:
    """Count the pixel centres inside the projected part [lo, hi] of the marker face."""
    f1, l1, f2, l2, rng = cand[6:]
    focal = params.focal_px
    width, height = params.camera_width, params.camera_height_px
    cu = width / 2.0
    half = marker.size / 2.0
    fa, la = f1 + lo * (f2 - f1), l1 + lo * (l2 - l1)
    fb, lb = f1 + hi * (f2 - f1), l1 + hi * (l2 - l1)
    ua, ub = _column(fa, la, cu, focal), _column(fb, lb, cu, focal)
    wa, wb = 1.0 / fa, 1.0 / fb  # inverse depth is linear in image column
    if ua > ub:
        ua, ub, wa, wb = ub, ua, wb, wa
    c0 = max(0, math.ceil(ua - 0.5))
    c1 = min(width - 1, math.floor(ub - 0.5))
    if c1 < c0:
        return None
    cv = height / 2.0
    top_h = marker.height + half - params.camera_z
    bot_h = marker.height - half - params.camera_z
    area, sum_x, sum_y, left, right, top, bottom = kernels().pixel_columns(
        c0, c1, ua, ub - ua, wa, wb, cv, focal * top_h, focal * bot_h, height)
    if area < max(1, params.blob_min_area):
        return None
    # float32 like the blob finder's message fields, so a BlobArray carries them exactly
    x = float(np.float32(sum_x / area))
    y = float(np.float32(sum_y / area))
    return Blob(color=marker.color_value, area=area, x=x, y=y, left=left, right=right,
                top=top, bottom=bottom, range=float(np.float32(rng)))


def _column(forward: float, left: float, cu: float, focal: float) -> float:
    return cu - focal * left / forward


def max_finish_distance(marker, params: SimParams, area: float) -> float:
    """Robot-centre distance beyond which the marker's blob cannot exceed `area` px.

    Head-on at camera distance d the face spans focal*size/d pixels each way; pixel counting can
    add at most one row and one column, hence the -1.
    """
    root = math.sqrt(max(area, 4.0)) - 1.0
    return params.focal_px * marker.size / root + abs(params.camera_x) + 1e-6
