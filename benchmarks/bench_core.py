"""Median time of one S3 selection step over 10,000 steps (issue target: <= 50 us)."""

import statistics
import time

import numpy as np

from idiotypic_robot.core.network import NetworkParams, reinforce, select
from idiotypic_robot.core.tables import read_idiotope, read_paratope
from idiotypic_robot.paths import config_path

STEPS = 10_000
TARGET_US = 50.0


def main() -> None:
    p = read_paratope(config_path("paratope", "P1.csv"))
    idiotope = read_idiotope()
    params = NetworkParams("S3")
    rng = np.random.default_rng(0)
    situations = []
    for _ in range(STEPS):
        flags = np.zeros(8, dtype=bool)
        ids = rng.choice(8, size=int(rng.integers(1, 4)), replace=False)
        flags[ids] = True
        situations.append((flags, int(rng.choice(ids)), float(rng.normal(0, 0.05))))
    c = np.ones(16)
    times = []
    clock = time.perf_counter_ns
    for flags, d, reward in situations:
        start = clock()
        s = select(p, idiotope, flags, d, c, params)
        times.append(clock() - start)
        p, c = reinforce(p, s, reward, "S3")
    median_us = statistics.median(times) / 1000
    p99_us = float(np.percentile(times, 99)) / 1000
    verdict = "meets" if median_us <= TARGET_US else "MISSES"
    print(
        f"S3 selection step: median {median_us:.1f} us, p99 {p99_us:.1f} us over {STEPS} steps "
        f"({verdict} the {TARGET_US:.0f} us target)"
    )
