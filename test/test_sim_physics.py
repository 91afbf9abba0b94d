"""Robot motion under every contact model (sim.yaml contact_model): no tunnelling at 2 m/s,
the stall flag, doorway closing, determinism, on the aria-p3dx profile's body and commands.
Ramped stage-only behaviour: test_sim_contacts.py; Stage 2.0.1's: test_sim_stage201.py."""

import hashlib
import math
import subprocess
import sys

import numpy as np
import pytest
from test_sim_world import ARIA as PARAMS
from test_sim_world import small_world_doc

from idiotypic_robot.paths import world_path
from idiotypic_robot.sim import Simulator, load_world
from idiotypic_robot.sim.params import CONTACT_MODELS
from idiotypic_robot.sim.world.files import parse_world

EXACT = {"motion_noise_std": 0.0, "turn_noise_std": 0.0}  # kinematics checked analytically


def sim_at(x, y, yaw_deg, obstacles=(), seed=0, **param_changes):
    doc = small_world_doc()
    doc["start"] = {"x": x, "y": y, "yaw_deg": yaw_deg}
    doc["obstacles"] = list(obstacles)
    params = type(PARAMS).profile("aria-p3dx", **{**EXACT, **param_changes})
    return Simulator(parse_world(doc, "t.yaml", params), params, seed)


@pytest.fixture(params=CONTACT_MODELS)
def model(request):
    return request.param


# The ramped models (wheel speeds ramp; a zero command clears stall once the wheels stop).
# Stage 2.0.1's unramped model keeps stall under a zero command: test_sim_stage201.py.
@pytest.fixture(params=[m for m in CONTACT_MODELS if not m.startswith("stage-2.0.1")])
def ramped_model(request):
    return request.param


def drive(sim, v, w, ticks):
    out = []
    for _ in range(ticks):
        sim.step(v, w)
        out.append(sim.pose)
    return out


HALF_L = PARAMS.robot_length / 2


@pytest.mark.parametrize(("name", "x", "y", "yaw", "obstacles", "limit"), [
    # outer wall (0.2 m), inner face at x = 0.1
    ("outer wall", 3.0, 3.0, 180.0, [], lambda x, y: x > 0.1 + HALF_L - 0.01),
    # partition (0.15 m), face at x = 4.925, away from the doorway
    ("partition", 2.0, 0.8, 0.0, [], lambda x, y: x < 4.925 - HALF_L + 0.01),
    # an angled approach to the outer wall (face y = 3.9)
    ("outer wall 60 deg", 2.0, 2.0, 60.0, [], lambda x, y: y < 3.9 - PARAMS.robot_width / 2),
    ("box", 1.0, 1.0, 0.0, [{"type": "box", "center": [3.5, 1.0], "size": [0.3, 0.8],
                             "yaw_deg": 0.0}], lambda x, y: x < 3.35 - HALF_L + 0.01),
    ("cylinder", 1.0, 1.0, 0.0, [{"type": "cylinder", "center": [3.5, 1.0], "radius": 0.15}],
     lambda x, y: x < 3.35 - HALF_L + 0.01),
    # the goal board is only 0.05 m thick: x = 7.975 on the approach side
    ("goal board", 3.5, 2.0, 0.0, [], lambda x, y: x < 7.975 - HALF_L + 0.01),
])
def test_no_tunnelling_at_top_speed(name, x, y, yaw, obstacles, limit, model):
    sim = sim_at(x, y, yaw, obstacles, contact_model=model)
    poses = drive(sim, 2.0, 0.0, 40)
    assert all(limit(px, py) for px, py, _ in poses), name
    assert sim.stalled, name


def test_no_tunnelling_through_a_closed_doorway(model):
    sim = sim_at(3.5, 2.0, 0.0, contact_model=model)
    # through the doorway at a walk, then far enough for the blocking line to close
    for _ in range(200):
        sim.step(0.8, 0.0)
        if sim.doorways_passed:
            break
    assert sim.doorways_passed == 1 and sim.room == "B"
    x_closed = sim.pose[0]
    assert x_closed > 5.025 + PARAMS.robot_radius
    # turn round, ram the (0.05 m) blocking line at 2 m/s
    for _ in range(60):
        sim.step(0.0, math.pi / 2)
        if abs(abs(sim.pose[2]) - math.pi) < 0.02:
            break
    poses = drive(sim, 2.0, 0.0, 40)
    assert min(px for px, _, _ in poses) > 5.025 + HALF_L - 0.01
    assert sim.stalled
    assert sim.closed_lines == (((5.0, 1.5), (5.0, 2.5)),)


def test_stall_flag(ramped_model):
    sim = sim_at(2.0, 0.8, 0.0, contact_model=ramped_model)
    drive(sim, 0.6, 0.0, 5)
    assert not sim.stalled  # moving freely
    v, _ = sim.velocity
    assert v == pytest.approx(0.6, rel=1e-3)
    drive(sim, 0.6, 0.0, 60)  # now pressed against the partition
    assert sim.stalled
    assert sim.velocity[0] == pytest.approx(0.0, abs=0.05)
    assert sim.sense().stalled
    drive(sim, 0.0, 0.0, 3)  # no motion commanded (once the wheels have ramped down): no stall
    assert not sim.stalled
    drive(sim, -0.5, 0.0, 5)  # backing away is free
    assert not sim.stalled
    assert sim.pose[0] < 4.925 - HALF_L - 0.05


def test_acceleration_limit_and_turning(ramped_model):
    sim = sim_at(2.5, 2.0, 0.0, contact_model=ramped_model)
    sim.step(2.0, 0.0)
    v, _ = sim.velocity
    assert v == pytest.approx(PARAMS.max_linear_accel * PARAMS.control_dt, rel=1e-6)
    sim = sim_at(2.5, 2.0, 0.0, contact_model=ramped_model)
    drive(sim, 0.0, 1.0, 20)  # 2 s at 1 rad/s after a 0.125 s ramp
    ramp = 1.0 / PARAMS.max_angular_accel
    # (pymunk moves bodies before solving joints: the robot lags the drive by one substep;
    # the stage model integrates the wheel speeds exactly)
    assert sim.pose[2] == pytest.approx(2.0 - ramp / 2, abs=2 * PARAMS.substep_dt)
    assert sim.pose[:2] == pytest.approx((2.5, 2.0), abs=1e-6)


def test_finish_after_all_doorways(model):
    sim = sim_at(3.5, 2.0, 0.0, contact_model=model)
    areas = []
    for _ in range(200):
        sim.step(0.5, 0.0)
        areas.append(sim.goal_area())
        if sim.finished:
            break
    assert sim.finished and sim.doorways_passed == 1 and sim.room == "B"
    assert sim.goal_area() > 1000
    assert max(areas[:-1]) <= 1000
    assert sim.time == pytest.approx(sim.tick * 0.1)


def run_trace(world_file, seed, model, ticks=300):
    params = type(PARAMS).profile("aria-p3dx", contact_model=model)
    world = load_world(world_file, params)
    sim = Simulator(world, params, seed)
    cmd = np.random.default_rng(7)
    h = hashlib.sha256()
    for t in range(ticks):
        if t % 10 == 0:
            v, w = cmd.uniform(-0.5, 2.0), cmd.uniform(-1.5, 1.5)
        sim.step(v, w)
        f = sim.sense()
        h.update(np.array(sim.pose).tobytes())
        h.update(f.ranges.tobytes())
        h.update(f.rear.tobytes())
        h.update(repr(f.blobs).encode())
        h.update(bytes([sim.stalled]))
    return h.hexdigest()


def test_deterministic_in_process_and_across_processes(model):
    maze = str(world_path("maze.yaml"))
    a = run_trace(maze, 3, model)
    assert a == run_trace(maze, 3, model)
    assert a != run_trace(maze, 4, model)  # the seed changes the sensor noise
    code = ("import sys; sys.path.insert(0, 'test'); from test_sim_physics import run_trace;"
            f" print(run_trace({maze!r}, 3, {model!r}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=str(world_path().parent))
    assert out.stdout.strip() == a


def test_noise_depends_only_on_seed_and_tick():
    a = sim_at(2.5, 2.0, 90.0, seed=5)
    b = sim_at(2.5, 2.0, 90.0, seed=5)
    for _ in range(10):
        a.step(0.0, 0.0)
        a.sense()  # a senses every tick, b only at the end
    b_frames = [b.step(0.0, 0.0) for _ in range(10)]
    assert b_frames == [None] * 10
    assert np.array_equal(a.sense().ranges, b.sense().ranges)
    assert a.sense() is a.sense()  # cached within a tick
    c = sim_at(2.5, 2.0, 90.0, seed=5)
    c.step(0.0, 0.0)
    assert not np.array_equal(c.sense().ranges, a.sense().ranges)  # another tick, other noise


def test_actuation_noise_follows_the_seed(model):
    noisy = {"motion_noise_std": 0.05, "turn_noise_std": 0.05, "contact_model": model}
    a = drive(sim_at(2.0, 2.0, 0.0, seed=1, **noisy), 0.5, 0.2, 30)
    b = drive(sim_at(2.0, 2.0, 0.0, seed=1, **noisy), 0.5, 0.2, 30)
    c = drive(sim_at(2.0, 2.0, 0.0, seed=2, **noisy), 0.5, 0.2, 30)
    exact = drive(sim_at(2.0, 2.0, 0.0, seed=1, contact_model=model), 0.5, 0.2, 30)
    assert a == b
    assert a[-1] != c[-1] and a[-1] != exact[-1]
    assert math.dist(a[-1][:2], exact[-1][:2]) < 0.2  # noise, not a different motion


def test_actuation_noise_leaves_a_stopped_robot_still(model):
    sim = sim_at(2.0, 2.0, 0.0, seed=1, motion_noise_std=0.05, turn_noise_std=0.05,
                 contact_model=model)
    start = sim.pose
    drive(sim, 0.0, 0.0, 30)
    assert sim.pose == start


def test_a_commanded_stop_brakes_at_the_stop_deceleration(model):
    sim = sim_at(2.0, 2.0, 0.0, contact_model=model)
    drive(sim, 2.0, 0.0, 8)  # up to full speed
    assert sim.velocity[0] == pytest.approx(2.0, rel=1e-3)
    drive(sim, 0.0, 0.0, 1)  # one 0.1 s tick at 20 m/s^2
    assert sim.velocity[0] == pytest.approx(0.0, abs=1e-6)
