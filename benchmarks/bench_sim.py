"""Simulator speed: one 361-beam scan (numpy vs per-ray pymunk), ticks per second under each
contact model (sim.yaml contact_model), same commands, side by side, and whole headless runs on
Stage 2.0.1's raster (stage-2.0.1) against its exact-geometry test (stage-2.0.1-exact), the same
runs interleaved in one process (issue 25: the raster no slower).

Run: .venv/bin/python -m benchmarks sim
"""

import copy
import dataclasses
import math
import statistics
import time

import numpy as np
import pymunk
import yaml

from idiotypic_robot.paths import world_path
from idiotypic_robot.sim import SimParams, Simulator, load_world
from idiotypic_robot.sim.params import CONTACT_MODELS
from idiotypic_robot.sim.sensors.raycast import use_ray_kernels
from idiotypic_robot.sim.world.model import build_ray_geometry, clearance, static_polygons


def _poses(world, n, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        x, y = rng.uniform(0.3, 17.7), rng.uniform(0.3, 11.7)
        if clearance(world, np.array([x]), np.array([y]))[0] > 0.35:
            out.append((x, y, rng.uniform(-math.pi, math.pi)))
    return out


def _median_us(fn, poses, repeat=5):
    times = []
    for _ in range(repeat):
        for pose in poses:
            t0 = time.perf_counter()
            fn(*pose)
            times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6


def bench_scan(world, params):
    kernels = use_ray_kernels()
    rays = build_ray_geometry(world)
    step = math.radians(params.laser_fov_deg) / (params.laser_beams - 1)
    half = math.radians(params.laser_fov_deg) / 2
    rel = np.linspace(-half, half, params.laser_beams)
    space = pymunk.Space()
    for poly in static_polygons(world):
        space.add(pymunk.Poly(space.static_body, poly))
    for cyl in world.cylinders:
        space.add(pymunk.Circle(space.static_body, cyl.radius, cyl.center))
    rmax = params.laser_range_max
    flt = pymunk.ShapeFilter()

    def numpy_scan(x, y, yaw):
        return rays.scan(x, y, yaw - half, step, params.laser_beams, rmax)

    def dense_scan(x, y, yaw):
        return rays.cast_fan(x, y, yaw + rel, rmax, yaw)

    def pymunk_scan(x, y, yaw):
        out = np.empty(len(rel))
        for i, a in enumerate(yaw + rel):
            hit = space.segment_query_first((x, y), (x + rmax * math.cos(a),
                                                     y + rmax * math.sin(a)), 0.0, flt)
            out[i] = math.inf if hit is None else hit.alpha * rmax
        return out

    poses = _poses(world, 200)
    # same answers first (pymunk reports the hit fraction along the query segment)
    worst = 0.0
    for pose in poses[:50]:
        a, b = numpy_scan(*pose), pymunk_scan(*pose)
        fin = np.isfinite(a)
        assert np.array_equal(fin, np.isfinite(b))
        worst = max(worst, float(np.abs(a[fin] - b[fin]).max(initial=0.0)))
    t_np = _median_us(numpy_scan, poses)
    t_dense = _median_us(dense_scan, poses)
    t_pm = _median_us(pymunk_scan, poses, repeat=1)
    print(f"scan, {params.laser_beams} beams, {len(rays.edges)} edges + {len(rays.circles)} "
          f"circles, median over {len(poses)} poses:")
    print(f"  beam-span raster ({kernels:5s}, used) {t_np:8.1f} us")
    print(f"  numpy (dense rays x edges)      {t_dense:8.1f} us")
    print(f"  pymunk segment_query_first/ray  {t_pm:8.1f} us")
    print(f"  ratio pymunk / raster           {t_pm / t_np:8.1f} x   (max |diff| {worst:.1e} m)")


def bench_ticks(world, params, ticks=6000):
    """Random driving; the step() median per contact model, measured in alternation."""
    sims = {m: Simulator(world, dataclasses.replace(params, contact_model=m), seed=1)
            for m in CONTACT_MODELS}
    rng = np.random.default_rng(3)
    step_t = {m: [] for m in CONTACT_MODELS}
    sense_t = []
    stall_ticks = dict.fromkeys(CONTACT_MODELS, 0)
    wall = dict.fromkeys(CONTACT_MODELS, 0.0)
    for t in range(ticks):
        if t % 10 == 0:
            v, w = rng.uniform(-0.5, 2.0), rng.uniform(-1.5, 1.5)
        for m, sim in sims.items():
            t0 = time.perf_counter()
            sim.step(v, w)
            t1 = time.perf_counter()
            if m == CONTACT_MODELS[0]:
                sim.sense()
                sense_t.append(time.perf_counter() - t1)
            wall[m] += time.perf_counter() - t0
            step_t[m].append(t1 - t0)
            stall_ticks[m] += sim.stalled
    print(f"random driving in {world.name}, {ticks} ticks ({ticks * params.control_dt:.0f} "
          f"simulated s) per contact model:")
    for m, sim in sims.items():
        print(f"  {m:8s} step() median {statistics.median(step_t[m]) * 1e6:7.1f} us   "
              f"mean {statistics.fmean(step_t[m]) * 1e6:7.1f} us   (room {sim.room}, "
              f"doorways {sim.doorways_passed}, stalled ticks {stall_ticks[m]})")
    first, *others = CONTACT_MODELS
    for m in others:
        ratio = statistics.median(step_t[m]) / statistics.median(step_t[first])
        print(f"  step() median {m} / {first}: {ratio:5.2f}")
    print(f"  sense() median {statistics.median(sense_t) * 1e6:7.1f} us   "
          f"mean {statistics.fmean(sense_t) * 1e6:7.1f} us")
    m = params.contact_model
    print(f"  step+sense ({m}): {ticks / wall[m]:7.0f} ticks per wall second = "
          f"{ticks * params.control_dt / wall[m]:6.0f} x real time (simulator only)")


RUN_MODELS = ("stage-2.0.1", "stage-2.0.1-exact")
RUN_SEEDS = (10, 11)  # the evaluation's first two seeds, every paratope
RUN_TIMEOUT = 300.0
RUN_PASSES = 3


def bench_runs() -> dict[str, str]:
    """The same S1 runs (P1-P5 x RUN_SEEDS, RUN_TIMEOUT s) under each of RUN_MODELS, one run of
    each model in turn, RUN_PASSES passes; simulated s per wall s (whole runs, set-up included)."""
    from idiotypic_robot.headless.runner import run_headless
    from idiotypic_robot.paths import config_path

    base = yaml.safe_load(config_path("params", "sim.yaml").read_text())
    docs = {}
    for model in RUN_MODELS:
        doc = copy.deepcopy(base)
        doc["sim_node"]["ros__parameters"]["contact_model"] = model
        docs[model] = doc
    speed: dict[str, list[float]] = {m: [] for m in RUN_MODELS}
    for _ in range(RUN_PASSES):
        wall = dict.fromkeys(RUN_MODELS, 0.0)
        simulated = dict.fromkeys(RUN_MODELS, 0.0)
        for seed in RUN_SEEDS:
            for p in ("P1", "P2", "P3", "P4", "P5"):
                for model in RUN_MODELS:
                    spec = {"world": str(world_path("maze.yaml")), "system": "S1",
                            "paratope": str(config_path("paratope", f"{p}.csv")), "seed": seed,
                            "timeout": RUN_TIMEOUT,
                            "config_files": {"params/sim.yaml": docs[model]}}
                    t0 = time.perf_counter()
                    simulated[model] += run_headless(spec)["t"]
                    wall[model] += time.perf_counter() - t0
        for model in RUN_MODELS:
            speed[model].append(simulated[model] / wall[model])
    raster, exact = (statistics.median(speed[m]) for m in RUN_MODELS)
    n = 5 * len(RUN_SEEDS)
    print(f"S1 headless runs in-process, {n} runs (P1-P5 x seeds {RUN_SEEDS}, up to "
          f"{RUN_TIMEOUT:g} s) per model, interleaved, {RUN_PASSES} passes:")
    for model in RUN_MODELS:
        print(f"  {model:18s} median {statistics.median(speed[model]):6.0f}x real time "
              f"({', '.join(f'{v:.0f}' for v in speed[model])})")
    verdict = "met" if raster >= exact else "MISSED"
    print(f"  raster / exact: {raster / exact:.2f} ({verdict}: target >= 1, no slower)")
    return {"raster runs / exact runs, in-process": f"{raster / exact:.2f}"}


def main() -> dict[str, str]:
    params = SimParams.from_yaml()
    world = load_world(world_path("maze.yaml"), params)
    bench_scan(world, params)
    bench_ticks(world, params)
    return bench_runs()


if __name__ == "__main__":
    main()
