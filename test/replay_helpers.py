"""Paced replay of a recorded lockstep run into fresh antigen/arbiter nodes (test_bag_launch),
and a bag rewritten as a recorder that lagged on one topic would have written it."""

from __future__ import annotations

import math
import subprocess
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from conftest import VENV_BIN as BIN

from idiotypic_robot.bag.mcap_writer import McapWriter
from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.bag.reader_types import RawMessage
from idiotypic_robot.bag.writer import DEFAULT_CHUNK_SIZE

# Paced replay (--pace /arbiter/state) cannot outrun the fresh nodes, so the rate only caps
# its speed: the run replays about as fast as the nodes answer.
REPLAY_RATE = "100"
SENSORS = ["/clock", "/scan", *(f"/sonar/rear_{i}" for i in range(8)), "/blobs", "/odom",
           "/stall"]


def state_key(m: Any) -> tuple[Any, ...]:
    """What a replay must reproduce of an /arbiter/state message."""
    reward = None if math.isnan(m.reward) else round(float(m.reward), 9)
    return (int(m.period), int(m.phase), int(m.dominant), int(m.stage1_winner),
            int(m.winner), reward)


@dataclass
class Replay:
    states: list[tuple[Any, ...]]  # state_key of each /arbiter/state the fresh arbiter sent
    player_err: str  # bag play's stderr
    node_errs: list[str]  # the fresh nodes' stderr


def replay_into_fresh_nodes(bag: Path, env: dict[str, str], paratope: Path, system: str,
                            expected: int) -> Replay:
    """Fresh antigen_node and arbiter_node (sim time), `bag`'s sensor topics played paced on
    their /arbiter/state; waits for up to `expected` states."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from idiotypic_interfaces.msg import ArbiterState

    nodes = [
        subprocess.Popen([str(BIN / "antigen_node"), "--ros-args", "-p", "use_sim_time:=true"],
                         env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE),
        subprocess.Popen([str(BIN / "arbiter_node"), "--ros-args", "-p", "use_sim_time:=true",
                          "-p", f"paratope_file:={paratope}", "-p", f"system:={system}"],
                         env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE),
    ]
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("replay_check", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    got: list[tuple[Any, ...]] = []
    deep = QoSProfile(depth=10_000, reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_LAST)
    sub = node.create_subscription(ArbiterState, "/arbiter/state",
                                   lambda m: got.append(state_key(m)), deep)
    errors: list[str] = []
    try:
        deadline = time.monotonic() + 30
        while not (sub.get_publisher_count() > 0 and node.count_subscribers("/scan") > 0
                   and node.count_subscribers("/stall") > 0):
            assert time.monotonic() < deadline, "fresh antigen/arbiter nodes did not appear"
            assert all(p.poll() is None for p in nodes), "a fresh node exited"
            executor.spin_once(timeout_sec=0.05)
        play = subprocess.Popen(
            [str(BIN / "idiotypic"), "bag", "play", str(bag), "--rate", REPLAY_RATE,
             "--wait-for-subscribers", "20", "--delay", "1.0",
             "--no-progress", "--pace", "/arbiter/state", "--topics", *SENSORS],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 180  # paced: as long as the nodes take
        while play.poll() is None:
            assert time.monotonic() < deadline, "bag play did not end"
            executor.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 2.0
        while len(got) < expected and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        play_err = play.stderr.read() if play.stderr else ""
        assert play.returncode == 0, play_err
    finally:
        for p in nodes:
            p.terminate()
        for p in nodes:
            try:
                errors.append(p.communicate(timeout=10)[1].decode(errors="replace"))
            except subprocess.TimeoutExpired:
                p.kill()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return Replay(got, play_err, errors)


def lagged_copy(src: Path, dst: Path, topic: str, lag_ns: int) -> int:
    """`src` rewritten with each `topic` message placed after the messages logged up to
    `lag_ns` later (a recorder that fell behind on that topic writes so): the same messages,
    times and metadata. Returns how many `topic` messages were moved."""
    with BagReader(src) as reader, dst.open("wb") as out:
        messages = list(reader.messages())
        writer = McapWriter(out, DEFAULT_CHUNK_SIZE)
        writer.start(profile="ros2", library="test_bag_launch")
        schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data)
                      for sid, s in reader.schemas.items()}
        ids = {cid: writer.register_channel(c.topic, c.message_encoding,
                                            schema_ids[c.schema_id], dict(c.metadata))
               for cid, c in reader.channels.items()}

        def write(m: RawMessage) -> None:
            writer.add_message(ids[m.channel_id], m.log_time_ns, m.data, m.publish_time_ns)

        held: deque[RawMessage] = deque()
        moved = 0
        for m in messages:
            while held and m.log_time_ns - held[0].log_time_ns > lag_ns:
                write(held.popleft())
            if m.topic == topic:
                held.append(m)
                moved += 1
            else:
                write(m)
        for m in held:
            write(m)
        for name, data in reader.metadata.items():
            writer.add_metadata(name, data)
        writer.finish()
    return moved
