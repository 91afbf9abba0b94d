"""load_world with its validation and solvability proof: cold (both computed), from the disk
cache of sim/derived.py (a new process), and a second load in the same process. Medians of 5,
side by side in one run.

Run: .venv/bin/python -m benchmarks world
"""

import os
import statistics
import tempfile
import time

from idiotypic_robot.paths import world_path
from idiotypic_robot.sim import SimParams, load_world
from idiotypic_robot.sim.world import files as wmod
from idiotypic_robot.sim.world import solvability

REPEAT = 5


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    params = SimParams.from_yaml()
    path = world_path("maze.yaml")
    saved = os.environ.get(solvability.CACHE_ENV)
    cold, disk, warm = [], [], []
    try:
        for _ in range(REPEAT):
            with tempfile.TemporaryDirectory() as tmp:
                os.environ[solvability.CACHE_ENV] = tmp
                wmod._LOADED.clear()
                solvability.clear_memory()
                cold.append(_timed(lambda: load_world(path, params)))
                warm.append(_timed(lambda: load_world(path, params)))
                wmod._LOADED.clear()
                solvability.clear_memory()  # what a new process starts with
                disk.append(_timed(lambda: load_world(path, params)))
    finally:
        if saved is None:
            os.environ.pop(solvability.CACHE_ENV, None)
        else:
            os.environ[solvability.CACHE_ENV] = saved
    c, d, w = (statistics.median(x) for x in (cold, disk, warm))
    print(f"load_world maze.yaml (median of {REPEAT}): cold {c * 1e3:.1f} ms (validated and "
          f"proven), disk cache {d * 1e3:.1f} ms ({c / d:.1f}x faster), same process "
          f"{w * 1e3:.3f} ms ({c / w:.0f}x faster)")


if __name__ == "__main__":
    main()
