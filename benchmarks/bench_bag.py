"""Bag speed: messages per second the recorder keeps up with, and `bag play --rate 10` timing.

1. Throughput: a publisher with KEEP_ALL reliable QoS (it cannot drop, so it waits for the
   slowest reader) sends LaserScans (361 beams, like /scan) as fast as it can to
   recorder_node; the bag's receive times give the sustained rate, and the count shows none
   was lost.
2. Lossless at the graph's QoS: the graph publishers' KEEP_LAST 10 at fixed rates
   (BENCH_BAG_RATES, default 1000,2000,3000 msg/s); counts published vs in the bag.
3. Play timing: a 100 Hz, 20 s bag replayed at --rate 10 in-process; lateness of each
   message against its schedule (median, 99th percentile, max).
4. The graph: the fastest lockstep Maze World S3 run (`idiotypic launch --lockstep
   --real-time-factor 0 --record`, BENCH_BAG_GRAPH_TIMEOUT simulated s, default the full
   1200); messages per wall second recorded (from the recorder's "ready" to the sim's end of
   run log line) and, per topic, the sim's own published count against the bag's.
"""

from __future__ import annotations

import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from idiotypic_robot.discovery import default_discovery_range
from idiotypic_robot.lifetime import PARENT_ENV

BIN = Path(sys.executable).parent
DOMAIN = os.environ.get("BENCH_BAG_DOMAIN", "97")


def _env() -> dict[str, str]:
    env = dict(os.environ)
    default_discovery_range(env)
    env["ROS_DOMAIN_ID"] = DOMAIN
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    return env


def _scan(i: int) -> object:
    from sensor_msgs.msg import LaserScan

    msg = LaserScan()
    msg.header.stamp.sec = i
    msg.header.frame_id = "laser"
    msg.ranges = [float(i % 8)] * 361
    return msg


def record(count: int, keep_all: bool, rate: float | None, folder: Path) -> tuple[float, int]:
    """(receive rate in msg/s, messages in the bag) for `count` scans sent to the recorder."""
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import LaserScan

    from idiotypic_robot.bag.reader import BagReader

    bag = folder / f"bench-{'all' if keep_all else 'last'}-{time.monotonic_ns()}.mcap"
    # Started after earlier rounds' ROS threads: it arms itself to die with the benchmark.
    rec = subprocess.Popen(
        [str(BIN / "recorder_node"), "--ros-args", "-p", f"output:={bag}", "-p",
         "all_topics:=false", "-p", "topics:=[/bench]", "-p", "tf_from_odom:=false"],
        env={**_env(), PARENT_ENV: str(os.getpid())}, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("bench_bag_pub", context=context)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST)
    pub = node.create_publisher(LaserScan, "/bench", qos)
    try:
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() == 0:
            if time.monotonic() > deadline or rec.poll() is not None:
                raise RuntimeError("recorder_node did not subscribe")
            time.sleep(0.05)
        msgs = [_scan(i) for i in range(count)]
        start = time.perf_counter()
        for i, msg in enumerate(msgs):
            pub.publish(msg)
            if rate is not None:
                due = start + (i + 1) / rate
                while time.perf_counter() < due:
                    pass
        pub.wait_for_all_acked() if hasattr(pub, "wait_for_all_acked") else None
        time.sleep(1.0)
    finally:
        rec.send_signal(signal.SIGINT)
        rec.wait(timeout=60)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    with BagReader(bag) as reader:
        info = reader.info()
    topic = info.topics.get("/bench")
    if topic is None or topic.count < 2:
        return 0.0, 0 if topic is None else topic.count
    return topic.frequency, topic.count


def play_timing(folder: Path, rate: float = 10.0) -> list[float]:
    import rclpy
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from idiotypic_robot.bag import qos as qosmod
    from idiotypic_robot.bag.play import Player, PlayOptions
    from idiotypic_robot.bag.writer import BagWriter

    bag = folder / "play.mcap"
    with BagWriter(bag, overwrite=True) as writer:
        writer.add_topic("/bench_play", "std_msgs/msg/String", [qosmod.default_profile()])
        for i in range(2000):  # 100 Hz for 20 s of bag time
            writer.write("/bench_play", serialize_message(String(data=str(i))), 10**9 + i * 10**7)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("bench_bag_play", context=context)
    try:
        opts = PlayOptions(rate=rate, delay=0.2, linger=0.0, progress=False, interactive=False)
        return Player(node, bag, opts).play().lateness
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def _log_wall(line: str) -> float:
    """Wall time of a ROS log line `[node] [INFO] [1700000000.123] [node]: ...`."""
    return float(line.split("] [", 2)[2].split("]", 1)[0])


def record_graph_run(folder: Path, timeout: float) -> str:
    import json

    from idiotypic_robot.bag.reader import BagReader
    from idiotypic_robot.paths import config_path, world_path

    bag = folder / "graph.mcap"
    argv = [str(BIN / "idiotypic"), "launch", "--world", str(world_path("maze.yaml")),
            "--system", "S3", "--paratope", str(config_path("paratope", "P1.csv")), "--seed",
            "1", "--lockstep", "--real-time-factor", "0", "--timeout", str(timeout), "--json",
            "--record", str(bag)]
    proc = subprocess.run(argv, env=_env(), capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        return f"graph run with --record failed ({proc.returncode}): {proc.stderr[-500:]}"
    lines = proc.stderr.splitlines()
    ready = next(_log_wall(x) for x in lines if "[recorder_node]" in x and "ready:" in x)
    end_line = next(x for x in lines if "[sim_node]" in x and "published per topic:" in x)
    published = json.loads(end_line.split("published per topic:", 1)[1])
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    with BagReader(bag) as reader:
        info = reader.info()
    lost = {t: n - info.topics[t].count if t in info.topics else n
            for t, n in published.items()}
    wall = _log_wall(end_line) - ready
    return (f"graph run, lockstep, real-time factor 0, --record, {summary['t']:.0f} simulated s "
            f"in {wall:.1f} wall s ({summary['t'] / wall:.1f}x): {info.message_count} messages "
            f"recorded, {info.message_count / wall:.0f} msg/s; sim published "
            f"{sum(published.values())} on its {len(published)} topics, lost "
            f"{sum(lost.values())}{'' if not any(lost.values()) else f' {lost}'}")


def _pct(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def main() -> None:
    os.environ.update({k: v for k, v in _env().items() if k.startswith("ROS_")})
    count = int(os.environ.get("BENCH_BAG_COUNT", "20000"))
    rates = [float(r) for r in os.environ.get("BENCH_BAG_RATES", "1000,2000,3000").split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        hz, got = record(count, keep_all=True, rate=None, folder=folder)
        print(f"record, publisher flat out (LaserScan, 361 beams): recorder sustained "
              f"{hz:.0f} msg/s while backlogged; {got}/{count} kept (the rest overflowed the "
              "subscription queue: the publisher was faster than the recorder)", flush=True)
        for rate in rates:
            n = int(rate * 4)
            _hz, got = record(n, keep_all=False, rate=rate, folder=folder)
            print(f"record, KEEP_LAST 10 publisher at {rate:.0f} msg/s for 4 s: {got}/{n} in "
                  f"the bag ({'no loss' if got == n else f'{n - got} lost'})", flush=True)
        graph_timeout = float(os.environ.get("BENCH_BAG_GRAPH_TIMEOUT", "1200"))
        print(record_graph_run(folder, graph_timeout), flush=True)
        late = [x * 1e3 for x in play_timing(folder)]
        print(f"play --rate 10, {len(late)} messages: lateness median {statistics.median(late):.3f}"
              f" ms, p99 {_pct(late, 0.99):.3f} ms, max {max(late):.3f} ms "
              f"(target within 10 ms)", flush=True)


if __name__ == "__main__":
    main()
