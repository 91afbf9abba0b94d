"""The C ray kernels (sim/sensors/ray_kernels.c): compiled once per content, loaded with ctypes.

`load()` compiles ray_kernels.c with the compiler and flags of config/kernels.yaml into a
shared library stored under the derived-data cache (sim/derived.py's `cache_dir()`, folder
`native/`), named by a hash of the source's bytes, the compiler, the flags and the platform:
any edit to the source or the flags compiles again, a later process just loads the file
(a few milliseconds). A cache that cannot be written compiles into a temporary folder. No
compiler, a failed compile or a missing source raises ImportError (sim/sensors/raycast.py then falls
back to the numba kernels, then numpy); the failure is remembered for the process.

The wrappers below are what RayGeometry and the camera call, with the argument lists of
sim/sensors/ray_kernels.py. arctan2, hypot, arcsin, cos, sin and the cull's mean are evaluated by
numpy exactly as there, so the results are the numpy reference's bit for bit
(test/test_sim_kernels.py). A call's arguments are packed into a struct (SCAN_ARGS...) and
passed by address: ctypes' conversion of each argument costs more than a kernel's work. A
geometry's arrays are described once (`_Space`, the C `struct space`, made again when the
geometry changes); its scratch arrays are reused by calls from the thread that made them.
"""

from __future__ import annotations

import ctypes
import hashlib
import math
import os
import struct
import sys
import threading
from ctypes import c_int64, c_void_p
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from idiotypic_robot.sim import derived
from idiotypic_robot.sim.sensors.raycast import TABLES_KEPT

if TYPE_CHECKING:
    from idiotypic_robot.sim.sensors.raycast import RayGeometry

SOURCE = Path(__file__).with_name("ray_kernels.c")
CACHE_KIND = "native"
LAYOUT_VERSION = 1  # the functions' signatures below; bump when one changes
COMPILE_TIMEOUT_S = 120.0

# The C structs, field for field (P: a pointer, q: int64_t, d: double; 8 bytes each, no padding)
SPACE = struct.Struct("@" + "P" * 7 + "qq" + "P" * 9 + "q")
SCAN_ARGS = struct.Struct("@" + "d" * 7 + "q" + "PPP")
CAST_ARGS = struct.Struct("@PPPPqPqqdddP")
FACE_ARGS = struct.Struct("@PqddddPPqPddPP")
PIXEL_ARGS = struct.Struct("@qqdddddddqP")
SIGNATURES = {  # name: (result, argument types): the structs' addresses
    "rk_scan_prepare": (c_int64, (c_void_p, c_void_p)),
    "rk_scan_beams": (None, (c_void_p, c_void_p)),
    "rk_cast_rays": (None, (c_void_p, c_void_p)),
    "rk_face_columns": (None, (c_void_p,)),
    "rk_pixel_columns": (None, (c_void_p,)),
}
_buffer = ctypes.c_char.from_buffer
_address = ctypes.addressof
_sum, _max = np.add.reduce, np.maximum.reduce  # what ndarray.mean() and .max() call


def library_key(source: bytes, compiler: str, flags: tuple[str, ...]) -> str:
    """The cache name of the library built from `source` with `compiler` and `flags`."""
    h = hashlib.sha256()
    h.update(f"ray kernels v{LAYOUT_VERSION}\0{sys.platform}\0{os.uname().machine}\0"
             f"{compiler}\0{chr(0).join(flags)}\0".encode())
    h.update(source)
    return h.hexdigest()


def library_path(key: str) -> Path:
    return derived.cache_dir() / CACHE_KIND / f"{key}.so"


@cache
def _loaded() -> ctypes.PyDLL | ImportError:
    """The library, or the reason it cannot be had (remembered: one attempt per process)."""
    from idiotypic_robot.sim.sensors.kernel_loading import settings

    config = settings()
    try:
        source = SOURCE.read_bytes()
    except OSError as exc:
        return ImportError(f"{SOURCE.name}: {exc.strerror or exc}")
    compiler, flags = config["compiler"], tuple(config["cflags"])
    path = library_path(library_key(source, compiler, flags))
    try:
        lib = ctypes.PyDLL(str(path))  # the GIL stays held: the kernels take microseconds
    except OSError:  # absent (or unloadable): compile it
        try:
            lib = _compile_and_load(compiler, flags, path)
        except ImportError as exc:
            return exc
    for name, (result, args) in SIGNATURES.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = result, args
    return lib


_lib: list[ctypes.PyDLL] = []  # the library once loaded (what the wrappers call)


def load() -> ctypes.PyDLL:
    """The compiled kernels (compiling them on first use); ImportError when unavailable."""
    lib = _loaded()
    if isinstance(lib, ImportError):
        raise lib
    _lib[:] = [lib]
    return lib


def _library() -> ctypes.PyDLL:
    return _lib[0] if _lib else load()


def _compile_and_load(compiler: str, flags: tuple[str, ...], path: Path,
                      source: Path = SOURCE) -> ctypes.PyDLL:
    """Compile `source` (default SOURCE) to `path` (atomically: concurrent processes each write a
    file of their own and rename it), or into a temporary folder when the cache cannot be
    written."""
    import contextlib
    import shutil
    import subprocess
    import tempfile

    exe = shutil.which(compiler)
    if exe is None:
        raise ImportError(f"C compiler {compiler!r} not found on PATH")

    def build(out: str) -> None:
        try:
            proc = subprocess.run([exe, *flags, "-o", out, str(source)], capture_output=True,
                                  text=True, timeout=COMPILE_TIMEOUT_S, check=False)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise ImportError(f"{compiler}: {exc}") from None
        if proc.returncode != 0:
            last = (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
            raise ImportError(f"{compiler} failed on {source.name}: {last}")

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".so")
        os.close(fd)
    except OSError:  # the cache cannot be written: a private copy for this process
        with tempfile.TemporaryDirectory(prefix="idiotypic-kernels-") as folder:
            out = str(Path(folder, path.name))
            build(out)
            return _open(out)  # mapped: the file may go
    try:
        build(tmp)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
    return _open(str(path))


def _open(path: str) -> ctypes.PyDLL:
    try:
        return ctypes.PyDLL(path)
    except OSError as exc:
        raise ImportError(f"{Path(path).name}: {exc}") from None


def _array(a: object) -> tuple[np.ndarray, int]:
    """`a` as a C-contiguous, writable float64 array and its data address (0 if empty)."""
    arr = np.asarray(a, dtype=np.float64)
    try:
        return arr, _address(_buffer(arr))
    except (TypeError, ValueError, BufferError):  # read-only, strided or empty: a copy
        arr = np.array(arr, dtype=np.float64)
        return arr, (_address(_buffer(arr)) if arr.size else 0)


def _out(n: int, dtype: type = np.float64) -> tuple[np.ndarray, int]:
    arr = np.empty(n, dtype=dtype)
    return arr, (_address(_buffer(arr)) if n else 0)


class _Args:
    """One argument struct of ray_kernels.c: a buffer the call's values are packed into."""

    def __init__(self, layout: struct.Struct) -> None:
        self.pack = layout.pack_into
        self.buffer = (ctypes.c_char * layout.size)()
        self.address = _address(self.buffer)


class _Space:
    """A geometry's fixed arrays and a scan's scratch, as ray_kernels.c's `struct space`."""

    def __init__(self, g: RayGeometry) -> None:
        self.thread = threading.get_ident()
        self.e, self.c = g.e, g.c
        self.n_e, n_c = len(g.e), len(g.c)
        self.n_c = n_c
        # kept alive here: the struct points into these arrays
        self.fixed = [_array(a) for a in (g.e, g.ex, g.ey, g.nx, g.ny, g.length, g.c)]
        size = n_c + 2 * self.n_e
        self.xs, p_xs = _out(size)
        self.ys, p_ys = _out(size)
        self.ang, p_ang = _out(size)
        # the circles' part of a scan, in arrays of their own (numpy writes them in place)
        self.r = np.ascontiguousarray(g.c[:, 2])
        self.xs_c, self.ys_c = self.xs[:n_c], self.ys[:n_c]
        self.dist, p_dist = _out(n_c)
        self.half, p_half = _out(n_c)
        self.ratio = np.empty(n_c)
        self.kept, p_kept = _out(self.n_e, np.int64)
        self.sel, p_sel = _out(self.n_e, np.uint8)
        self.struct = _Args(SPACE)
        self._fields = [*(p for _, p in self.fixed[:6]), self.fixed[6][1], self.n_e, n_c,
                        p_xs, p_ys, p_ang, p_dist, p_half, p_kept, p_sel]
        self.width = 0
        self._widen(1)
        self.scan_args = _Args(SCAN_ARGS)
        self.cast_args = _Args(CAST_ARGS)
        self.tables: dict[tuple[float, int], tuple[int, int, tuple]] = {}

    def _widen(self, count: int) -> None:
        """cos/sin scratch for scans of `count` beams."""
        (cos_b, p_cos), (sin_b, p_sin) = _out(count), _out(count)
        self.scratch, self.width = (cos_b, sin_b), count
        SPACE.pack_into(self.struct.buffer, 0, *self._fields, p_cos, p_sin, 0)

    def table(self, g: RayGeometry, step: float, count: int) -> tuple[int, int]:
        """Addresses of the geometry's beam table for (step, count) (scratch widened to it)."""
        key = (step, count)
        found = self.tables.get(key)
        if found is None:
            tc, ts = g.beam_table(step, count)
            (tc, p_tc), (ts, p_ts) = _array(tc), _array(ts)
            if len(self.tables) >= TABLES_KEPT:
                self.tables.pop(next(iter(self.tables)))
            found = self.tables[key] = (p_tc, p_ts, (tc, ts))
            if count > self.width:
                self._widen(count)
        return found[0], found[1]


def _space(g: RayGeometry) -> _Space:
    """The geometry's _Space (made again when its arrays changed); a private one for a thread
    other than its maker's."""
    space = g.native
    if space is None or space.e is not g.e or space.c is not g.c:
        space = g.native = _Space(g)
    if space.thread != _thread():
        return _Space(g)
    return space


_thread = threading.get_ident
_local = threading.local()  # the argument structs of calls without a geometry, per thread


def _args(name: str, layout: struct.Struct) -> _Args:
    args = getattr(_local, name, None)
    if args is None:
        args = _Args(layout)
        setattr(_local, name, args)
    return args


# ---- what RayGeometry calls ---------------------------------------------------------------


def scan(g: RayGeometry, ox: float, oy: float, start: float, step: float, count: int,
         max_range: float) -> np.ndarray:
    """RayGeometry.scan: the kernels, with the arctan2/hypot/arcsin/cos/sin values from numpy."""
    lib = _library()
    w = _space(g)
    n_c = w.n_c
    p_tc, p_ts = w.table(g, step, count)
    best, p_best = _out(count)
    args = w.scan_args
    args.pack(args.buffer, 0, ox, oy, start, math.cos(start), math.sin(start), step, max_range,
              count, p_tc, p_ts, p_best)
    m = n_c + 2 * lib.rk_scan_prepare(w.struct.address, args.address)
    np.arctan2(w.ys[:m], w.xs[:m], w.ang[:m])  # (the last argument: out)
    if n_c:  # half = arcsin(r / max(dist, r)), as the numba wrapper computes it
        np.hypot(w.xs_c, w.ys_c, w.dist)
        np.maximum(w.dist, w.r, out=w.ratio)
        np.divide(w.r, w.ratio, w.ratio)
        np.arcsin(w.ratio, w.half)
    lib.rk_scan_beams(w.struct.address, args.address)
    return best


def cast_rays(g: RayGeometry, ox: np.ndarray, oy: np.ndarray, angles: np.ndarray,
              max_range: float | np.ndarray, cull: bool = True) -> np.ndarray:
    """RayGeometry.cast_rays: the kernel, with cos/sin and the cull's centre from numpy."""
    lib = _library()
    w = _space(g)
    ox, p_ox = _array(ox)
    oy, p_oy = _array(oy)
    angles = np.asarray(angles, dtype=np.float64)
    lim, p_lim = _array(np.asarray(max_range, dtype=np.float64).reshape(-1))
    _ca, p_ca = _array(np.cos(angles))  # (named: alive until the call)
    _sa, p_sa = _array(np.sin(angles))
    mx = my = spread = 0.0
    cull = bool(cull and w.n_e)
    if cull:  # the reference's centre and spread: mean() and max() are these reductions
        n = ox.size
        mx, my = float(_sum(ox)) / n, float(_sum(oy)) / n
        spread = float(_max(np.hypot(ox - mx, oy - my)))
    best, p_best = _out(angles.size)
    args = w.cast_args
    args.pack(args.buffer, 0, p_ox, p_oy, p_ca, p_sa, angles.size, p_lim, lim.size, cull, mx,
              my, spread, p_best)
    lib.rk_cast_rays(w.struct.address, args.address)
    return best.reshape(angles.shape)


def pixel_columns(c0: int, c1: int, ua: float, span: float, wa: float, wb: float, cv: float,
                  f_top: float, f_bottom: float, height: int
                  ) -> tuple[int, float, float, int, int, int, int]:
    """ray_reference.pixel_columns through the kernel."""
    lib = _library()
    out, p_out = _out(7)
    args = _args("pixel", PIXEL_ARGS)
    args.pack(args.buffer, 0, c0, c1, ua, span, wa, wb, cv, f_top, f_bottom, height, p_out)
    lib.rk_pixel_columns(args.address)
    area, sum_x, sum_y, left, right, top, bottom = out.tolist()
    return (int(area), sum_x, sum_y, int(left), int(right), int(top), int(bottom))


def face_columns(faces: np.ndarray, cx: float, cy: float, fx: float, fy: float,
                 ca: np.ndarray, sa: np.ndarray, solid: np.ndarray, range_max: float,
                 eps: float) -> tuple[np.ndarray, np.ndarray]:
    """ray_reference.face_columns through the kernel."""
    lib = _library()
    faces, p_faces = _array(faces)
    ca, p_ca = _array(ca)
    sa, p_sa = _array(sa)
    solid, p_solid = _array(solid)
    w = ca.size
    face, p_face = _out(w, np.int64)
    dist, p_dist = _out(w)
    args = _args("face", FACE_ARGS)
    args.pack(args.buffer, 0, p_faces, faces.size // 6, cx, cy, fx, fy, p_ca, p_sa, w, p_solid,
              range_max, eps, p_face, p_dist)
    lib.rk_face_columns(args.address)
    return face, dist
