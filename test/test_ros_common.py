"""nodes/common: parameter specs and checks, the node main wrapper, the QoS table."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from idiotypic_robot.nodes.common import (
    QOS_LATCHED,
    QOS_STREAM,
    TOPICS,
    ParameterError,
    ParamSpec,
    check_value,
    topic_table_markdown,
)

K1 = ParamSpec("k1", "double", 0.625, "suppression weight", range=(0.0, 1.0))
SYSTEM = ParamSpec("system", "string", "S3", "system", choices=("S1", "S2", "S3"))
WEIGHTS = ParamSpec("w", "double[]", [1.0], "weights", range=(0.0, 5.0))
COUNT = ParamSpec("n", "int", 3, "count", range=(0, 10))


def test_int_widens_to_double() -> None:
    assert check_value(K1, 1) == 1.0 and isinstance(check_value(K1, 1), float)
    assert check_value(WEIGHTS, [1, 2.5]) == [1.0, 2.5]


@pytest.mark.parametrize(
    ("spec", "value", "words"),
    [
        (K1, 2.0, "out of range"),
        (K1, float("nan"), "finite"),
        (K1, "0.5", "must be double"),
        (K1, True, "must be double"),
        (COUNT, 2.5, "must be int"),
        (COUNT, 11, "out of range"),
        (SYSTEM, "S4", "not one of"),
        (SYSTEM, 3, "must be string"),
        (WEIGHTS, [1.0, 9.0], "out of range"),
        (WEIGHTS, 1.0, "must be double[]"),
    ],
)
def test_bad_values_name_the_parameter(spec: ParamSpec, value: object, words: str) -> None:
    with pytest.raises(ParameterError) as info:
        check_value(spec, value)
    message = str(info.value)
    assert f"'{spec.name}'" in message and words in message and "\n" not in message


def test_bad_default_is_a_programming_error() -> None:
    with pytest.raises(ParameterError):
        ParamSpec("k1", "double", 3.0, "x", range=(0.0, 1.0))
    with pytest.raises(ValueError, match="unknown type"):
        ParamSpec("k1", "float", 0.5, "x")


def test_topic_table_and_default_subscriber_compatibility() -> None:
    """Every topic's QoS matches a plain default-QoS subscriber (no ERROR)."""
    from rclpy.qos import QoSCompatibility, QoSProfile, qos_check_compatible

    default_sub = QoSProfile(depth=10)
    for spec in TOPICS.values():
        compat, reason = qos_check_compatible(spec.qos, default_sub)
        assert compat != QoSCompatibility.ERROR, (spec.name, reason)
    assert TOPICS["/world"].qos == QOS_LATCHED and TOPICS["/run/status"].qos == QOS_LATCHED
    assert TOPICS["/scan"].qos == QOS_STREAM
    assert [f"/sonar/rear_{i}" in TOPICS for i in range(8)] == [True] * 8
    table = topic_table_markdown()
    assert all(f"`{name}`" in table for name in TOPICS)


NODE_SCRIPT = textwrap.dedent(
    """
    import sys
    from std_msgs.msg import String
    from idiotypic_robot.nodes.common import ManagedNode, ParamSpec, QOS_STREAM, run_node

    SPECS = [
        ParamSpec("k1", "double", 0.625, "suppression weight", range=(0.0, 1.0)),
        ParamSpec("system", "string", "S3", "system", choices=("S1", "S2", "S3")),
        ParamSpec("stop_after", "double", 0.0, "seconds, 0 = never", range=(0.0, 60.0)),
    ]

    class Demo(ManagedNode):
        def __init__(self):
            super().__init__("demo", SPECS)
            self.pub = self.create_publisher(String, "/demo/out", QOS_STREAM)
            print(f"ready k1={self.params['k1']!r} system={self.params['system']}", flush=True)
            if self.params["stop_after"] > 0:
                self.create_timer(self.params["stop_after"], lambda: self.request_stop(5))

        def on_stop(self):
            self.pub.publish(String(data="bye"))
            print("on_stop ran", flush=True)

    sys.exit(run_node(Demo))
    """
)


@pytest.fixture
def node_script(tmp_path: Path) -> Path:
    path = tmp_path / "demo_node.py"
    path.write_text(NODE_SCRIPT)
    return path


@pytest.mark.ros
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["-p", "k1:=2.0"], "parameter 'k1' = 2.0 is out of range [0.0, 1.0]"),
        (["-p", "k1:=abc"], "parameter 'k1' must be double, got string 'abc'"),
        (["-p", "system:=S9"], "parameter 'system' = 'S9' is not one of S1, S2, S3"),
        (["-p", "kl:=0.5"], "unknown parameter 'kl'"),
        (["-p", "use_sim_time:=1"], "use_sim_time"),
        (["--params-file", "/nonexistent.yaml"], "/nonexistent.yaml"),
    ],
)
def test_bad_parameter_exits_2_with_one_line(
    ros_env: dict[str, str], node_script: Path, args: list[str], needle: str
) -> None:
    out = subprocess.run([sys.executable, str(node_script), "--ros-args", *args], env=ros_env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert needle in lines[0] and "Traceback" not in out.stderr


@pytest.mark.ros
def test_request_stop_sets_exit_status(ros_env: dict[str, str], node_script: Path) -> None:
    out = subprocess.run(
        [sys.executable, str(node_script), "--ros-args", "-p", "stop_after:=0.2", "-p", "k1:=1"],
        env=ros_env, capture_output=True, text=True, timeout=60,
    )
    assert out.returncode == 5, out.stderr
    assert "ready k1=1.0 system=S3" in out.stdout  # the int override widened to a double
    assert "on_stop ran" in out.stdout


@pytest.mark.ros
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signal_gives_clean_shutdown(
    ros_env: dict[str, str], node_script: Path, signum: int
) -> None:
    proc = subprocess.Popen([sys.executable, str(node_script)], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().startswith("ready")
        proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    assert "on_stop ran" in stdout and "Traceback" not in stderr


@pytest.mark.ros
def test_use_sim_time_follows_clock(ros_env: dict[str, str]) -> None:
    """A ManagedNode with use_sim_time takes its time from /clock."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock

    from idiotypic_robot.nodes.common import ManagedNode

    context = Context()
    rclpy.init(context=context)
    try:
        node = ManagedNode("simtime", [K1], context=context,
                           parameter_overrides=[Parameter("use_sim_time", value=True)])
        clock_node = rclpy.create_node("clock_src", context=context)
        pub = clock_node.create_publisher(Clock, "/clock", QOS_STREAM)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        executor.add_node(clock_node)
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = 1234, 500_000_000
        deadline = time.monotonic() + 10
        while node.get_clock().now().nanoseconds == 0 and time.monotonic() < deadline:
            pub.publish(msg)
            executor.spin_once(timeout_sec=0.05)
        assert node.uses_sim_time()
        assert node.get_clock().now().nanoseconds == 1_234_500_000_000
        stamp = node.stamp()
        assert (stamp.sec, stamp.nanosec) == (1234, 500_000_000)
        executor.shutdown()
        node.destroy_node()
        clock_node.destroy_node()
    finally:
        context.try_shutdown()


@pytest.mark.parametrize("cancelled", [False, True])
def test_a_stuck_teardown_ends_the_process_with_its_status(cancelled: bool) -> None:
    """node_main's teardown watchdog: TEARDOWN_S after it is armed the process prints a
    warning and every thread's stack and exits with the node's status; cancelled once the
    teardown is done, it does nothing."""
    from idiotypic_robot.nodes.node_main import TEARDOWN_S

    script = textwrap.dedent(f"""
        import sys, time
        from idiotypic_robot.nodes.node_main import _exit_if_stuck
        timer = _exit_if_stuck("stuck_node", 3)
        if {cancelled}:
            timer.cancel()
            time.sleep({TEARDOWN_S} + 0.5)
            sys.exit(0)
        time.sleep(60)  # a teardown that never returns
        """)
    started = time.monotonic()
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=30)
    if cancelled:
        assert (out.returncode, out.stderr) == (0, "")
        return
    assert out.returncode == 3 and time.monotonic() - started < 30
    assert out.stderr.startswith(f"stuck_node: warning: leaving the domain took over "
                                 f"{TEARDOWN_S} s; exiting without it")
    assert "time.sleep(60)" in out.stderr or 'File "<string>"' in out.stderr  # the stacks
