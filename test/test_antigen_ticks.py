"""antigen_node's grouping of one tick's messages: what a tick still misses is named (the
warning of a dropped incomplete tick says which topic lost a message)."""

from __future__ import annotations

from idiotypic_robot.nodes.antigen_node import _Tick
from idiotypic_robot.topics.names import N_REAR_SONARS, SONAR_TOPIC


def test_a_new_tick_misses_every_topic() -> None:
    sonars = [SONAR_TOPIC.format(i) for i in range(N_REAR_SONARS)]
    assert _Tick().missing() == ["/scan", *sonars, "/blobs", "/odom"]


def test_the_one_missing_message_is_named() -> None:
    t = _Tick()
    t.scan, t.blobs, t.odom = object(), object(), (0.0, 0.0, 0.0)
    for i in range(N_REAR_SONARS):
        if i != 5:
            t.sonar[i] = object()
            t.n_sonar += 1
    assert not t.complete()
    assert t.missing() == [SONAR_TOPIC.format(5)]
    t.sonar[5] = object()
    t.n_sonar += 1
    assert t.complete() and t.missing() == []
