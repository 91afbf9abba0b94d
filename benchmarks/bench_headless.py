"""Headless Maze World S3 runs: simulated seconds per wall second (median of 3), peak memory.

Issue targets: at least 300x real time on one core, at most 300 MB peak. Each run is its own
process so its peak RSS is its own.
"""

import json
import statistics
import subprocess
import sys

RUNS = ((2, 1), (3, 2), (5, 3))  # (paratope, seed)
TARGET_RATIO = 300.0
TARGET_MB = 300.0

CHILD = r"""
import json, resource, sys, time
from idiotypic_robot.headless.runner import run_headless
p, seed = int(sys.argv[1]), int(sys.argv[2])
start = time.perf_counter()
r = run_headless({"world": "worlds/maze.yaml", "system": "S3",
                  "paratope": f"config/paratope/P{p}.csv", "seed": seed})
wall = time.perf_counter() - start
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"t": r["t"], "wall": wall, "peak_mb": peak, "finished": r["finished"]}))
"""


def main() -> None:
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
        results.append(r)
        print(
            f"  S3 maze P{p} seed {seed}: {r['t']:.1f} simulated s in {r['wall']:.2f} wall s "
            f"= {r['ratio']:.0f}x, peak {r['peak_mb']:.0f} MB, finished {r['finished']}"
        )
    ratio = statistics.median(r["ratio"] for r in results)
    peak = max(r["peak_mb"] for r in results)
    print(
        f"headless S3 run: median {ratio:.0f}x real time (target >= {TARGET_RATIO:.0f}x: "
        f"{'met' if ratio >= TARGET_RATIO else 'MISSED'}), peak memory {peak:.0f} MB "
        f"(target <= {TARGET_MB:.0f} MB: {'met' if peak <= TARGET_MB else 'MISSED'})"
    )
