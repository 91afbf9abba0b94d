"""Per-process CPU of `idiotypic launch` at real-time factor 1 (issue 10: each <= 20% of a core).

A free-running Maze World launch (S3, P1, seed 1) of SIM_S simulated seconds at real time; the
launcher and every node process are sampled from /proc (benchmarks/proc_cpu.py). The window
starts WARMUP_S wall seconds after the launch (imports and discovery are over by then) and ends
with the run, so it is the steady state a user watching a real-time run sees.

Run: .venv/bin/python -m benchmarks launch   (env BENCH_LAUNCH_SIM_S, default 40)
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

from benchmarks.proc_cpu import CpuSampler
from idiotypic_robot.paths import config_path, world_path

SIM_S = float(os.environ.get("BENCH_LAUNCH_SIM_S", "40"))
WARMUP_S = 10.0
TARGET_SHARE = 0.20


def run(sim_s: float = SIM_S) -> dict[str, float]:
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("ROS_DOMAIN_ID", str(60 + os.getpid() % 30))
    cmd = [sys.executable, "-m", "idiotypic_robot.cli.main", "launch",
           "--world", str(world_path("maze.yaml")), "--system", "S3",
           "--paratope", str(config_path("paratope", "P1.csv")), "--seed", "1",
           "--timeout", repr(sim_s), "--real-time-factor", "1"]
    started = time.monotonic()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    sampler = CpuSampler(proc.pid).start()
    time.sleep(WARMUP_S)
    sampler.reset()
    _, err = proc.communicate(timeout=sim_s + 120)
    sampler.stop()
    if proc.returncode != 0:
        raise RuntimeError(f"launch failed ({proc.returncode}): {err[-500:]}")
    wall = time.monotonic() - started
    shares = {}
    for u in sampler.usage():
        u.name = "launcher" if u.name.endswith(".cli.main") else u.name.rsplit(".", 1)[-1]
        shares[u.name] = u.share
        print(f"  {u.name:14s} {u.cpu_s:6.2f} s CPU in {u.wall_s:5.1f} wall s = "
              f"{100 * u.share:5.1f}% of a core")
    print(f"  ({sim_s:g} simulated s at real-time factor 1 took {wall:.1f} wall s including "
          f"start-up; window from {WARMUP_S:g} s after the start)")
    return shares


def main() -> dict[str, float]:
    shares = run()
    worst = max(shares, key=shares.get)
    verdict = "met" if shares[worst] <= TARGET_SHARE else "MISSED"
    print(f"real-time launch: busiest process {worst} at {100 * shares[worst]:.1f}% of a core "
          f"(target <= {100 * TARGET_SHARE:.0f}%: {verdict})")
    return {f"in-run window: real-time launch CPU {name} (%)": round(100 * s, 1)
            for name, s in shares.items()}


if __name__ == "__main__":
    main()
