"""The C kernels' build: compiled once per content into the cache, loaded by later processes,
and where no compiler works the numba kernels (then numpy) run instead, with the same results.

Each case runs in a fresh process with a cache folder of its own ($IDIOTYPIC_CACHE_DIR), so
what it finds compiled is what it compiled itself; "no compiler" is a PATH holding none.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from idiotypic_robot.sim import derived
from idiotypic_robot.sim.sensors import kernel_loading, ray_native, raycast

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "idiotypic_robot"
HAS_CC = shutil.which(kernel_loading.settings()["compiler"]) is not None
needs_cc = pytest.mark.skipif(not HAS_CC, reason="no C compiler here")


def _env(cache: Path, path: str | None = None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != raycast.KERNELS_ENV}
    env[derived.CACHE_ENV] = str(cache)
    if path is not None:
        env["PATH"] = path
    return env


def _python(code: str, env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    out = subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True,
                         text=True, timeout=180)
    assert out.returncode == 0, out.stderr[-2000:]
    return out


PREPARE = ("import sys\nfrom idiotypic_robot.sim.sensors import kernel_loading\n"
           "print(kernel_loading.prepare(None), 'numba' in sys.modules)\n")
RUN = ("import json, sys\nfrom idiotypic_robot.sim.sensors import kernel_loading, raycast\n"
       "from idiotypic_robot.headless.runner import run_headless\n"
       "r = run_headless(dict(world=sys.argv[1], system='S3', paratope=sys.argv[2], seed=10,"
       " timeout=60.0))\n"
       "print(raycast.selected(), json.dumps(r))\n")
RUN_ARGS = (str(ROOT / "worlds" / "maze.yaml"), str(ROOT / "config" / "paratope" / "P2.csv"))


@needs_cc
def test_compiled_once_into_the_cache_then_loaded_without_a_compiler(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    out = _python(PREPARE, _env(cache))
    assert out.stdout.split() == ["c", "False"]  # the C kernels; numba never imported
    built = list((cache / ray_native.CACHE_KIND).glob("*.so"))
    assert len(built) == 1 and not list((cache / ray_native.CACHE_KIND).glob(".tmp-*"))
    config = kernel_loading.settings()
    key = ray_native.library_key(ray_native.SOURCE.read_bytes(), config["compiler"],
                                 tuple(config["cflags"]))
    assert built[0].name == f"{key}.so"
    stamp = built[0].stat().st_mtime_ns
    empty = tmp_path / "bin"
    empty.mkdir()
    again = _python(PREPARE, _env(cache, str(empty)))  # no compiler: the cached library
    assert again.stdout.split() == ["c", "False"] and again.stderr == ""
    assert built[0].stat().st_mtime_ns == stamp


def test_the_key_follows_source_compiler_and_flags() -> None:
    base = ray_native.library_key(b"int x;", "cc", ("-O2",))
    assert base == ray_native.library_key(b"int x;", "cc", ("-O2",))
    others = {ray_native.library_key(b"int y;", "cc", ("-O2",)),
              ray_native.library_key(b"int x;", "gcc", ("-O2",)),
              ray_native.library_key(b"int x;", "cc", ("-O3",)),
              ray_native.library_key(b"int x;", "cc", ("-O2", "-g"))}
    assert base not in others and len(others) == 4


def test_without_a_compiler_the_same_run_on_numba_or_numpy(tmp_path: Path) -> None:
    empty = tmp_path / "bin"
    empty.mkdir()
    env = _env(tmp_path / "cache", str(empty))
    kernels, during = _python(RUN, env, *RUN_ARGS).stdout.split(" ", 1)
    assert kernels in ("numpy", "numba")  # a 600-tick run: numpy, numba never loaded
    assert not (tmp_path / "cache" / ray_native.CACHE_KIND).exists()
    asked = _python("from idiotypic_robot.sim.sensors import raycast\n"
                    "print(raycast.use_ray_kernels('c'))", env)
    assert asked.stdout.split()[-1] in ("numba", "numpy")
    notes = asked.stderr.strip().splitlines()
    assert notes[0].startswith("note: c unavailable (C compiler 'cc' not found on PATH); "
                               "ray casting uses numba"), asked.stderr
    if HAS_CC:
        compiled, run = _python(RUN, _env(tmp_path / "cache2"), *RUN_ARGS).stdout.split(" ", 1)
        assert compiled == "c" and json.loads(run) == json.loads(during)


@needs_cc
def test_a_failing_compile_falls_back_in_one_line(tmp_path: Path) -> None:
    code = ("from idiotypic_robot.sim.sensors import kernel_loading, raycast\n"
            "_s = dict(kernel_loading.settings(), cflags=['--no-such-flag-at-all'])\n"
            "kernel_loading.settings = lambda: _s\n"
            "print(raycast.use_ray_kernels('c'))\n")
    out = _python(code, _env(tmp_path / "cache"))
    assert out.stdout.split()[-1] in ("numba", "numpy")
    note = out.stderr.strip().splitlines()[0]
    assert note.startswith("note: c unavailable (cc failed on ray_kernels.c: "), out.stderr
    assert not list((tmp_path / "cache").rglob("*.so"))


@needs_cc
def test_an_unwritable_cache_compiles_for_the_process_alone(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    cache.write_text("a file, not a folder")
    out = _python(PREPARE, _env(cache))
    assert out.stdout.split() == ["c", "False"]


@needs_cc
def test_a_damaged_cached_library_is_built_again(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    _python(PREPARE, _env(cache))
    (built,) = (cache / ray_native.CACHE_KIND).glob("*.so")
    built.write_bytes(b"not a shared library")
    out = _python(PREPARE, _env(cache))
    assert out.stdout.split() == ["c", "False"]
    assert built.read_bytes()[:4] == b"\x7fELF"


def test_the_c_source_ships_in_the_package(tmp_path: Path) -> None:
    """The wheel (as pip and colcon install the package) holds the C sources:
    sim/sensors/ray_kernels.c and sim/contacts/raster_kernels.c."""
    src = tmp_path / "src"
    shutil.copytree(PACKAGE, src, ignore=shutil.ignore_patterns("*.egg-info", "__pycache__",
                                                                 "build"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
                    "--no-build-isolation", "-w", str(tmp_path / "dist"), str(src)],
                   check=True, capture_output=True, timeout=300)
    (wheel,) = (tmp_path / "dist").glob("*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "idiotypic_robot/sim/sensors/ray_kernels.c" in names, names
    assert "idiotypic_robot/sim/contacts/raster_kernels.c" in names, names
