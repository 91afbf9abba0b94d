"""The node graph as a user waits on it (issue 26): whole-process figures, each beside the
in-run window of the same run.

- `idiotypic launch --lockstep --sensor-rate decision --real-time-factor 0 --world maze
  --system S3 --paratope P2 --seed 3`, with `--timeout 1` (target <= 2.5 s wall) and for its
  whole run (target >= 80x real time), each with and without `--record`, the four interleaved
  (side by side), BENCH_STARTUP_REPEAT times (default 5; medians). Whole process = exec to
  exit of the launcher; in-run window = sim_node's tick 0 to its last tick, from the launch's
  timeline (idiotypic_robot/timeline.py), so start-up and shut-down are the difference. A
  recorded run counts only if the launch said its bag is complete; every summary is compared
  with `idiotypic run`'s of the same arguments.
- `idiotypic topic list` and `topic info /scan` against a running launch, without and with
  `--record` (that bag complete after the launch is interrupted): the first call
  (no daemon yet: a fresh discovery, and it starts the graph daemon), then BENCH_TOPIC_CALLS
  (default 10) of each in a row (target <= 1 s a call, every answer the same and right: one
  publisher of /scan, at least one subscriber), and the first call after a subscriber of /scan
  started, and after it stopped.

Run: .venv/bin/python -m benchmarks startup [--parts launch,topic] (BENCH_DOMAINS=START-END:
the ROS domain ids it may take, default 1-100)
"""

from __future__ import annotations

import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmarks.bench_soak import bag_complete
from idiotypic_robot import timeline

REPEAT = int(os.environ.get("BENCH_STARTUP_REPEAT", "5"))
CALLS = int(os.environ.get("BENCH_TOPIC_CALLS", "10"))
TARGET_SHORT_S = 2.5
TARGET_RATIO = 80.0
TARGET_CALL_S = 1.0
SLOW_RUN = 1.5  # a launch this many times its case's median gets its timeline printed
ISSUE = ["--lockstep", "--sensor-rate", "decision", "--real-time-factor", "0", "--world",
         "maze", "--system", "S3", "--paratope", "P2", "--seed", "3", "--json"]
IDIOTYPIC = [sys.executable, "-m", "idiotypic_robot.cli.main"]
COMPARED = ("selections", "t", "stalls", "score", "finished")


def load() -> str:
    return " ".join(f"{v:.1f}" for v in os.getloadavg())


def free_domain() -> Any:
    """A ROS domain of its own for the benchmark's graphs (a lock of nodes/isolation.py, as
    the test suite takes), from BENCH_DOMAINS=START-END (default 1-100)."""
    from idiotypic_robot.nodes.isolation import DomainLock

    first, _, last = os.environ.get("BENCH_DOMAINS", "1-100").partition("-")
    lock = next((lk for d in range(int(first), int(last or first) + 1)
                 if (lk := DomainLock.take(d)) is not None), None)
    if lock is None:
        raise RuntimeError("no free ROS domain id")
    return lock


def graph_env(domain: int) -> dict[str, str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return env


@dataclass
class Launched:
    """One launch: whole-process wall s, its in-run window (tick 0 to the last tick), start-up
    (exec to tick 0), shut-down (last tick to exit), its summary, whether its bag is complete."""

    wall: float
    window: float
    startup: float
    shutdown: float
    summary: dict[str, Any]
    recorded: bool
    code: int  # the launch's exit status (1: e.g. its bag is incomplete)
    timeline: list[str]  # its timeline, rendered (printed for a run far slower than the rest)


def timed_launch(args: list[str], env: dict[str, str]) -> Launched:
    with tempfile.TemporaryDirectory() as tmp:
        line_file = Path(tmp) / "timeline.tsv"
        run_env = {**env, timeline.TIMELINE_ENV: str(line_file)}
        start = timeline.now()
        out = subprocess.run([*IDIOTYPIC, "launch", *args], capture_output=True, text=True,
                             env=run_env, timeout=3600, check=False)
        end = timeline.now()
        events = timeline.read(line_file)
    if out.returncode not in (0, 1) or not out.stdout.strip():
        print("\n".join(["the failed launch's timeline:", *timeline.render(events, start),
                         *out.stderr.strip().splitlines()[-15:]]))
        raise RuntimeError(f"launch {' '.join(args)}: exit {out.returncode}: "
                           f"{out.stderr.strip().splitlines()[-1:]}")
    first = next(e.at for e in events if e.who == "sim_node" and e.what == "tick 0")
    last = next(e.at for e in events if e.who == "sim_node" and e.what.startswith("last tick"))
    return Launched(end - start, last - first, first - start, end - last,
                    json.loads(out.stdout.strip().splitlines()[-1]),
                    "every message the sim published is in it" in out.stderr, out.returncode,
                    timeline.render(events, start))


def headless(args: list[str]) -> dict[str, Any]:
    run_args = [a for a in args if a not in ("--lockstep", "--record")]
    for option in ("--sensor-rate", "--real-time-factor"):
        i = run_args.index(option)
        del run_args[i:i + 2]
    out = subprocess.run([*IDIOTYPIC, "run", *run_args], capture_output=True, text=True,
                         timeout=600, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_launch() -> dict[str, float]:
    lock = free_domain()
    env = graph_env(lock.domain)
    cases = {"--timeout 1": ["--timeout", "1"], "whole run": []}
    results: dict[tuple[str, bool], list[Launched]] = {}
    figures: dict[str, float] = {}
    try:
        with tempfile.TemporaryDirectory() as bags:
            for i in range(REPEAT):  # the four side by side, in turn
                for name, extra in cases.items():
                    for record in (False, True):
                        bag = ["--record", str(Path(bags) / f"{i}-{len(extra)}.mcap")]
                        results.setdefault((name, record), []).append(
                            timed_launch([*ISSUE, *extra, *(bag if record else [])], env))
    finally:
        lock.close()
    for (name, record), runs in results.items():
        want = headless([*ISSUE, *cases[name]])
        same = all(r.summary[k] == want[k] for r in runs for k in COMPARED)
        wall = statistics.median(r.wall for r in runs)
        for r in runs:
            if r.wall > SLOW_RUN * wall:
                print(f"a run of '{name}'{' --record' if record else ''} took {r.wall:.2f} s "
                      f"(median {wall:.2f} s); its timeline:", *r.timeline, sep="\n")
        window = statistics.median(r.window for r in runs)
        startup = statistics.median(r.startup for r in runs)
        shutdown = statistics.median(r.shutdown for r in runs)
        sim_s = float(runs[0].summary["t"])
        label = f"the issue's launch{', --record' if record else ''}, {name}"
        if name == "--timeout 1":
            verdict = (f"target <= {TARGET_SHORT_S} s: "
                       f"{'met' if wall <= TARGET_SHORT_S else 'MISSED'}")
            figures[f"whole process: {label}, wall s"] = round(wall, 2)
        else:
            verdict = (f"target >= {TARGET_RATIO:.0f}x: "
                       f"{'met' if sim_s / wall >= TARGET_RATIO else 'MISSED'}")
            figures[f"whole process: {label}, x real time"] = round(sim_s / wall, 1)
            figures[f"in-run window: {label}, x real time"] = round(sim_s / window, 1)
        print(f"{label} ({sim_s:g} simulated s; median of {len(runs)}, load {load()}): whole "
              f"process {wall:.2f} s wall = {sim_s / wall:.1f}x ({verdict}; all: "
              f"{', '.join(f'{r.wall:.2f}' for r in runs)}); in-run window (tick 0 "
              f"to last tick) {window:.2f} s = {sim_s / max(window, 1e-9):.1f}x; start-up "
              f"{startup:.2f} s, shut-down {shutdown:.2f} s; summary = headless: "
              f"{'yes' if same else 'NO'}" + (
                  f"; bags complete: {sum(r.recorded for r in runs)} of {len(runs)}"
                  if record else "") + f"; exit statuses {[r.code for r in runs]}")
    return figures


SUBSCRIBER = textwrap.dedent(
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from sensor_msgs.msg import LaserScan

    rclpy.init()
    node = rclpy.create_node("bench_scan_reader")
    node.create_subscription(LaserScan, "/scan", lambda _m: None, 10)
    print("reading", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    node.destroy_node()
    rclpy.try_shutdown()
    """
)


def topic_call(env: dict[str, str], *argv: str) -> tuple[float, list[str]]:
    start = time.perf_counter()
    out = subprocess.run([*IDIOTYPIC, "topic", *argv], capture_output=True, text=True,
                         env=env, timeout=120, check=False)
    return time.perf_counter() - start, out.stdout.splitlines()


def bench_topic() -> dict[str, float]:
    figures: dict[str, float] = {}
    for record in (False, True):
        with tempfile.TemporaryDirectory() as bags:
            figures.update(topic_calls(Path(bags) / "topic.mcap" if record else None))
    return figures


def topic_calls(bag: Path | None) -> dict[str, float]:
    """The topic calls against a running launch (recording to `bag` when given)."""
    from idiotypic_robot.cli import daemon_client
    from idiotypic_robot.discovery import default_discovery_range

    lock = free_domain()
    env = graph_env(lock.domain)
    default_discovery_range(env)
    record = ["--record", str(bag)] if bag is not None else []
    launch = subprocess.Popen([*IDIOTYPIC, "launch", *ISSUE[ISSUE.index("--world"):-1],
                               "--real-time-factor", "1", "--timeout", "600", *record],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        started = subprocess.run([*IDIOTYPIC, "topic", "echo", "/run/status", "--once",
                                  "--timeout", "120"], env=env,
                                 capture_output=True, text=True, timeout=180, check=False)
        if started.returncode != 0:
            raise RuntimeError(f"the launch did not start: {started.stderr[-300:]}")
        first_s, first = topic_call(env, "info", "/scan")  # no daemon yet: fresh, starts it
        daemon_client.wait_until_up(env)
        lists = [topic_call(env, "list") for _ in range(CALLS)]
        infos = [topic_call(env, "info", "/scan") for _ in range(CALLS)]
        with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as script:
            script.write(SUBSCRIBER)
        reader = subprocess.Popen([sys.executable, script.name], env=env, text=True,
                                  stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        assert reader.stdout is not None and reader.stdout.readline().strip() == "reading"
        after_start = topic_call(env, "info", "/scan")
        reader.send_signal(signal.SIGINT)
        reader.wait(timeout=30)
        os.unlink(script.name)
        after_stop = topic_call(env, "info", "/scan")
    finally:
        launch.send_signal(signal.SIGINT)
        launch.wait(timeout=60)
        daemon_client.stop(env)
        lock.close()

    def count(lines: list[str], kind: str) -> int:
        return int(next(ln for ln in lines if ln.startswith(kind)).split(": ")[1])

    right = infos[0][1]
    ok = (count(right, "Publisher count") == 1 and count(right, "Subscription count") >= 1
          and first == right and all(lines == right for _s, lines in infos)
          and all(lines == lists[0][1] for _s, lines in lists) and "/scan" in lists[0][1])
    base = count(right, "Subscription count")
    live = (count(after_start[1], "Subscription count") == base + 1
            and count(after_stop[1], "Subscription count") == base)
    calls = [s for s, _ in lists + infos]
    median = statistics.median(calls)
    what = "a running launch" + (" --record" if bag is not None else "")
    print(f"topic list / info /scan against {what} (load {load()}): first call "
          f"{first_s:.2f} s (fresh discovery; starts the daemon); then {CALLS} of each: median "
          f"{median:.2f} s, max {max(calls):.2f} s a call (target <= {TARGET_CALL_S:g} s: "
          f"{'met' if max(calls) <= TARGET_CALL_S else 'MISSED'}); answers all the same and "
          f"right: {'yes' if ok else 'NO'}; the first call after a /scan reader started "
          f"({after_start[0]:.2f} s) and after it stopped ({after_stop[0]:.2f} s) right: "
          f"{'yes' if live else 'NO'} (subscribers of /scan: {base}, then "
          f"{count(after_start[1], 'Subscription count')}, then "
          f"{count(after_stop[1], 'Subscription count')})" + (
              f"; the interrupted launch's bag complete: {'yes' if bag_complete(bag) else 'NO'}"
              if bag is not None else ""))
    key = f"whole process: topic call after the first{', --record' if bag else ''}, median s"
    return {key: round(median, 2)}


PARTS = {"launch": bench_launch, "topic": bench_topic}


def main(argv: list[str] | None = None) -> dict[str, float]:
    args = list(argv or [])
    names = list(PARTS)
    if "--parts" in args:
        names = args[args.index("--parts") + 1].split(",")
    figures: dict[str, float] = {}
    for name in names:
        figures.update(PARTS[name]())
    return figures


if __name__ == "__main__":
    main(sys.argv[1:])
