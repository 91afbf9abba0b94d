"""How soon a node that starts is seen by one already on the domain (what bounds the graph
daemon's freshness, docs/topics.md): BENCH_DISCOVERY_NODES (default 20) short-lived nodes, each
with one subscription, started one after another under the project's discovery defaults
(idiotypic_robot/discovery.py: LOCALHOST, config/fastdds.xml); the observer polls its graph
every 2 ms and times from the subscription's creation (the child's monotonic clock) to the
endpoint in its graph, and to the node's name there (rmw learns it after the endpoints, from
the node's ros_discovery_info message). Each node exits by itself (a clean exit leaves the
graph at once).

Run: .venv/bin/python -m benchmarks discovery (BENCH_DOMAINS=START-END as bench_startup)
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time

from benchmarks.bench_startup import free_domain, graph_env

NODES = int(os.environ.get("BENCH_DISCOVERY_NODES", "20"))
SEEN_WITHIN_S = 3.0  # a node not seen by then is counted as missed (it lives 3.2 s)
TOPIC = "/bench_discovery"
CHILD = f"""
import sys, time
import rclpy
from std_msgs.msg import Bool
rclpy.init()
node = rclpy.create_node(sys.argv[1])
node.create_subscription(Bool, "{TOPIC}", lambda _m: None, 10)
print(time.monotonic(), flush=True)
time.sleep({SEEN_WITHIN_S} + 0.2)
"""


def main() -> dict[str, float]:
    import rclpy

    from idiotypic_robot.discovery import default_discovery_range

    lock = free_domain()
    env = graph_env(lock.domain)
    default_discovery_range(env)
    saved = dict(os.environ)
    os.environ.update(env)  # the observer joins the same domain with the same profile
    latencies: list[float] = []
    named: list[float] = []  # s from the subscription to its node's name
    missed = unnamed = 0
    try:
        context = rclpy.Context()
        rclpy.init(context=context)
        observer = rclpy.create_node("bench_discovery_observer", context=context)
        for index in range(NODES):
            name = f"bench_discovery_child_{index}"
            child = subprocess.Popen([sys.executable, "-c", CHILD, name], env=env, text=True,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
            assert child.stdout is not None
            made = float(child.stdout.readline())
            while observer.count_subscribers(TOPIC) == 0 and \
                    time.monotonic() - made < SEEN_WITHIN_S:
                time.sleep(0.002)
            seen = time.monotonic()
            if observer.count_subscribers(TOPIC) == 0:
                missed += 1
            else:
                latencies.append(seen - made)
            while not has_node(observer, name) and time.monotonic() - made < SEEN_WITHIN_S:
                time.sleep(0.002)
            if has_node(observer, name):
                named.append(time.monotonic() - made)
            else:
                unnamed += 1
            child.wait(timeout=30)
            gone = time.monotonic() + 3.0
            while observer.count_subscribers(TOPIC) > 0 and time.monotonic() < gone:
                time.sleep(0.01)
        observer.destroy_node()
        context.try_shutdown()
    finally:
        os.environ.clear()
        os.environ.update(saved)
        lock.close()
    ms = sorted(round(x * 1e3) for x in latencies)
    name_ms = sorted(round(x * 1e3) for x in named)
    print(f"a new node's endpoint seen by a node already on the domain ({NODES} nodes, "
          f"profile {env.get('FASTRTPS_DEFAULT_PROFILES_FILE', 'none')}): median "
          f"{statistics.median(ms) if ms else float('nan'):.0f} ms, max "
          f"{max(ms) if ms else float('nan'):.0f} ms, not seen within {SEEN_WITHIN_S:g} s: "
          f"{missed}; all (ms): {ms}")
    print(f"its node's name seen: median "
          f"{statistics.median(name_ms) if name_ms else float('nan'):.0f} ms, max "
          f"{max(name_ms) if name_ms else float('nan'):.0f} ms, after more than 1 s: "
          f"{sum(x > 1000 for x in name_ms)}, not within {SEEN_WITHIN_S:g} s: {unnamed}; all "
          f"(ms): {name_ms}")
    return {"graph discovery of a new node, max ms": float(max(ms) if ms else -1)}


def has_node(observer: object, name: str) -> bool:
    return any(n == name for n, _ns in observer.get_node_names_and_namespaces())  # type: ignore[attr-defined]


if __name__ == "__main__":
    main()
