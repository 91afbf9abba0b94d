"""sim/contacts/raster_kernels.c, compiled once per content and loaded with ctypes (as ray_native.py
does for the ray kernels: same compiler, flags and cache). `available()` is None when it
cannot be built; sim/contacts/raster.py then walks in Python (sim/contacts/raster_reference.py)."""

from __future__ import annotations

import ctypes
import math
import sys
from collections.abc import Sequence
from ctypes import c_double, c_int, c_int64, c_void_p
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from idiotypic_robot.sim.sensors import ray_native

if TYPE_CHECKING:
    from idiotypic_robot.sim.contacts.raster import Raster

SOURCE = Path(__file__).with_name("raster_kernels.c")


class _Grid(ctypes.Structure):
    _fields_ = [("occ", c_void_p), ("dist", c_void_p), ("nx", c_int64), ("ny", c_int64),
                ("i0", c_int64), ("j0", c_int64), ("res", c_double)]


class _Body(ctypes.Structure):
    _fields_ = [("fx", c_void_p), ("fy", c_void_p), ("n", c_int64), ("reach", c_double)]


SIGNATURES = {
    "rs_render_line": (c_int64, (c_void_p, c_double, c_double, c_double, c_double)),
    "rs_ranges": (None, (c_void_p, c_void_p, c_void_p, c_void_p, c_void_p, c_int64, c_void_p)),
    "rs_scan": (None, (c_void_p, c_double, c_double, c_double, c_double, c_int64, c_double,
                       c_void_p)),
    "rs_body_hits": (c_int, (c_void_p, c_void_p, c_double, c_double, c_double)),
    "rs_update": (None, (c_void_p, c_void_p, c_void_p)),
    "rs_distance": (None, (c_void_p,)),
}


@cache
def _library() -> ctypes.CDLL | None:
    from idiotypic_robot.sim.sensors.kernel_loading import settings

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
    """The wrappers sim/contacts/raster.py calls (one grid struct per Raster)."""

    def __init__(self, lib: ctypes.CDLL) -> None:
        self.lib = lib
        self._feet: dict[tuple, tuple[int, Any, np.ndarray, np.ndarray]] = {}
        self._buffers: dict[int, tuple[np.ndarray, list[int]]] = {}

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

    def ranges(self, h: Any, ox: Any, oy: Any, angles: Any, lim: Any) -> np.ndarray:
        """rs_ranges; the arguments broadcast to the shape of `angles` (copied into buffers
        kept per ray count: the sonars call this twice a period)."""
        angles = np.asarray(angles, dtype=np.float64)
        buf = self._buffers.get(angles.size)
        if buf is None:
            arrays = np.empty((5, angles.size))
            buf = self._buffers[angles.size] = (arrays, [_ptr(a) for a in arrays])
        arrays, ptrs = buf
        for k, a in enumerate((ox, oy, angles, lim)):
            arrays[k].reshape(angles.shape)[...] = a
        self.lib.rs_ranges(h[0], ptrs[0], ptrs[1], ptrs[2], ptrs[3], angles.size, ptrs[4])
        return arrays[4].reshape(angles.shape).copy()

    def body(self, foot: Sequence[tuple[float, float]]) -> Any:
        """The C body of an outline (kept per outline)."""
        key = tuple(foot)
        found = self._feet.get(key)
        if found is None:
            fx = np.array([p[0] for p in key], dtype=np.float64)
            fy = np.array([p[1] for p in key], dtype=np.float64)
            reach = max(math.hypot(x, y) for x, y in key)
            b = _Body(_ptr(fx), _ptr(fy), len(key), reach)
            found = self._feet[key] = (ctypes.addressof(b), b, fx, fy)
        return found[0]

    def body_hits(self, h: Any, foot: Sequence[tuple[float, float]], x: float, y: float,
                  a: float) -> bool:
        return bool(self.lib.rs_body_hits(h[0], self.body(foot), x, y, a))

    def step(self, h: Any, body: int, state: int) -> None:
        """rs_update on a state array's address (x, y, a, v, w, dt, max_creep, refused)."""
        self.lib.rs_update(h[0], body, state)


@cache
def available() -> Native | None:
    """The compiled walks, or None when they cannot be built (remembered for the process)."""
    lib = _library()
    return Native(lib) if lib is not None else None
