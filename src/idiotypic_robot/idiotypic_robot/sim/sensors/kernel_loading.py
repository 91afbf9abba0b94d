"""Which ray kernels a simulation runs: numba's loading is paid only where it can pay off.

The kernel sets (sim/sensors/raycast.py) give bit-identical results. `prepare(ticks)`, called by
whatever is about to simulate `ticks` ticks (None: an unknown number), picks:

- `$IDIOTYPIC_RAY_KERNELS` set: that set, as sim/sensors/raycast.py does (loaded up front);
- config/kernels.yaml `kernels: c` (the default): the C kernels when they load (compiled once
  per content, then a few milliseconds to load); numba is then never imported. When they
  cannot be had (no compiler), as for `kernels: numba`:
- numba already loaded in this process (an experiment worker's later runs): nothing to do;
- a simulation shorter than `numba_min_ticks` (config/kernels.yaml): numpy, numba never
  imported (`idiotypic run --timeout 30`, a check, most tests);
- a longer one: numpy from the first tick while a thread loads the numba kernels (running each
  once on a small geometry, with the argument types the simulator passes), then numba from the
  next ray cast on. The thread is not a daemon, so the process never exits in the middle of
  loading native code: when the main thread ends first, the thread stops after its current step.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Iterator
from functools import cache

import numpy as np

from idiotypic_robot.errors import InputError
from idiotypic_robot.params.files import read_mapping
from idiotypic_robot.paths import config_path
from idiotypic_robot.sim.sensors import raycast

KERNELS_FILE = "kernels.yaml"
KEYS = ("kernels", "compiler", "cflags", "numba_min_ticks")
KERNELS_MODULE = "idiotypic_robot.sim.sensors.ray_kernels"
_loader: list[threading.Thread] = []  # the background load, once per process


@cache
def settings() -> dict:
    """config/kernels.yaml, checked (one-line InputError naming file, key and value)."""
    path = config_path(KERNELS_FILE)
    data = read_mapping(path, frozenset(KEYS))

    def bad(key: str, what: str) -> InputError:
        return InputError(f"{path}: {key}: {data[key]!r} must be {what}")

    if data["kernels"] not in raycast.RAY_KERNELS:
        raise bad("kernels", f"one of {', '.join(raycast.RAY_KERNELS)}")
    if not isinstance(data["compiler"], str) or not data["compiler"].strip():
        raise bad("compiler", "a command name")
    flags = data["cflags"]
    if not isinstance(flags, list) or not all(isinstance(f, str) and f for f in flags):
        raise bad("cflags", "a list of compiler flags")
    value = data["numba_min_ticks"]
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise bad("numba_min_ticks", "an integer >= 0")
    return data


def prepare(ticks: int | None) -> str:
    """Choose the kernels for a simulation of `ticks` ticks; 'c', 'numba', 'numpy' or
    'loading' (numpy while numba loads)."""
    chosen = os.environ.get(raycast.KERNELS_ENV)
    if chosen:
        return raycast.use_ray_kernels(chosen)
    preferred = settings()["kernels"]
    if preferred == "c":
        if raycast.selected() == "c":
            return "c"
        try:
            raycast.load_kernels("c")
        except ImportError:
            preferred = "numba"  # no compiler here: as if numba were configured
        else:
            return raycast.use_ray_kernels("c")
    if preferred == "numpy":
        return raycast.use_ray_kernels("numpy")
    return _prepare_numba(ticks)


def _prepare_numba(ticks: int | None) -> str:
    if _numba_selected():
        return "numba"
    loading = bool(_loader) and _loader[0].is_alive()
    if not loading and KERNELS_MODULE in sys.modules:  # loaded already: nothing more to pay
        return raycast.use_ray_kernels("numba")
    if loading:
        return "loading"
    if _loader or (ticks is not None and ticks < settings()["numba_min_ticks"]):
        return raycast.use_ray_kernels("numpy")  # short, or numba failed to load before
    raycast.use_ray_kernels("numpy")
    thread = threading.Thread(target=_load_numba, name="numba-kernels", daemon=False)
    _loader.append(thread)
    thread.start()
    return "loading"


def wait() -> str:
    """Let a background load finish (tests, benchmarks); the kernels then in use."""
    if _loader:
        _loader[0].join()
    return raycast.selected() or "numpy"


def _numba_selected() -> bool:
    """Whether the numba kernels are the selected set (without selecting any)."""
    return raycast.selected() == "numba"


def _load_numba() -> None:
    """Import and run each numba kernel once, then select them; stop early if the main thread
    has ended (the process is exiting) or numba cannot be imported (numpy stays)."""
    steps = iter(_warm_steps())
    while threading.main_thread().is_alive():
        try:
            if next(steps, None) is None:
                break
        except ImportError as exc:
            print(f"note: numba unavailable ({exc}); ray casting uses numpy", file=sys.stderr)
            return
    else:
        return
    raycast.use_ray_kernels("numba")


def _warm_steps() -> Iterator[None]:
    """The loading in steps; the thread may stop between two."""
    import numba  # noqa: F401 - the costly import, one step of its own

    yield
    from idiotypic_robot.sim.sensors import ray_kernels

    yield
    g = raycast.RayGeometry()
    g.add_polygon(((1.0, -1.0), (2.0, -1.0), (2.0, 1.0), (1.0, 1.0)))
    g.add_circle((0.0, 3.0), 0.5)
    ray_kernels.scan(g, 0.0, 0.0, -1.5, 0.1, 31, 5.0)
    yield
    zeros = np.zeros(3)
    ray_kernels.cast_rays(g, zeros, zeros, np.linspace(-1.0, 1.0, 3), 5.0)
    yield
    ray_kernels.pixel_columns(0, 3, 0.0, 3.0, 1.0, 1.0, 5.0, 0.1, -0.1, 10)
    yield
