"""src/ builds as a ROS 2 workspace with colcon (from the package registry), and the install
tree works the way `ros2 run` uses it: the executable found through the ament index, the
config read from the install's share/, not from this checkout."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

import pytest
from graph_helpers import close, ros_node, spin_until
from process_helpers import terminate

pytestmark = [pytest.mark.slow, pytest.mark.ros]

ROOT = Path(__file__).resolve().parents[1]
VENV = Path(sys.prefix)
PYVER = f"python{sys.version_info.major}.{sys.version_info.minor}"
PACKAGES = ("idiotypic_interfaces", "idiotypic_robot")
PROBE_WORLD = "colcon_probe.yaml"  # exists only in the install's share/, not in the checkout


def console_scripts() -> list[str]:
    """Every executable setup.py declares (the nodes and the `idiotypic` CLI)."""
    text = (ROOT / "src" / "idiotypic_robot" / "setup.py").read_text()
    return re.findall(r'"(\w+) = idiotypic_robot\.[\w.]+:main"', text)


def build_env() -> dict[str, str]:
    """What DEVELOPERS.md says colcon needs here: the venv as the ROS prefix."""
    site = Path(sysconfig.get_paths()["purelib"])
    libs = [str(VENV / "lib"), *sorted(str(p) for p in site.glob("ros_*.libs"))]
    env = dict(os.environ)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    env.update(PATH=f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '')}",
               AMENT_PREFIX_PATH=str(VENV), CMAKE_PREFIX_PATH=str(VENV),
               LD_LIBRARY_PATH=os.pathsep.join(libs))
    return env


@pytest.fixture(scope="module")
def install(tmp_path_factory: pytest.TempPathFactory) -> Path:
    ws = tmp_path_factory.mktemp("colcon_ws")
    # A copy of src/ (symlinked config/ and worlds/ as files): the build writes egg-info and
    # build files next to the sources, which must not land in the checkout.
    shutil.copytree(ROOT / "src", ws / "src", symlinks=False,
                    ignore=shutil.ignore_patterns("*.egg-info", "__pycache__"))
    py = str(VENV / "bin" / "python")
    started = time.monotonic()
    proc = subprocess.run(
        [str(VENV / "bin" / "colcon"), "--log-base", str(ws / "log"), "build",
         "--base-paths", str(ws / "src"), "--build-base", str(ws / "build"),
         "--install-base", str(ws / "install"),
         "--cmake-args", f"-DPython3_EXECUTABLE={py}", "-DPython3_FIND_STRATEGY=LOCATION",
         "-DBUILD_TESTING=OFF"],
        cwd=ws, env=build_env(), capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "2 packages finished" in proc.stdout, proc.stdout[-2000:]
    print(f"colcon build: {time.monotonic() - started:.1f} s")
    return ws / "install"


def run_env(install: Path, base: dict[str, str]) -> dict[str, str]:
    """A sourced workspace's environment (what install/setup.sh sets), minus the shell."""
    env = dict(base)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    prefixes = [install / p for p in reversed(PACKAGES)]
    env["AMENT_PREFIX_PATH"] = os.pathsep.join([*map(str, prefixes), str(VENV)])
    env["PYTHONPATH"] = os.pathsep.join(
        str(p / "lib" / PYVER / "site-packages") for p in prefixes)
    env["LD_LIBRARY_PATH"] = str(install / "idiotypic_interfaces" / "lib")
    env.pop("IDIOTYPIC_ROBOT_SHARE", None)
    return env


def test_install_tree(install: Path) -> None:
    robot = install / "idiotypic_robot"
    scripts = console_scripts()
    assert {"sim_node", "antigen_node", "arbiter_node", "recorder_node",
            "foxglove_node"} <= set(scripts)
    for exe in scripts:
        path = robot / "lib" / "idiotypic_robot" / exe
        assert path.is_file() and os.access(path, os.X_OK), path
    share = robot / "share" / "idiotypic_robot"
    assert (share / "package.xml").is_file()
    for sub in ("config/params/sim.yaml", "config/foxglove/idiotypic_robot.json",
                "worlds/maze.yaml"):
        assert (share / sub).is_file(), sub
    # `ros2 launch idiotypic_robot idiotypic.launch.py`: the file test_launch_file.py checks,
    # naming the graph's three nodes.
    launch_file = share / "launch" / "idiotypic.launch.py"
    source = ROOT / "src" / "idiotypic_robot" / "launch" / "idiotypic.launch.py"
    assert launch_file.read_text() == source.read_text()
    for node in ("sim_node", "antigen_node", "arbiter_node"):
        assert f'"{node}"' in launch_file.read_text(), node
    for pkg in PACKAGES:
        marker = install / pkg / "share" / "ament_index" / "resource_index" / "packages" / pkg
        assert marker.is_file(), marker
    module = (install / "idiotypic_interfaces" / "lib" / PYVER / "site-packages"
              / "idiotypic_interfaces" / "msg")
    assert (module / "_arbiter_state.py").is_file()


def test_installed_packages_import_from_the_install(install: Path, tmp_path: Path) -> None:
    code = ("import idiotypic_robot, idiotypic_interfaces.msg as m; "
            "from idiotypic_robot.paths import share_dir; m.ArbiterState(); "
            "print(idiotypic_robot.__file__); print(m.__file__); print(share_dir())")
    out = subprocess.run([str(VENV / "bin" / "python"), "-c", code], cwd=tmp_path,
                         env=run_env(install, dict(os.environ)), capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    lines = out.stdout.split()
    assert all(line.startswith(str(install)) for line in lines), lines


def test_sim_node_runs_from_the_install(install: Path, tmp_path: Path,
                                        ros_env: dict[str, str]) -> None:
    from visualization_msgs.msg import MarkerArray

    share = install / "idiotypic_robot" / "share" / "idiotypic_robot"
    shutil.copy(share / "worlds" / "maze.yaml", share / "worlds" / PROBE_WORLD)
    assert not (ROOT / "worlds" / PROBE_WORLD).exists()
    env = run_env(install, ros_env)
    # As `ros2 run idiotypic_robot sim_node` resolves it: the prefix from the ament index.
    prefix = subprocess.run(
        [str(VENV / "bin" / "python"), "-c", "from ament_index_python.packages import "
         "get_package_prefix; print(get_package_prefix('idiotypic_robot'))"],
        env=env, capture_output=True, text=True, timeout=60, check=True).stdout.strip()
    assert prefix == str(install / "idiotypic_robot")
    exe = Path(prefix) / "lib" / "idiotypic_robot" / "sim_node"
    # A world that only the install has, given relative to an empty folder: found only if
    # the node reads the install's share/.
    proc = subprocess.Popen([str(exe), "--ros-args", "-p", f"world:=worlds/{PROBE_WORLD}"],
                            cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    ctx, node, ex = ros_node("colcon_probe")
    got: list[MarkerArray] = []
    try:
        from idiotypic_robot.nodes.common import QOS_LATCHED

        node.create_subscription(MarkerArray, "/world", got.append, QOS_LATCHED)
        assert spin_until(ex, lambda: bool(got) or proc.poll() is not None, 60), \
            "no /world from the installed sim_node"
        assert proc.poll() is None, proc.communicate()[0][-2000:]
        assert len(got[0].markers) > 0
    finally:
        terminate(proc, 15)
        close(ctx, node, ex)
