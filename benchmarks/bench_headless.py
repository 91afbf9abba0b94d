"""Headless Maze World S3 runs in-process: ticks and simulated seconds per wall second (median
of 3), peak memory.

The run is bench_whole's MEASURED_RUN (S3, P1, seed 3: the first seed from 1 whose run lasts
the full 1200 s), three times, each in a process of its own so its peak RSS is its own. Issue
targets: at least 2000x real time in-process, at most 300 MB peak per run process. The ray
kernels are loaded (the C kernels: compiled once per content, else numba's) before the clock
starts, as an experiment worker has them after its first run; that one-off cost per process is
printed beside the figures.
"""

import json
import statistics
import subprocess
import sys

RUNS = ((1, 3),) * 3  # (paratope, seed): the measured run, three processes
TARGET_RATIO = 2000.0
TARGET_MB = 300.0

CHILD = r"""
import json, sys, time
from idiotypic_robot.headless.runner import run_headless
p, seed = int(sys.argv[1]), int(sys.argv[2])
start = time.perf_counter()
try:  # load the ray kernels (absent in trees before them)
    import numpy as np
    from idiotypic_robot.sim.sensors import raycast
    kernels = raycast.use_ray_kernels()
    g = raycast.RayGeometry()
    g.add_polygon(((0.0, 0.0), (1.0, 0.0), (1.0, 1.0)))
    g.add_circle((3.0, 3.0), 0.5)
    g.scan(-1.0, 0.5, -0.5, 0.01, 101, 8.0)
    g.blocked(-1.0, 0.5, np.array([2.0]), np.array([2.0]))
except (ImportError, AttributeError):
    kernels = "numpy"
load = time.perf_counter() - start
start = time.perf_counter()
r = run_headless({"world": "worlds/maze.yaml", "system": "S3",
                  "paratope": f"config/paratope/P{p}.csv", "seed": seed})
wall = time.perf_counter() - start
# VmHWM: this process's own peak (ru_maxrss also counts the parent's memory at the fork)
hwm = next(ln for ln in open("/proc/self/status") if ln.startswith("VmHWM:"))
peak = int(hwm.split()[1]) / 1024
print(json.dumps({"t": r["t"], "ticks": len(r["trajectory"]), "wall": wall, "peak_mb": peak,
                  "finished": r["finished"], "kernels": kernels, "load": load}))
"""


def main() -> dict[str, float]:
    results = []
    for p, seed in RUNS:
        out = subprocess.run(
            [sys.executable, "-c", CHILD, str(p), str(seed)],
            capture_output=True,
            text=True,
            check=True,
        )
        r = json.loads(out.stdout.strip().splitlines()[-1])
        r["ratio"] = r["t"] / r["wall"]
        r["tps"] = r["ticks"] / r["wall"]
        results.append(r)
        print(
            f"  S3 maze P{p} seed {seed}: {r['t']:.1f} simulated s ({r['ticks']} ticks) in "
            f"{r['wall']:.2f} wall s = {r['tps']:.0f} ticks/s = {r['ratio']:.0f}x, peak "
            f"{r['peak_mb']:.0f} MB, finished {r['finished']} (ray kernels {r['kernels']}, "
            f"loaded in {r['load']:.2f} s before the run)"
        )
    ratio = statistics.median(r["ratio"] for r in results)
    tps = statistics.median(r["tps"] for r in results)
    peak = max(r["peak_mb"] for r in results)
    print(
        f"headless S3 run: median {tps:.0f} ticks/s = {ratio:.0f}x real time (target >= "
        f"{TARGET_RATIO:.0f}x: {'met' if ratio >= TARGET_RATIO else 'MISSED'}), peak memory "
        f"{peak:.0f} MB (target <= {TARGET_MB:.0f} MB: {'met' if peak <= TARGET_MB else 'MISSED'})"
    )
    return {"headless ticks/s": round(tps), "headless real-time factor": round(ratio),
            "headless peak MB": round(peak)}
