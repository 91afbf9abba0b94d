"""Bad parameters stop a node at start with exit status 2 and one line naming the parameter."""

from __future__ import annotations

import subprocess
import sys

import pytest
from graph_helpers import FakeSim, spin_until

CASES = [
    ("sim_node", ["-p", "real_time_factor:=-1.0"], "real_time_factor"),
    ("sim_node", ["-p", "lockstep:=maybe"], "lockstep"),
    ("sim_node", ["-p", "world:=/no/such/world.yaml"], "world"),
    ("sim_node", ["-p", "laser_beams:=2.5"], "laser_beams"),
    ("sim_node", ["-p", "sensor_rate:=sometimes"], "sensor_rate"),
    ("sim_node", ["-p", "sensor_rate:=decision"], "sensor_rate"),  # needs lockstep:=true
    ("antigen_node", ["-p", "object_distance:=-0.5"], "object_distance"),
    ("antigen_node", ["-p", "learning_offset:=12"], "learning_offset"),
    ("antigen_node", ["-p", "rear_sonars:=[3, 3]"], "rear_sonars"),
    ("antigen_node", ["-p", "rear_sonars:=[2, 8]"], "rear_sonars"),
    ("sim_node", ["-p", "contact_model:=bullet"], "contact_model"),
    ("arbiter_node", ["-p", "slow_penalty_fraction:=1.0"], "slow_penalty_fraction"),
    ("arbiter_node", ["-p", "system:=S9"], "system"),
    ("arbiter_node", ["-p", "k1:=high"], "k1"),
    ("arbiter_node", ["-p", "paratope_file:=/no/such.csv"], "/no/such.csv"),
    ("arbiter_node", ["-p", "no_such_parameter:=1"], "no_such_parameter"),
    ("arbiter_node", ["-p", "idiotope:=sometimes"], "idiotope"),
    ("arbiter_node", ["-p", "system:=S1", "-p", "idiotope:=variable"], "S1 has no network"),
    ("arbiter_node", ["-p", "idiotope_decay:=1.0"], "idiotope_decay"),
]


@pytest.mark.parametrize(("node", "args", "named"), CASES)
def test_bad_parameter_exits_2_naming_it(
    ros_env: dict[str, str], node: str, args: list[str], named: str
) -> None:
    cmd = [sys.executable, "-m", f"idiotypic_robot.nodes.{node}", "--ros-args", *args]
    out = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, out.stderr
    assert named in lines[0] and "Traceback" not in out.stderr


def test_launch_bad_input_exits_2(ros_env: dict[str, str]) -> None:
    cmd = [sys.executable, "-m", "idiotypic_robot.cli.main", "launch", "--world",
           "/no/such/world.yaml", "--paratope", "config/paratope/P1.csv"]
    out = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "world.yaml" in lines[0], out.stderr


def test_launch_refuses_a_variable_idiotope_with_s1(ros_env: dict[str, str]) -> None:
    cmd = [sys.executable, "-m", "idiotypic_robot.cli.main", "launch", "--world",
           "worlds/maze.yaml", "--paratope", "config/paratope/P1.csv", "--system", "S1",
           "--idiotope", "variable"]
    out = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert out.returncode == 2 and len(lines) == 1 and "S1 has no network" in lines[0], out.stderr


def test_rear_sonars_parameter_selects_the_blocked_behind_mean(ros_env: dict[str, str]) -> None:
    """antigen_node's rear_sonars (a ROS int[] over the antigens.yaml default) is the one the
    'blocked behind' mean is taken over."""
    with FakeSim(ros_env, ["-p", "rear_sonars:=[3, 4]"]) as sim:
        sim.publish_tick(1, 0, [3.0] * 361, [0.1 if i in (3, 4) else 4.0 for i in range(8)])
        assert spin_until(sim.ex, lambda: len(sim.got) == 1, 20), "no /antigens"
        assert sim.got[0].rear_mean == pytest.approx(0.1, abs=1e-6)  # sonars 3 and 4 only
        assert sim.got[0].presenting[6] and sim.got[0].dominant == 6
