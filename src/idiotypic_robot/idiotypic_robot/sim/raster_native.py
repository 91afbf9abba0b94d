"""sim/raster_kernels.c, compiled once per content and loaded with ctypes (as ray_native.py
does for the ray kernels: same compiler, flags and cache). `available()` is None when it
cannot be built; sim/raster.py then walks in Python (sim/raster_reference.py)."""

from __future__ import annotations

import ctypes
import sys
from collections.abc import Sequence
from ctypes import POINTER, c_double, c_int, c_int64, c_void_p
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from idiotypic_robot.sim import ray_native

if TYPE_CHECKING:
    from idiotypic_robot.sim.raster import Raster

SOURCE = Path(__file__).with_name("raster_kernels.c")
_D = POINTER(c_double)


class _Grid(ctypes.Structure):
    _fields_ = [("occ", c_void_p), ("dist", c_void_p), ("nx", c_int64), ("ny", c_int64),
                ("i0", c_int64), ("j0", c_int64), ("res", c_double)]


SIGNATURES = {
    "rs_render_line": (c_int64, (c_void_p, c_double, c_double, c_double, c_double)),
    "rs_ranges": (None, (c_void_p, c_void_p, c_void_p, c_void_p, c_void_p, c_int64, c_void_p)),
    "rs_scan": (None, (c_void_p, c_double, c_double, c_double, c_double, c_int64, c_double,
                       c_void_p)),
    "rs_body_hits": (c_int, (c_void_p, c_void_p, c_void_p, c_int64, c_double, c_double,
                             c_double)),
    "rs_update": (c_int, (c_void_p, c_void_p, c_void_p, c_int64, c_void_p, c_double, c_double,
                          c_double, c_int64)),
    "rs_distance": (None, (c_void_p,)),
}


@cache
def _library() -> ctypes.CDLL | None:
    from idiotypic_robot.sim.kernel_loading import settings

    config = settings()
    try:
        source = SOURCE.read_bytes()
    except OSError:
        return None
    compiler, flags = config["compiler"], tuple(config["cflags"])
    path = ray_native.library_path(ray_native.library_key(b"raster\0" + source, compiler, flags))
    try:
        lib = ctypes.CDLL(str(path))
    except OSError:
        try:
            lib = ray_native._compile_and_load(compiler, flags, path, SOURCE)
        except ImportError as exc:
            print(f"raster kernels unavailable ({exc}); walking the raster in Python",
                  file=sys.stderr)
            return None
    for name, (result, args) in SIGNATURES.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = result, args
    return lib


def _ptr(a: np.ndarray) -> int:
    return a.ctypes.data


class Native:
    """The wrappers sim/raster.py calls (one grid struct per Raster)."""

    def __init__(self, lib: ctypes.CDLL) -> None:
        self.lib = lib
        self._feet: dict[tuple, tuple[np.ndarray, np.ndarray, int, int]] = {}
        self._pose = np.zeros(3)
        self._pose_p = _ptr(self._pose)

    def grid(self, r: Raster) -> Any:
        g = _Grid(_ptr(r.occ), _ptr(r.dist), r.nx, r.ny, r.i0, r.j0, r.res)
        g.keep = (r.occ, r.dist)  # the struct points into these arrays
        return ctypes.byref(g), g

    def render_line(self, h: Any, x1: float, y1: float, x2: float, y2: float) -> None:
        self.lib.rs_render_line(h[0], x1, y1, x2, y2)

    def distance(self, h: Any) -> None:
        self.lib.rs_distance(h[0])

    def scan(self, h: Any, ox: float, oy: float, start: float, step: float, count: int,
             max_range: float) -> np.ndarray:
        out = np.empty(count)
        self.lib.rs_scan(h[0], ox, oy, start, step, count, max_range, _ptr(out))
        return out

    def ranges(self, h: Any, ox: np.ndarray, oy: np.ndarray, angles: np.ndarray,
               lim: np.ndarray) -> np.ndarray:
        arrays = [np.ascontiguousarray(a, dtype=np.float64).ravel() for a in (ox, oy, angles, lim)]
        out = np.empty(arrays[2].size)
        self.lib.rs_ranges(h[0], *(_ptr(a) for a in arrays), out.size, _ptr(out))
        return out.reshape(angles.shape)

    def _foot(self, foot: Sequence[tuple[float, float]]) -> tuple[int, int, int]:
        key = tuple(foot)
        found = self._feet.get(key)
        if found is None:
            fx = np.array([p[0] for p in key], dtype=np.float64)
            fy = np.array([p[1] for p in key], dtype=np.float64)
            found = self._feet[key] = (fx, fy, _ptr(fx), _ptr(fy))
        return found[2], found[3], len(key)

    def body_hits(self, h: Any, foot: Sequence[tuple[float, float]], x: float, y: float,
                  a: float) -> bool:
        px, py, n = self._foot(foot)
        return bool(self.lib.rs_body_hits(h[0], px, py, n, x, y, a))

    def update(self, h: Any, foot: Sequence[tuple[float, float]],
               pose: tuple[float, float, float], v: float, w: float, dt: float,
               max_creep: int) -> tuple[tuple[float, float, float], bool]:
        px, py, n = self._foot(foot)
        p = self._pose
        p[0], p[1], p[2] = pose
        refused = self.lib.rs_update(h[0], px, py, n, self._pose_p, v, w, dt, max_creep)
        return (float(p[0]), float(p[1]), float(p[2])), bool(refused)


@cache
def available() -> Native | None:
    """The compiled walks, or None when they cannot be built (remembered for the process)."""
    lib = _library()
    return Native(lib) if lib is not None else None
