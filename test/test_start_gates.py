"""The start of a launched graph without a fixed settle time: each node's writers must have
matched every reader the launch starts before tick 0 (a reader misses what a writer sent
before matching it). antigen_node and arbiter_node say so on a latched topic
(ManagedNode.announce_when_matched); the launcher gives every node the count of its readers
(cli/launch_nodes.start_gates) and the sim waits for all the gates."""

from __future__ import annotations

from pathlib import Path

import pytest
from graph_helpers import close, ros_node, spin_until

from idiotypic_robot.cli.launch_nodes import GATE_TOPIC, node_overrides, prepare_record
from idiotypic_robot.cli.main import build_parser
from idiotypic_robot.errors import InputError
from idiotypic_robot.params.table import STALE_OFF


def test_a_node_says_ready_only_once_its_writer_matched_every_reader(
    ros_env: dict[str, str]
) -> None:
    from std_msgs.msg import Bool, String

    from idiotypic_robot.nodes.common import QOS_LATCHED, ManagedNode

    ctx, helper, _ex = ros_node("gate_writer_host")
    node = ManagedNode("gated_writer", context=ctx)
    lctx, listener, ex = ros_node("gate_listener")
    try:
        pub = node.create_publisher(String, "/gated_topic", 10)
        node.announce_when_matched({"/gated_topic": pub}, "/gated_topic:2", "/gated_ready")
        said: list[bool] = []
        listener.create_subscription(Bool, "/gated_ready", lambda m: said.append(m.data),
                                     QOS_LATCHED)
        listener.create_subscription(String, "/gated_topic", lambda _m: None, 10)
        assert not spin_until(ex, lambda: bool(said), 2.0), "ready with one reader of two"
        listener.create_subscription(String, "/gated_topic", lambda _m: None, 10)
        assert spin_until(ex, lambda: said == [True], 20), said
        with pytest.raises(InputError, match="/elsewhere is not a topic this node publishes"):
            node.announce_when_matched({"/gated_topic": pub}, "/elsewhere:1", "/gated_2")
    finally:
        node.destroy_node()
        close(lctx, listener, ex)
        close(ctx, helper, _ex)


def _overrides(tmp_path: Path, *extra: str) -> dict[str, dict]:
    args = build_parser("launch").parse_args(
        ["launch", "--world", "maze", "--paratope", "P2", *extra])
    args.arbiter_id = "arbiter_node/test"
    prepare_record(args)
    return node_overrides(args)


@pytest.mark.parametrize(("extra", "odom", "antigens", "state", "cmd", "on_sim_time"), [
    ((), 2, 1, 2, 1, 1),  # free running: the sim reads no /antigens; the arbiter's clock
    (("--record", "{bag}"), 3, 2, 3, 2, 1),
    (("--lockstep",), 2, 2, 2, 1, 0),  # lockstep: the arbiter reads no clock either
    (("--lockstep", "--record", "{bag}"), 3, 3, 3, 2, 0),
    (("--lockstep", "--record", "{bag}", "--foxglove", "0"), 4, 4, 4, 3, 0),
])
def test_the_launcher_gives_each_writer_the_readers_it_starts(
    tmp_path: Path, extra: tuple[str, ...], odom: int, antigens: int, state: int, cmd: int,
    on_sim_time: int) -> None:
    over = _overrides(tmp_path, *(e.format(bag=tmp_path / "r.mcap") for e in extra))
    sim, antigen, arbiter = over["sim_node"], over["antigen_node"], over["arbiter_node"]
    counts = dict(item.split(":") for item in sim["start_subscribers"].split(","))
    taps = odom - 2  # the recorder, the bridge: each reads every topic, and /clock twice
    # /clock: the arbiter unless in lockstep (antigen_node keeps no time:
    # params/sim_time.py clockless_nodes), the taps
    assert {t: counts[t] for t in ("/odom", "/run/status", "/clock", "/scan", "/sonar/rear_7")} \
        == {"/odom": str(odom), "/run/status": str(odom),
            "/clock": str(on_sim_time + 2 * taps),
            "/scan": str(1 + taps), "/sonar/rear_7": str(1 + taps)}
    assert sim["start_settle"] == 0.0
    assert (arbiter["use_sim_time"], antigen["use_sim_time"]) == (bool(on_sim_time), False)
    assert ("stale_periods" in arbiter) is (not on_sim_time)  # no clock, no stale stop
    assert arbiter.get("stale_periods", STALE_OFF) == STALE_OFF
    assert antigen["start_subscribers"] == f"/antigens:{antigens}"
    assert arbiter["start_subscribers"] == f"/arbiter/state:{state},/cmd_vel:{cmd}"
    gates = [GATE_TOPIC.format(node=n) for n in ("antigen_node", "arbiter_node")]
    assert [antigen["ready_output"], arbiter["ready_output"]] == gates
    assert sim["ready_topic"].split(",")[1:] == gates


def test_a_params_files_start_subscribers_are_kept(tmp_path: Path) -> None:
    params = tmp_path / "p.yaml"
    params.write_text('sim_node:\n  ros__parameters:\n    start_subscribers: "/mine:1"\n')
    over = _overrides(tmp_path, "--lockstep", "--params", str(params))
    assert over["sim_node"]["start_subscribers"].startswith("/mine:1,/odom:2,")


def test_lockstep_is_the_flags_as_the_sim_gets_it(tmp_path: Path) -> None:
    """A params file's lockstep: true is overridden by the launcher's -p lockstep:=false, so
    the gates count a free-running sim's readers (it reads no /antigens)."""
    params = tmp_path / "p.yaml"
    params.write_text("sim_node:\n  ros__parameters:\n    lockstep: true\n")
    over = _overrides(tmp_path, "--params", str(params), "--record", str(tmp_path / "r.mcap"))
    assert over["sim_node"]["lockstep"] is False
    assert over["antigen_node"]["start_subscribers"] == "/antigens:2"  # the arbiter, the recorder
    assert "pace_topics" not in over["sim_node"]
