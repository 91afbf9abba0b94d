"""The C and numba ray kernels give the numpy reference's arrays bit for bit; fallback; compile
once.

The kernels (sim/sensors/ray_kernels.c through sim/sensors/ray_native.py,
sim/sensors/ray_kernels.py) and the reference (sim/sensors/ray_reference.py) are compared on
many random poses in both worlds, with every doorway open and every doorway blocked, for the
laser scan and for ray batches like the simulator's (sonar cones and camera occlusion rays:
clustered origins, per-ray or one max range, culled or not), and on edge cases
(test_sim_kernel_edges.py). `tobytes` equality: -0.0 vs 0.0 or a NaN payload would count as a
difference too. A kernel set that cannot be loaded here (no compiler, no numba) skips its
comparisons.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from idiotypic_robot.paths import world_path
from idiotypic_robot.sim import SimParams, Simulator, load_world
from idiotypic_robot.sim.sensors import kernel_loading, ray_reference, raycast
from idiotypic_robot.sim.world.model import build_ray_geometry, clearance


def _kernels(name: str):
    """pytest.param of kernel set `name`'s module (skipped where it cannot be loaded)."""
    try:
        return pytest.param(raycast.load_kernels(name), id=name)
    except ImportError as exc:
        return pytest.param(None, id=name, marks=pytest.mark.skip(reason=f"{name}: {exc}"))


FAST = [_kernels(name) for name in ("c", "numba")]  # each is compared with the reference
try:
    from idiotypic_robot.sim.sensors import ray_kernels as numba_kernels
except ImportError:
    numba_kernels = None
needs_numba = pytest.mark.skipif(numba_kernels is None, reason="numba is not installed")
ROOT = Path(__file__).resolve().parents[1]
PARAMS = SimParams.from_yaml()
POSES = 300  # per world and doorway state
WORLDS = ("maze.yaml", "mirror.yaml")


def _name(module) -> str:
    """The kernel set name of a kernel module."""
    return {"ray_native": "c", "ray_kernels": "numba"}[module.__name__.rsplit(".", 1)[1]]


def _poses(world, closed: int, n: int, seed: int) -> list[tuple[float, float, float]]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        x, y = rng.uniform(0.3, 17.7), rng.uniform(0.3, 11.7)
        if clearance(world, np.array([x]), np.array([y]), closed)[0] > 0.25:
            out.append((x, y, rng.uniform(-math.pi, math.pi)))
    return out


@pytest.fixture(scope="module", params=[(w, c) for w in WORLDS for c in ("open", "closed")],
                ids=lambda p: f"{p[0]}-{p[1]}")
def case(request):
    name, state = request.param
    world = load_world(world_path(name), PARAMS)
    closed = len(world.doorways) if state == "closed" else 0
    return world, build_ray_geometry(world, closed), _poses(world, closed, POSES, len(name))


@pytest.mark.parametrize("fast", FAST)
def test_scan_is_bit_identical(case, fast) -> None:
    _, rays, poses = case
    half = math.radians(PARAMS.laser_fov_deg) / 2.0
    step = 2.0 * half / (PARAMS.laser_beams - 1)
    hits = 0
    for x, y, yaw in poses:
        for rmax in (PARAMS.laser_range_max, 2.0):
            args = (x, y, yaw - half, step, PARAMS.laser_beams, rmax)
            got = fast.scan(rays, *args)
            ref = ray_reference.scan(rays, *args)
            assert got.tobytes() == ref.tobytes(), (x, y, yaw, rmax)
            hits += int(np.isfinite(ref).sum())
    assert hits > POSES * 100  # the scans do see walls (not an all-inf comparison)


@pytest.mark.parametrize("fast", FAST)
def test_cast_rays_is_bit_identical(case, fast) -> None:
    _, rays, poses = case
    rng = np.random.default_rng(7)
    hits = 0
    for x, y, yaw in poses:
        n = int(rng.integers(1, 60))
        ox = x + rng.normal(0.0, 0.15, n)
        oy = y + rng.normal(0.0, 0.15, n)
        angles = yaw + rng.uniform(-math.pi, math.pi, n)
        limits = rng.uniform(0.2, 6.0, n)
        for lim, cull in ((limits, True), (5.0, True), (limits, False)):
            got = fast.cast_rays(rays, ox, oy, angles, lim, cull)
            ref = ray_reference.cast_rays(rays, ox, oy, angles, lim, cull)
            assert got.tobytes() == ref.tobytes(), (x, y, yaw, cull)
            hits += int(np.isfinite(ref).sum())
        # one origin for every ray, as the camera's occlusion test casts them
        one = np.full(n, x)
        got = fast.cast_rays(rays, one, np.full(n, y), angles, limits)
        ref = ray_reference.cast_rays(rays, one, np.full(n, y), angles, limits)
        assert got.tobytes() == ref.tobytes()
    assert hits > POSES * 10


@pytest.mark.parametrize("fast", FAST)
@pytest.mark.parametrize("name", WORLDS)
def test_simulator_senses_the_same_with_either_kernel(name: str, fast) -> None:
    """Every tick sensed (as the node graph does) with each kernel set: identical frames."""
    def frames(kernels: str) -> list[bytes]:
        raycast.use_ray_kernels(kernels)
        try:
            world = load_world(world_path(name), PARAMS)
            sim = Simulator(world, PARAMS, seed=3)
            rng = np.random.default_rng(5)
            out = []
            for k in range(400):
                if k % 10 == 0:
                    v, w = rng.uniform(-0.2, 1.0), rng.uniform(-1.0, 1.0)
                f = sim.sense()
                out.append(f.ranges.tobytes() + f.rear.tobytes() + repr(f.blobs).encode()
                           + repr(sim.goal_area()).encode())
                sim.step(v, w)
            return out
        finally:
            raycast.use_ray_kernels()

    assert frames(_name(fast)) == frames("numpy")


@needs_numba
def test_kernels_compile_once_per_process() -> None:
    """Every caller passes the same argument types, so a worker process compiles (or loads)
    each kernel once, whatever runs it makes."""
    raycast.use_ray_kernels("numba")
    for name in WORLDS:
        world = load_world(world_path(name), PARAMS)
        sim = Simulator(world, PARAMS, seed=1)
        for _ in range(30):
            sim.sense()
            sim.goal_area()
            sim.step(0.5, 0.3)
        build_ray_geometry(world).blocked(2.0, 2.0, np.array([5.0, 6.0]), np.array([3.0, 1.0]))
    for kernel in (numba_kernels.scan_prepare, numba_kernels.scan_beams,
                   numba_kernels.cast_rays_kernel):
        assert len(kernel.signatures) == 1, (kernel, kernel.signatures)


def _cli_run(env: dict[str, str], prelude: str = "") -> tuple[dict, str]:
    args = ["run", "--world", str(ROOT / "worlds" / "maze.yaml"), "--system", "S3",
            "--paratope", str(ROOT / "config" / "paratope" / "P2.csv"), "--seed", "10",
            "--timeout", "60", "--json"]
    code = (f"import sys\n{prelude}\nfrom idiotypic_robot.cli.main import main\n"
            f"sys.exit(main({args!r}))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.splitlines()[-1]), out.stderr


@needs_numba
def test_without_numba_the_run_falls_back_to_numpy_with_a_note(tmp_path: Path) -> None:
    env = dict(os.environ, **{raycast.KERNELS_ENV: "numba"})  # asked for (a short run would not)
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "cache")  # a cold cache: compiles, then stores
    with_numba, err = _cli_run(env)
    assert "numba" not in err
    assert any((tmp_path / "cache").rglob("*.nbi")), "the compiled kernels were not cached"
    without, err = _cli_run(env, "sys.modules['numba'] = None  # import numba -> ImportError")
    notes = [line for line in err.splitlines() if "numba" in line]
    assert len(notes) == 1 and notes[0].startswith("note: numba unavailable"), err
    assert without == with_numba


def _auto_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k != raycast.KERNELS_ENV}


# Runs the numba policy of kernel_loading (config/kernels.yaml `kernels: numba`, as where the C
# kernels cannot be compiled), with `overrides` of the other settings.
NUMBA_POLICY = ("from idiotypic_robot.sim.sensors import kernel_loading\n"
                "_settings = dict(kernel_loading.settings(), kernels='numba')\n"
                "kernel_loading.settings = lambda: dict(_settings, **{overrides!r})\n")


def _python(code: str, *args: str) -> subprocess.CompletedProcess:
    out = subprocess.run([sys.executable, "-c", code, *args], env=_auto_env(), capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return out


@needs_numba
def test_a_short_run_never_imports_numba() -> None:
    """Below numba_min_ticks (config/kernels.yaml) the numba load cannot pay off."""
    ticks = kernel_loading.settings()["numba_min_ticks"]
    assert ticks > 600  # the run below is shorter
    out = _python("import sys\n" + NUMBA_POLICY.format(overrides={})
                  + "print(kernel_loading.prepare(600), 'numba' in sys.modules)")
    assert out.stdout.split() == ["numpy", "False"]
    prelude = "sys.modules['numba'] = None  # any import of numba fails loudly"
    short, err = _cli_run(_auto_env(), prelude)
    assert "numba" not in err and short["t"] == 60.0


@needs_numba
def test_a_long_run_loads_numba_in_the_background_with_the_same_results() -> None:
    """numpy from the first tick, numba once the thread has loaded it: the same run."""
    code = ("import sys, json\n" + NUMBA_POLICY.format(overrides={"numba_min_ticks": 0})
            + "from idiotypic_robot.headless.runner import run_headless\n"
            "config = dict(world=sys.argv[1], system='S3', paratope=sys.argv[2], seed=10,"
            " timeout=60.0)\n"
            "first = run_headless(config)\n"
            "second = run_headless(config)\n"
            "print(kernel_loading.wait(), json.dumps(first), json.dumps(second), sep='\\n')")
    out = _python(code, str(ROOT / "worlds" / "maze.yaml"),
                  str(ROOT / "config" / "paratope" / "P2.csv"))
    kernels, during, after = out.stdout.splitlines()
    assert kernels == "numba"
    assert json.loads(during) == json.loads(after)
    numpy_run, _ = _cli_run(dict(_auto_env(), **{raycast.KERNELS_ENV: "numpy"}))
    assert numpy_run == json.loads(during)


@pytest.mark.parametrize("fast", FAST)
def test_switching_kernels_mid_run_keeps_the_run(fast) -> None:
    from idiotypic_robot.headless.runner import HeadlessRun, RunConfig

    config = RunConfig(world=str(world_path("maze.yaml")), system="S3",
                       paratope=str(ROOT / "config" / "paratope" / "P1.csv"), seed=4,
                       timeout=30.0)

    def run(switch_at: int | None) -> dict:
        raycast.use_ray_kernels("numpy")
        try:
            r = HeadlessRun(config)
            for k in range(round(config.timeout * r.timing.control_rate)):
                if k == switch_at:
                    raycast.use_ray_kernels(_name(fast))
                r.tick()
            return r.summary()
        finally:
            raycast.use_ray_kernels()

    assert run(151) == run(None)


GOOD = {"kernels": "c", "compiler": "cc", "cflags": ["-O2"], "numba_min_ticks": 10}


@pytest.mark.parametrize(("doc", "says"), [
    ({**GOOD, "numba_min_ticks": -1}, "numba_min_ticks: -1 must be an integer >= 0"),
    ({**GOOD, "extra": 1}, "unknown key 'extra'"),
    ({k: v for k, v in GOOD.items() if k != "numba_min_ticks"}, "missing key 'numba_min_ticks'"),
    ({**GOOD, "kernels": "fortran"}, "kernels: 'fortran' must be one of c, numba, numpy"),
    ({**GOOD, "compiler": " "}, "compiler: ' ' must be a command name"),
    ({**GOOD, "cflags": "-O2"}, "cflags: '-O2' must be a list of compiler flags"),
])
def test_a_bad_kernels_file_is_one_line_naming_it(doc: dict, says: str) -> None:
    from idiotypic_robot.errors import InputError
    from idiotypic_robot.paths import config_overlay

    kernel_loading.settings.cache_clear()
    try:
        with config_overlay({kernel_loading.KERNELS_FILE: doc}), \
                pytest.raises(InputError) as info:
            kernel_loading.settings()
    finally:
        kernel_loading.settings.cache_clear()
    assert "kernels.yaml" in str(info.value) and says in str(info.value)
    assert "\n" not in str(info.value)


@needs_numba
def test_the_process_exits_at_once_while_numba_loads() -> None:
    """The loading thread stops between steps when the main thread has ended."""
    out = _python(NUMBA_POLICY.format(overrides={}) + "print(kernel_loading.prepare(None))")
    assert out.stdout.split() == ["loading"] and out.stderr == ""


def test_unknown_kernel_choice_is_one_line_exit_2() -> None:
    env = dict(os.environ, **{raycast.KERNELS_ENV: "fortran"})
    out = subprocess.run(
        [sys.executable, "-m", "idiotypic_robot.cli.main", "run", "--world",
         str(ROOT / "worlds" / "maze.yaml"), "--paratope",
         str(ROOT / "config" / "paratope" / "P1.csv"), "--timeout", "5"],
        env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "idiotypic run: error: IDIOTYPIC_RAY_KERNELS: 'fortran' is not one of c, numba, numpy"]


def test_camera_sample_fractions_are_linspace_exactly() -> None:
    from idiotypic_robot.sim.sensors.camera import _linspaces

    rng = np.random.default_rng(11)
    lo = np.concatenate([rng.uniform(0.0, 1.0, 500), [0.0, 0.3, 5e-324, 0.0]])
    hi = np.concatenate([np.maximum(lo[:500], rng.uniform(0.0, 1.0, 500)), [1.0, 0.3, 1e-323,
                                                                            0.0]])
    for k in (1, 2, 3, 9, 17):
        got = _linspaces(lo, hi, k)
        want = np.array([np.linspace(a, b, k) for a, b in zip(lo, hi, strict=True)])
        assert got.tobytes() == want.tobytes(), k


@pytest.mark.parametrize("fast", FAST)
def test_pixel_columns_are_identical(fast) -> None:
    """The camera's pixel counting, kernel against reference, over random projected faces."""
    rng = np.random.default_rng(13)
    for _ in range(3000):
        ua = rng.uniform(-5.0, 85.0)
        span = float(rng.choice([0.0, rng.uniform(0.0, 2.0), rng.uniform(0.0, 80.0)]))
        c0 = max(0, math.ceil(ua - 0.5))
        c1 = min(79, math.floor(ua + span - 0.5))
        if c1 < c0:
            continue
        wa, wb = rng.uniform(0.05, 50.0, 2)
        f_top, f_bottom = sorted(rng.uniform(-40.0, 40.0, 2), reverse=True)
        args = (c0, c1, ua, span, wa, wb, 30.0, f_top, f_bottom, 60)
        got, ref = fast.pixel_columns(*args), ray_reference.pixel_columns(*args)
        assert got == ref and [type(v) for v in got] == [type(v) for v in ref], args
