"""Node graph speed: a lockstep Maze World run through sim_node, antigen_node, arbiter_node.

In both sensor modes of sim_node (`sensor_rate` tick: every tick; decision: sensor topics only
at arbitration and learning ticks), one after the other in the same run. Measures
- the real-time factor: simulated seconds / wall seconds between the first and the last
  /run/status (published at tick 0, every arbitration tick and at the end; DDS source
  timestamps, so the observer's own delays do not count; the observer does not take every
  /clock, so its own CPU does not slow the graph it measures); target >= 80x with
  sensor_rate decision (issue 10);
- the latency from a /scan's publication to the /cmd_vel that answers it (arbiter_node
  publishes exactly one /cmd_vel per /antigens, antigen_node one /antigens per tick of sensors,
  so the k-th /cmd_vel answers the k-th /scan), from the publishers' source timestamps; target
  <= 5 ms median. Reported over all sensor ticks and over arbitration ticks only (where the
  lockstep sim is idle, waiting for the answer).

Run: .venv/bin/python -m benchmarks graph   (SIM_S=300 by default; env BENCH_GRAPH_SIM_S;
BENCH_GRAPH_MODES=tick,decision)
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import threading
import time

from idiotypic_robot.cli.child_commands import node_command
from idiotypic_robot.cli.supervisor import ProcessGroup, ProcessSpec
from idiotypic_robot.discovery import default_discovery_range
from idiotypic_robot.paths import config_path, world_path
from idiotypic_robot.sim import SimParams

SIM_S = float(os.environ.get("BENCH_GRAPH_SIM_S", "300"))
TARGET_RTF = {"decision": 80.0}  # issue 10: the bar is for the opt-in reduced sensor mode
TARGET_LATENCY_MS = 5.0
READY_TOPIC = "/bench/ready"
READY_SETTLE_S = 0.5


def _observe(sim_s: float) -> dict[str, list[int]]:
    import rclpy
    from geometry_msgs.msg import Twist
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Bool

    from idiotypic_interfaces.msg import RunStatus
    from idiotypic_robot.nodes.common import qos_for

    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=[])
    node = rclpy.create_node("bench_graph", context=ctx)
    deep = QoSProfile(depth=100_000)
    got: dict[str, list[int]] = {"scan": [], "cmd": [], "status": [], "status_t": []}
    done = threading.Event()

    def on_scan(_msg: object, info: dict) -> None:
        got["scan"].append(info["source_timestamp"])

    def on_cmd(_msg: object, info: dict) -> None:
        got["cmd"].append(info["source_timestamp"])

    def on_status(msg: RunStatus, info: dict) -> None:
        got["status"].append(info["source_timestamp"])
        got["status_t"].append(round(msg.time * 1e9))
        if msg.finished or msg.timed_out:
            done.set()

    latched = qos_for("/run/status")
    every_status = QoSProfile(depth=100_000, reliability=latched.reliability,
                              durability=latched.durability, history=latched.history)
    subs = [node.create_subscription(LaserScan, "/scan", on_scan, deep),
            node.create_subscription(Twist, "/cmd_vel", on_cmd, deep),
            node.create_subscription(RunStatus, "/run/status", on_status, every_status)]
    # The sim's tick 0 waits for this: our readers matched with every writer (for a while, as
    # discovery is not symmetric in time), so no message of the run is lost to us.
    ready = node.create_publisher(Bool, READY_TOPIC, qos_for("/world"))
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    deadline = time.monotonic() + 60 + sim_s  # a run far slower than real time is a failure
    matched_since = None
    while not done.is_set() and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
        if matched_since is None and all(s.get_publisher_count() > 0 for s in subs):
            matched_since = time.monotonic()
        elif matched_since is not None and time.monotonic() - matched_since >= READY_SETTLE_S:
            ready.publish(Bool(data=True))
            matched_since = math.inf
    end = time.monotonic() + 1.0
    while time.monotonic() < end:  # the last answers
        ex.spin_once(timeout_sec=0.05)
    ex.shutdown()
    node.destroy_node()
    ctx.try_shutdown()
    got["done"] = [int(done.is_set())]
    return got


def run(sim_s: float = SIM_S, sensor_rate: str = "tick") -> dict[str, float]:
    default_discovery_range()
    os.environ.setdefault("ROS_DOMAIN_ID", str(60 + os.getpid() % 30))
    sim = ["-p", f"world:={world_path('maze.yaml')}", "-p", "lockstep:=true",
           "-p", "real_time_factor:=0.0", "-p", f"timeout:={sim_s!r}",
           "-p", "start_subscribers:=/cmd_vel:2,/scan:2,/run/status:2",
           "-p", f"ready_topic:={READY_TOPIC}"]
    if sensor_rate != "tick":  # a tree without the parameter still runs the default
        sim += ["-p", f"sensor_rate:={sensor_rate}"]
    para = str(config_path("paratope", "P1.csv"))
    specs = [
        ProcessSpec("sim_node", node_command("sim_node", ros_args=sim)),
        ProcessSpec("antigen_node", node_command("antigen_node",
                                                 ros_args=["-p", "use_sim_time:=true"])),
        ProcessSpec("arbiter_node", node_command("arbiter_node", ros_args=[
            "-p", "use_sim_time:=true", "-p", f"paratope_file:={para}"])),
    ]
    quiet = open(os.devnull, "w")  # noqa: SIM115 - closed below
    group = ProcessGroup(specs, stdout=quiet, stderr=sys.stderr)
    group.start()
    try:
        got = _observe(sim_s)
    finally:
        group.stop()
        quiet.close()
    if not got["done"][0]:
        raise RuntimeError("the graph run did not end")
    wall = (got["status"][-1] - got["status"][0]) / 1e9
    simulated = (got["status_t"][-1] - got["status_t"][0]) / 1e9
    if len(got["scan"]) != len(got["cmd"]):  # unpaired: the k-th answer is not the k-th /scan's
        raise RuntimeError(f"the observer got {len(got['scan'])} /scan but {len(got['cmd'])} "
                           "/cmd_vel: messages were lost")
    lat = [(c - s) / 1e6 for s, c in zip(got["scan"], got["cmd"], strict=True)]
    arb = lat[::10] if sensor_rate == "tick" else lat[::2]  # /scan per period: 10 or 2
    return {
        "sensor_rate": sensor_rate,
        "ticks": round(simulated / SimParams.from_yaml().control_dt),
        "scans": len(got["scan"]),
        "answers": len(got["cmd"]),
        "sim_s": simulated,
        "wall_s": wall,
        "rtf": simulated / wall,
        "latency_median_ms": statistics.median(lat),
        "latency_p90_ms": statistics.quantiles(lat, n=10)[-1],
        "latency_arbitration_median_ms": statistics.median(arb),
    }


def main() -> dict[str, float]:
    modes = os.environ.get("BENCH_GRAPH_MODES", "tick,decision").split(",")
    figures = {}
    for mode in modes:
        r = run(sensor_rate=mode)
        figures[f"in-run window: lockstep real-time factor, sensor_rate {mode}"] = \
            round(r["rtf"], 1)
        print(f"lockstep Maze World, sensor_rate {mode}: {r['sim_s']:.0f} simulated s "
              f"({r['ticks']} ticks, {r['scans']} /scan, {r['answers']} /cmd_vel) in "
              f"{r['wall_s']:.2f} wall s")
        target = TARGET_RTF.get(mode)
        if target is None:
            verdict = "no target in this mode"
        else:
            verdict = f"target >= {target:.0f}x: {'ok' if r['rtf'] >= target else 'MISSED'}"
        print(f"  real-time factor: {r['rtf']:.1f}x ({verdict}; in-run window, first to last "
              "/run/status: start-up and shut-down are not in it, see `whole` and `startup`)")
        ok_lat = "ok" if r["latency_median_ms"] <= TARGET_LATENCY_MS else "MISSED"
        print(f"  /scan -> /cmd_vel latency: median {r['latency_median_ms']:.2f} ms, "
              f"p90 {r['latency_p90_ms']:.2f} ms (target median <= {TARGET_LATENCY_MS:.0f} ms: "
              f"{ok_lat}); at arbitration ticks median "
              f"{r['latency_arbitration_median_ms']:.2f} ms")
    return figures


if __name__ == "__main__":
    main()
