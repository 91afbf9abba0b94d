"""The graph daemon of the topic tools (`idiotypic daemon`, nodes/graph_daemon.py): started by
the first call, asked by the later ones, live (a node that starts or stops is in the next
answer), stopped on request or when unused, one per domain, and replaced when killed (the call
then discovers afresh). Plus its plain part (topics/graph_cache.py) by hand-made values."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import DomainLease, _start_slot
from process_helpers import terminate

from idiotypic_robot.cli import daemon_client
from idiotypic_robot.params import table
from idiotypic_robot.topics import graph_cache

pytestmark = pytest.mark.ros
EXE = str(Path(sys.executable).with_name("idiotypic"))
SETTLE = table.TOPIC_TOOLS.load()["settle_time"]
PUBLISHER = textwrap.dedent(
    """
    import sys
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from std_msgs.msg import String

    rclpy.init()
    node = rclpy.create_node(sys.argv[1])
    pub = node.create_publisher(String, sys.argv[2], 10)
    node.create_timer(0.1, lambda: pub.publish(String(data="hi")))
    print("publishing", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    node.destroy_node()
    rclpy.try_shutdown()
    """
)


@pytest.fixture
def daemon_env(ros_env: dict[str, str], tmp_path: Path) -> Iterator[dict[str, str]]:
    """The test's domain, with the daemons' runtime directory of its own."""
    env = {**ros_env, graph_cache.RUNTIME_ENV: str(tmp_path / "run")}
    try:
        yield env
    finally:
        daemon_client.stop(env)


def start_publisher(env: dict[str, str], tmp_path: Path, node: str, topic: str
                    ) -> subprocess.Popen[str]:
    script = tmp_path / "pub.py"
    script.write_text(PUBLISHER)
    proc = subprocess.Popen([sys.executable, str(script), node, topic], env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "publishing"
    return proc


def stop_publisher(proc: subprocess.Popen[str]) -> None:
    """SIGINT and wait for its exit: the node has left the graph cleanly."""
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=30)


def idiotypic(env: dict[str, str], *argv: str) -> tuple[subprocess.CompletedProcess[str], float]:
    start = time.monotonic()
    out = subprocess.run([EXE, *argv], env=env, capture_output=True, text=True, timeout=120)
    return out, time.monotonic() - start


def sock(env: dict[str, str]) -> Path:
    """The socket of the daemon of `env`'s graph (with the discovery defaults it runs with)."""
    return graph_cache.socket_path(daemon_client.environment(env))


def trusted_daemon(env: dict[str, str]) -> dict[str, object]:
    """The daemon's status once its graph may be trusted (it has been up settle_time)."""
    end = time.monotonic() + SETTLE + 30
    while time.monotonic() < end:
        status = daemon_client.status(env)
        if status is not None and status["trusted"]:
            return status
        time.sleep(0.1)
    raise AssertionError(f"no trusted daemon: {daemon_client.status(env)}")


def test_the_first_call_starts_it_and_the_next_ones_ask_it(daemon_env: dict[str, str],
                                                         tmp_path: Path) -> None:
    pub = start_publisher(daemon_env, tmp_path, "talker", "/chatter")
    try:
        assert daemon_client.status(daemon_env) is None
        first, _ = idiotypic(daemon_env, "topic", "list", "-t")  # discovers afresh
        expected = ["/chatter [std_msgs/msg/String]",
                    "/parameter_events [rcl_interfaces/msg/ParameterEvent]",
                    "/rosout [rcl_interfaces/msg/Log]"]
        assert first.returncode == 0 and first.stdout.splitlines() == expected, first.stderr
        served = trusted_daemon(daemon_env)["served"]
        answers, took = [], []
        for _ in range(5):
            out, seconds = idiotypic(daemon_env, "topic", "list", "-t")
            answers.append(out.stdout.splitlines())
            took.append(seconds)
        info, _ = idiotypic(daemon_env, "topic", "info", "/chatter", "-v")
        fresh, fresh_took = idiotypic(daemon_env, "topic", "list", "-t", "--no-daemon")
        status = daemon_client.status(daemon_env)
    finally:
        stop_publisher(pub)
    assert answers == [expected] * 5
    assert status is not None and status["served"] == served + 6  # 5 lists, 1 info
    print(f"daemon answers {[f'{s:.2f}' for s in took]} s, --no-daemon {fresh_took:.2f} s")
    assert max(took) < fresh_took, (took, fresh_took)  # no settle wait: well under SETTLE
    assert fresh.stdout.splitlines() == expected
    assert "Publisher count: 1" in info.stdout and "Node name: talker" in info.stdout
    assert "Reliability: RELIABLE" in info.stdout and "Subscription count: 0" in info.stdout


def test_a_node_that_starts_or_stops_is_in_the_next_answer(daemon_env: dict[str, str],
                                                          tmp_path: Path) -> None:
    started, _ = idiotypic(daemon_env, "daemon", "start")
    assert started.returncode == 0 and "started" in started.stdout, started.stdout
    trusted_daemon(daemon_env)
    for round_ in range(2):
        pub = start_publisher(daemon_env, tmp_path, f"talker_{round_}", f"/news_{round_}")
        try:
            listed, _ = idiotypic(daemon_env, "topic", "list")  # the first call after it
            info, _ = idiotypic(daemon_env, "topic", "info", f"/news_{round_}")
        finally:
            stop_publisher(pub)
        gone, _ = idiotypic(daemon_env, "topic", "list")  # the first call after it left
        assert f"/news_{round_}" in listed.stdout.split(), listed.stdout
        assert info.stdout.splitlines()[:2] == ["Type: std_msgs/msg/String",
                                               "Publisher count: 1"], info.stdout
        assert f"/news_{round_}" not in gone.stdout.split(), gone.stdout
        missing, _ = idiotypic(daemon_env, "topic", "info", f"/news_{round_}")
        assert missing.returncode == 2 and "not in the graph" in missing.stderr


def test_status_and_stop(daemon_env: dict[str, str]) -> None:
    none, _ = idiotypic(daemon_env, "daemon", "status")
    assert none.returncode == 1 and "is not running" in none.stdout
    idiotypic(daemon_env, "daemon", "start")
    running, _ = idiotypic(daemon_env, "daemon", "status")
    domain = daemon_env["ROS_DOMAIN_ID"]
    assert running.returncode == 0, running.stdout
    assert f"The daemon is running (ROS_DOMAIN_ID {domain}, LOCALHOST; pid" in running.stdout
    pid = daemon_client.status(daemon_env)["pid"]  # type: ignore[index]
    stopped, _ = idiotypic(daemon_env, "daemon", "stop")
    assert stopped.returncode == 0 and f"stopped (pid {pid})" in stopped.stdout
    assert not sock(daemon_env).exists()
    with pytest.raises(ProcessLookupError):
        for _ in range(100):  # gone: its pid no longer signals
            os.kill(int(pid), 0)
            time.sleep(0.05)
    again, _ = idiotypic(daemon_env, "daemon", "stop")
    assert again.returncode == 0 and "is not running" in again.stdout


def test_one_daemon_per_domain(daemon_env: dict[str, str], tmp_path: Path) -> None:
    lease = DomainLease(_start_slot())
    other = {**daemon_env, "ROS_DOMAIN_ID": str(lease.domain_id)}
    pub = start_publisher(other, tmp_path, "elsewhere", "/other_domain")
    try:
        for env in (daemon_env, other):
            idiotypic(env, "daemon", "start")
        pids = {trusted_daemon(env)["pid"] for env in (daemon_env, other)}
        here, _ = idiotypic(daemon_env, "topic", "list")
        there, _ = idiotypic(other, "topic", "list")
    finally:
        stop_publisher(pub)
        daemon_client.stop(other)
        lease.close()
    assert len(pids) == 2
    assert sock(daemon_env) != sock(other)
    assert "/other_domain" in there.stdout.split() and "/other_domain" not in here.stdout


def test_a_killed_daemon_falls_back_to_a_fresh_discovery(daemon_env: dict[str, str],
                                                        tmp_path: Path) -> None:
    idiotypic(daemon_env, "daemon", "start")
    old = int(trusted_daemon(daemon_env)["pid"])
    os.kill(old, signal.SIGKILL)
    pub = start_publisher(daemon_env, tmp_path, "talker", "/chatter")
    try:
        assert sock(daemon_env).exists()  # left behind by the killed one
        env = daemon_client.environment(daemon_env)
        assert daemon_client.ask(env, {"op": "status"}, 2.0) == ("dead", None)
        out, took = idiotypic(daemon_env, "topic", "list")  # fresh, and starts a new daemon
        assert "/chatter" in out.stdout.split() and out.returncode == 0, out.stderr
        assert took >= SETTLE  # it waited for discovery to settle, as without a daemon
        new = int(trusted_daemon(daemon_env)["pid"])
        again, _ = idiotypic(daemon_env, "topic", "list")
    finally:
        stop_publisher(pub)
    assert new != old and again.stdout == out.stdout


def test_an_unused_daemon_exits_by_itself(daemon_env: dict[str, str]) -> None:
    path = sock(daemon_env)
    path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
    proc = subprocess.Popen([sys.executable, "-m", "idiotypic_robot.nodes.graph_daemon",
                             "--socket", str(path), "--idle-timeout", "1.0"],
                            env=daemon_client.environment(daemon_env))
    try:
        assert daemon_client.wait_until_up(daemon_env) is not None
        assert proc.wait(timeout=30) == 0
    finally:
        terminate(proc, 10)
    assert not path.exists()
    assert table.TOPIC_TOOLS.load()["daemon_idle_timeout"] > 0  # the declared default


# ---- the plain part ---------------------------------------------------------------------------

def test_each_domain_and_discovery_range_has_its_own_socket(tmp_path: Path) -> None:
    base = {graph_cache.RUNTIME_ENV: str(tmp_path)}
    paths = {graph_cache.socket_path({**base, "ROS_DOMAIN_ID": d,
                                      "ROS_AUTOMATIC_DISCOVERY_RANGE": r})
             for d in ("1", "2") for r in ("LOCALHOST", "SUBNET")}
    assert len(paths) == 4 and all(p.parent == tmp_path for p in paths)
    peers = graph_cache.socket_path({**base, "ROS_STATIC_PEERS": "10.0.0.2"})
    assert peers != graph_cache.socket_path(base)
    assert graph_cache.graph_key({})["domain"] == "0"
    assert graph_cache.socket_path({"XDG_RUNTIME_DIR": "/run/user/7"}).parent == Path(
        "/run/user/7/idiotypic")


def test_a_runtime_directory_too_deep_for_a_unix_socket_gets_a_short_socket() -> None:
    deep = [f"/tmp/{'d' * 90}/{n}" for n in ("a", "b")]
    paths = [graph_cache.socket_path({graph_cache.RUNTIME_ENV: d, "ROS_DOMAIN_ID": "3"})
             for d in deep]
    assert all(len(os.fsencode(p)) <= graph_cache.SOCKET_PATH_MAX for p in paths)
    assert paths[0] != paths[1]  # each deep directory keeps a socket of its own
    short = graph_cache.socket_path({graph_cache.RUNTIME_ENV: "/tmp/r", "ROS_DOMAIN_ID": "3"})
    assert short.parent == Path("/tmp/r")


def test_settling_waits_for_the_start_and_for_quiet_after_a_change() -> None:
    s = graph_cache.Settling(started=100.0, mature_after=3.5)
    s.observe("a", 100.0)
    assert not s.ready(103.0, 0.3) and s.ready(103.5, 0.3)  # young: not before 3.5 s
    s.observe("a", 104.0)
    assert s.ready(104.0, 0.3)  # unchanged: at once
    s.observe("b", 105.0)
    assert not s.ready(105.2, 0.3) and s.ready(105.31, 0.3)
    assert s.ready_at(0.3) == pytest.approx(105.3)
    s.observe("b", 106.0, complete=False)  # a node not yet named counts as a change
    assert not s.ready(106.1, 0.3)


VIEW = {"nodes": [["talker", "/"]], "topics": [
    {"name": "/_hidden", "types": ["std_msgs/msg/Bool"], "endpoints": []},
    {"name": "/chatter", "types": ["std_msgs/msg/String"], "endpoints": [
        {"kind": "PUBLISHER", "node": "talker", "namespace": "/", "reliability": "RELIABLE",
         "durability": "VOLATILE", "lines": ["Node name: talker", "QoS profile:"]},
        {"kind": "SUBSCRIPTION", "node": "listener", "namespace": "/",
         "reliability": "BEST_EFFORT", "durability": "VOLATILE", "lines": ["Node name: x"]}]}]}


def test_answers_from_a_view() -> None:
    assert graph_cache.list_lines(VIEW, False, False) == ["/chatter"]
    assert graph_cache.list_lines(VIEW, True, True) == ["/_hidden [std_msgs/msg/Bool]",
                                                        "/chatter [std_msgs/msg/String]"]
    assert graph_cache.info_lines(VIEW, "/chatter", False) == [
        "Type: std_msgs/msg/String", "Publisher count: 1", "Subscription count: 1"]
    assert graph_cache.info_lines(VIEW, "/chatter", True) == [
        "Type: std_msgs/msg/String", "", "Publisher count: 1", "", "Node name: talker",
        "QoS profile:", "", "Subscription count: 1", "", "Node name: x", ""]
    assert graph_cache.info_lines(VIEW, "/nope", False) is None
    assert graph_cache.publisher_policies(VIEW, "/chatter") == [("RELIABLE", "VOLATILE")]
    message = {"op": "graph", "quiet": 0.3}
    assert graph_cache.decode(graph_cache.encode(message)) == message


class HandMadeGraph:
    """What the daemon reads of its node's graph cache: /chatter with one subscription whose
    node is not named yet (rmw learns names after endpoints), until `name` is set."""

    def __init__(self) -> None:
        self.name = "_NODE_NAME_UNKNOWN_"

    def get_node_names_and_namespaces(self) -> list[tuple[str, str]]:
        return [] if self.name.startswith("_") else [(self.name, "/")]

    def get_topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        return [("/chatter", ["std_msgs/msg/String"])]

    def count_publishers(self, _topic: str) -> int:
        return 0

    def count_subscribers(self, _topic: str) -> int:
        return 1

    def get_publishers_info_by_topic(self, _topic: str) -> list[object]:
        return []

    def get_subscriptions_info_by_topic(self, _topic: str) -> list[object]:
        from rclpy.qos import QoSProfile
        from rclpy.topic_endpoint_info import TopicEndpointInfo, TopicEndpointTypeEnum

        return [TopicEndpointInfo(node_name=self.name, node_namespace="/",
                                  topic_type="std_msgs/msg/String",
                                  endpoint_type=TopicEndpointTypeEnum.SUBSCRIPTION,
                                  endpoint_gid=[0] * 16, qos_profile=QoSProfile(depth=10))]


def test_only_an_answer_that_prints_node_names_waits_for_them(tmp_path: Path) -> None:
    """A new node's name can come a second after its endpoints: `list`, `info` and `hz`
    (names false) are answered once the endpoints are quiet; `info -v` (names true) waits for
    the name, and at its max_wait answers what it has, marked unsettled."""
    import socket

    from idiotypic_robot.nodes.graph_daemon import Daemon

    path = tmp_path / "graph.sock"
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(str(path))
    server.listen(4)
    graph = HandMadeGraph()
    daemon = Daemon(path, idle_timeout=60.0, settle_time=0.01, quiet=0.1, node=graph,
                    server=server)

    def ask(names: bool, max_wait: float) -> socket.socket:
        client = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        client.connect(str(path))
        client.sendall(graph_cache.encode({"op": "graph", "quiet": 0.1, "max_wait": max_wait,
                                           "names": names}))
        daemon._accept()
        client.setblocking(False)
        return client

    def answer(client: socket.socket, within: float) -> dict[str, object] | None:
        end = time.monotonic() + within
        while time.monotonic() < end:
            daemon.look()
            daemon._answer_pending()
            try:
                return graph_cache.decode(client.recv(65536))
            except BlockingIOError:
                time.sleep(0.01)
        return None

    try:
        counts = answer(ask(names=False, max_wait=5.0), within=1.0)
        assert counts is not None and counts["settled"] is True
        lines = graph_cache.info_lines(counts["view"], "/chatter", False)  # type: ignore[arg-type]
        assert lines == ["Type: std_msgs/msg/String", "Publisher count: 0",
                         "Subscription count: 1"]
        verbose = ask(names=True, max_wait=5.0)
        assert answer(verbose, within=0.5) is None  # the name is not known yet
        graph.name = "listener"
        named = answer(verbose, within=1.0)
        assert named is not None and named["settled"] is True
        assert named["view"]["nodes"] == [["listener", "/"]]  # type: ignore[index]
        graph.name = "_NODE_NAME_UNKNOWN_"  # a name that never comes: answered at max_wait
        late = answer(ask(names=True, max_wait=0.3), within=1.0)
        assert late is not None and late["settled"] is False
    finally:
        daemon.close()
