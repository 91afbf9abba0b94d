"""`idiotypic launch --record` on a Maze World lockstep run: nothing lost, report = summary,
replay into fresh antigen/arbiter nodes reproduces the recorded selections, also from a bag
whose recorder lagged on one topic.

One recorded whole run (graph_helpers.FINISHING_RUN, start to goal, as fast as lockstep goes)
per sensor mode of sim_node (`sensor_rate` tick, and decision: sensor topics only at
arbitration and learning ticks, which the run metadata says) is shared by the module's tests.
"""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from conftest import DomainLease, _start_slot
from graph_helpers import FINISHING_RUN
from replay_helpers import SENSORS, Replay, lagged_copy, replay_into_fresh_nodes, state_key

from idiotypic_robot.bag.play import PlayOptions
from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.cli.main import main
from idiotypic_robot.discovery import default_discovery_range
from idiotypic_robot.params.table import SENSOR_AT_DECISIONS, SENSOR_EVERY_TICK, SENSOR_RATES
from idiotypic_robot.paths import config_path, world_path

BIN = Path(sys.executable).parent
PARATOPE = config_path("paratope", f"{FINISHING_RUN['paratope']}.csv")  # the recorded run's
SEED = FINISHING_RUN["seed"]
SYSTEM = FINISHING_RUN["system"]
TIMEOUT_S = 600.0  # simulated seconds at most: the recorded run is expected to finish before
PUBLISHED_LOG = "published per topic:"


@dataclass
class Recorded:
    bag: Path
    summary: dict[str, Any]
    published: dict[str, int]  # the sim's own count of what it sent, per topic
    stderr: str
    sensor_rate: str

    def sensor_ticks(self) -> int:
        """Ticks whose sensor topics were published."""
        ticks = tick_count(self.summary)
        if self.sensor_rate == SENSOR_EVERY_TICK:
            return ticks
        return len(expected_states(ticks))


def launch_args(bag: Path | None = None, sensor_rate: str = SENSOR_EVERY_TICK) -> list[str]:
    args = ["launch", "--world", str(world_path("maze.yaml")), "--system", SYSTEM,
            "--paratope", str(PARATOPE), "--seed", str(SEED), "--lockstep",
            "--real-time-factor", "0", "--timeout", str(TIMEOUT_S), "--json",
            "--sensor-rate", sensor_rate]
    return args + (["--record", str(bag)] if bag is not None else [])


def tick_count(summary: dict[str, Any]) -> int:
    """Control ticks the sim published (0 .. t*10-1; the run ended at simulated time t)."""
    return round(summary["t"] * 10)


def expected_states(ticks: int) -> list[tuple[int, int]]:
    """(period, phase) of every arbitration (tick % 10 == 0) and learning (== 5) point."""
    return [(k // 10, 0 if k % 10 == 0 else 1) for k in range(ticks) if k % 10 in (0, 5)]


@pytest.fixture(scope="module", params=SENSOR_RATES)
def recorded(tmp_path_factory: pytest.TempPathFactory, request: pytest.FixtureRequest
             ) -> Recorded:
    lease = DomainLease(_start_slot())
    try:
        env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), PYTHONUNBUFFERED="1")
        default_discovery_range(env)
        env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
        bag = tmp_path_factory.mktemp("record") / "run.mcap"
        proc = subprocess.run([str(BIN / "idiotypic"), *launch_args(bag, request.param)], env=env,
                              capture_output=True, text=True, timeout=180)
    finally:
        lease.close()
    assert proc.returncode == 0, proc.stderr[-3000:]
    warnings = "\n".join(x for x in proc.stderr.splitlines() if "WARN" in x or "ERROR" in x)
    assert '"finished":true' in proc.stdout, (
        f"the recorded run should be a whole run, to the goal; warnings:\n{warnings[-3000:]}")
    line = next(x for x in proc.stderr.splitlines() if PUBLISHED_LOG in x)
    published = json.loads(line.split(PUBLISHED_LOG, 1)[1])
    return Recorded(bag, json.loads(proc.stdout.strip().splitlines()[-1]), published,
                    proc.stderr, request.param)


def test_every_published_message_is_in_the_bag(recorded: Recorded) -> None:
    with BagReader(recorded.bag) as reader:
        info = reader.info()
        states = [(m.period, m.phase) for _raw, m in reader.decoded(["/arbiter/state"])]
        assert reader.metadata["idiotypic_run"]["sensor_rate"] == recorded.sensor_rate
    counts = {t: i.count for t, i in info.topics.items()}
    assert info.recovery.complete
    # The sim's own count of what it sent (source), per topic, equals what the bag holds.
    assert set(recorded.published) >= {*SENSORS, "/run/status", "/world"}
    for topic, sent in recorded.published.items():
        assert counts.get(topic) == sent, (topic, counts.get(topic), sent)
    ticks = tick_count(recorded.summary)
    assert recorded.published["/odom"] == recorded.published["/clock"] == ticks + 1
    for topic in SENSORS[1:]:
        if topic != "/odom":
            assert recorded.published[topic] == recorded.sensor_ticks(), topic
    # The arbiter's states: in lockstep the sim waited for one per arbitration and learning
    # point, so each (period, phase) is there exactly once.
    assert Counter(states) == Counter(expected_states(ticks))
    assert recorded.summary["periods"] == len({p for p, _ in expected_states(ticks)})
    assert counts["/antigens"] == recorded.sensor_ticks()  # one per complete tick of sensors
    assert counts["/tf"] == counts["/odom"] and counts["/tf_static"] == 1


def test_launch_shows_its_progress(recorded: Recorded) -> None:
    """stderr is not a terminal here: a line every progress_every simulated seconds."""
    import re

    from idiotypic_robot.params.table import LAUNCH

    every = LAUNCH.load()["progress_every"]
    pattern = re.compile(r"\[launch\] t = (\d+\.\d) s \| x(\d+\.\d\d|-) real time \| "
                         r"room [A-F] \| doorways \d+ \| stalls \d+")
    lines = [x for x in recorded.stderr.splitlines() if x.startswith("[launch] t = ")]
    assert all(pattern.fullmatch(x) for x in lines), lines
    times = [float(pattern.fullmatch(x)[1]) for x in lines]  # type: ignore[index]
    assert len(times) == int(recorded.summary["t"] // every)
    # the monitor looks every poll interval: a fast run may have moved on a little
    assert all(n * every <= t < (n + 0.5) * every for n, t in enumerate(times, 1)), times


def test_bag_report_equals_the_launch_summary(recorded: Recorded, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "report"
    assert main(["bag", "report", str(recorded.bag), "--out", str(out)]) == 0
    noted = "sensor_rate decision" in capsys.readouterr().err
    assert noted == (recorded.sensor_rate == SENSOR_AT_DECISIONS)
    report = json.loads((out / "summary.json").read_text())
    live = recorded.summary
    assert live["finished"] and live["t"] < TIMEOUT_S
    for key in ("selections", "t", "stalls", "score", "rates", "long_stall_sequences",
                "long_stall_summary", "stall_selections", "finished", "world", "seed",
                "system", "final_paratope", "final_concentrations", "doorways_passed"):
        assert report[key] == live[key], key
    assert len(report["trajectory"]) == len(live["trajectory"])
    for a, b in zip(report["trajectory"], live["trajectory"], strict=True):
        assert a[0] == b[0] and a[4] == b[4]
        assert a[1:4] == pytest.approx(b[1:4], abs=2e-4)  # yaw via the quaternion
    for name in ("trajectory.png", "timeline.png", "concentrations.png"):
        assert (out / name).read_bytes().startswith(b"\x89PNG")


def test_bag_info_of_the_recording(recorded: Recorded, capsys: pytest.CaptureFixture[str]
                                   ) -> None:
    assert main(["bag", "info", str(recorded.bag)]) == 0
    text = capsys.readouterr().out
    assert "Profile:           ros2" in text
    assert "Topic: /scan" in text and f"Count: {recorded.sensor_ticks()} " in text
    assert (f"Run:               world maze, system {SYSTEM}, seed {SEED}, paratope "
            f"{PARATOPE.name}, lockstep True, sensor_rate {recorded.sensor_rate}\n") in text


def test_the_metadata_gives_the_value_used_for_every_option(recorded: Recorded) -> None:
    """Options left at their defaults are recorded with the values the nodes ran with."""
    from idiotypic_robot.core.config import network_params

    with BagReader(recorded.bag) as reader:
        meta = reader.info().metadata["idiotypic_run"]
    net = network_params(system=SYSTEM)
    assert meta == {
        "world": "maze", "world_file": str(world_path("maze.yaml")), "seed": str(SEED),
        "system": SYSTEM, "weak": "False", "idiotope": net.idiotope,
        "paratope_file": str(PARATOPE), "lockstep": "True",
        "sensor_rate": recorded.sensor_rate, "timeout": repr(TIMEOUT_S),
        "real_time_factor": "0.0", "ros_domain_id": meta["ros_domain_id"],
        "k1": repr(net.k1), "b": repr(net.b), "k2": repr(net.k2)}
    assert meta["ros_domain_id"].isdigit()


def test_log_time_is_the_simulated_time_of_publication(recorded: Recorded) -> None:
    """Every stamped message of the lockstep run is logged at its own stamp (the sim waited
    for the arbitration answer of a tick before the next /clock), so a replay by log time is
    even. A learning point's state is the exception: the sim runs on while the arbiter scores
    it, so it is logged at most until the next arbitration tick."""
    from idiotypic_interfaces.msg import ArbiterState
    from idiotypic_robot.params.table import default

    stamped = ["/odom", "/scan", "/blobs", "/arbiter/state", "/run/status"]
    run_on_ns = round((default("arbitration_every") - default("learning_offset"))
                      / default("control_rate") * 1e9)
    with BagReader(recorded.bag) as reader:
        pairs = [(raw.topic, raw.log_time_ns, m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
                  raw.topic == "/arbiter/state" and m.phase == ArbiterState.PHASE_LEARN)
                 for raw, m in reader.decoded(stamped)]
    assert {t for t, _, _, _ in pairs} == set(stamped)
    assert [(t, log) for t, log, stamp, learn in pairs if not learn and log != stamp] == []
    learned = [log - stamp for _t, log, stamp, learn in pairs if learn]
    assert learned and all(0 <= lag <= run_on_ns for lag in learned), (min(learned),
                                                                       max(learned))


QUIET_LOAD = 3.0  # 1-minute load average up to which replay holds 5 ms on 2 cores (measured)
# Share of the playback's wall time in which some task of the machine waited for a CPU (Linux
# pressure stall information) up to which the machine counts as quiet. Measured on the 2 cores:
# 0.004-0.006 with nothing else running (6 plays), 0.32 beside two busy loops.
QUIET_PRESSURE = 0.05
RECEIVED_SLACK = 4.0  # arrivals: the player's bound times this (the receiver's scheduling)
CPU_PRESSURE = Path("/proc/pressure/cpu")


def cpu_waited_us() -> int | None:
    """Microseconds for which some task has waited for a CPU since boot; None without PSI."""
    try:
        some = CPU_PRESSURE.read_text().splitlines()[0]
    except OSError:
        return None
    return int(some.rsplit("total=", 1)[1])


@pytest.mark.alone
def test_replay_by_log_time_is_smooth(recorded: Recorded, ros_env: dict[str, str]) -> None:
    """Played at rate 1, /odom (one per 0.1 s tick) is sent (DDS source timestamps: the
    player's part) every 0.1 s within 5 ms while the machine is otherwise quiet, else 50 ms;
    it arrives (DDS receive timestamps, taken by the middleware's receive thread) within
    RECEIVED_SLACK times that. Quiet: tasks waited for a CPU at most QUIET_PRESSURE of the
    playback's time (where the kernel says: /proc/pressure/cpu; else the 1-minute load average
    at most QUIET_LOAD). `make test` runs this test alone, after the others (marker `alone`):
    beside another suite worker a sent gap of 6.3 ms was seen.

    The player reads the bag on a thread of its own and keeps the garbage collector out of
    its deadlines (bag/pacing.py); before that, a chunk parsed or a full collection on the
    playing thread made /odom 0.25-0.6 s late at load average 5-12. Measured with this
    change (pytest under nice 10 on the 2 shared cores; largest sent / received deviation):
    load 1.7-3.7: 0.04-0.13 / 0.10-3.07 ms (7 runs); load 4.0-4.2: 0.46 / 5.33, 4.18 / 7.84
    and 40.45 / 33.96 ms: the receiver's and the player's wake-ups wait for the CPU."""
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor

    with BagReader(recorded.bag) as reader:
        info = reader.info()
    played = 2.5  # s of the run's end
    load_before = os.getloadavg()[0]
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("replay_timing", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    received: list[int] = []
    sent: list[int] = []

    def on_odom(_raw: bytes, info: dict[str, int]) -> None:
        received.append(info["received_timestamp"])
        sent.append(info["source_timestamp"])

    node.create_subscription(Odometry, "/odom", on_odom, 100, raw=True)
    waited_before, wall_before = cpu_waited_us(), time.monotonic()
    try:
        play = subprocess.Popen(
            [str(BIN / "idiotypic"), "bag", "play", str(recorded.bag), "--topics", "/odom",
             "--start-offset", f"{info.duration_s - played:.3f}", "--no-progress",
             "--wait-for-subscribers", "20", "--delay", "0.5"],
            env=ros_env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60
        while play.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        err = play.communicate(timeout=10)[1]
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    waited_after, wall_after = cpu_waited_us(), time.monotonic()
    assert play.returncode == 0, err
    gaps = [(b - a) / 1e9 for a, b in itertools.pairwise(received)]
    sent_gaps = [(b - a) / 1e9 for a, b in itertools.pairwise(sent)]
    assert len(gaps) >= 20, err
    if waited_before is not None and waited_after is not None:
        pressure = (waited_after - waited_before) / 1e6 / (wall_after - wall_before)
        busy, why = pressure > QUIET_PRESSURE, f"CPU pressure {pressure:.3f}"
    else:
        load = max(load_before, os.getloadavg()[0])
        busy, why = load > QUIET_LOAD, f"load average {load:.2f}"
    bound = 0.05 if busy else 0.005
    # What arrives also waits for this receiver's process to be scheduled (one received gap of
    # 9.0 ms with every sent gap within 5 ms was seen beside another suite worker).
    received_bound = bound * RECEIVED_SLACK
    print(f"/odom gaps - 0.1 s, largest: sent {max(abs(g - 0.1) for g in sent_gaps) * 1e3:.2f} ms,"
          f" received {max(abs(g - 0.1) for g in gaps) * 1e3:.2f} ms ({len(gaps)} gaps, {why}, "
          f"bound {bound * 1e3:g} ms)")
    assert max(abs(g - 0.1) for g in sent_gaps) < bound, (sent_gaps, why)
    assert max(abs(g - 0.1) for g in gaps) < received_bound, (gaps, why)


def _replay(recorded: Recorded, bag: Path, ros_env: dict[str, str]
            ) -> tuple[list[tuple[Any, ...]], Replay]:
    with BagReader(recorded.bag) as reader:
        expected = [state_key(m) for _r, m in reader.decoded(["/arbiter/state"])]
    assert len(expected) == len(expected_states(tick_count(recorded.summary)))
    return expected, replay_into_fresh_nodes(bag, ros_env, PARATOPE, SYSTEM, len(expected))


def test_replay_into_fresh_nodes_reproduces_the_selections(
    recorded: Recorded, ros_env: dict[str, str]
) -> None:
    expected, replay = _replay(recorded, recorded.bag, ros_env)
    report = "\n".join([replay.player_err, *replay.node_errs])
    assert "pacing stopped" not in replay.player_err, report
    assert replay.states == expected, report


def test_paced_replay_outlasts_a_recorder_that_lagged_on_one_topic(
    recorded: Recorded, ros_env: dict[str, str], tmp_path: Path
) -> None:
    # /odom written 1 s of run time further behind than the player re-sorts: each tick's
    # answer needs its /odom, which comes in the file after messages held for that answer.
    lagged = tmp_path / "lagged.mcap"
    lag_ns = round((PlayOptions.pace_window + 1.0) * 1e9)
    assert lagged_copy(recorded.bag, lagged, "/odom", lag_ns) == tick_count(recorded.summary) + 1
    expected, replay = _replay(recorded, lagged, ros_env)
    report = "\n".join([replay.player_err, *replay.node_errs])
    assert "pacing stopped" not in replay.player_err, report
    assert "sent ahead of their place in the file" in replay.player_err, report
    assert replay.states == expected, report


def test_unwritable_record_path_fails_before_any_node_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("x")
    started = time.monotonic()
    code = main(launch_args(not_a_folder / "run.mcap"))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "bag output" in err[0], err
    assert time.monotonic() - started < 5.0  # refused before any node was started
