"""idiotypic_interfaces: built into the venv, importable in a fresh process, usable on DDS."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

EXPECTED_FIELDS = {
    "Blob": {
        "color": "uint32", "area": "uint32", "x": "float", "y": "float", "left": "uint32",
        "right": "uint32", "top": "uint32", "bottom": "uint32", "range": "float",
    },
    "BlobArray": {
        "header": "std_msgs/Header", "image_width": "uint32", "image_height": "uint32",
        "blobs": "sequence<idiotypic_interfaces/Blob>",
    },
    "ArbiterState": {
        "header": "std_msgs/Header", "system": "string", "weak": "boolean", "k1": "double",
        "b": "double", "k2": "double", "presenting": "boolean[8]", "dominant": "uint8",
        "stage1_winner": "uint8", "winner": "uint8",
        **{k: "double[16]" for k in ("t1", "t2", "t3", "tg", "concentrations", "activations")},
        "paratope": "double[128]", "idiotope_mode": "string", "idiotope": "double[128]",
        "reward": "double", "penalised": "boolean",
        "period": "uint32", "phase": "uint8", "linear": "double", "angular": "double",
        "arbiter_id": "string",
    },
    "RunStatus": {
        "header": "std_msgs/Header", "finished": "boolean", "timed_out": "boolean",
        "time": "double", "stalls": "uint32", "room": "string", "doorways_passed": "uint32",
        "error": "string", "published_topics": "sequence<string>",
        "published_counts": "sequence<uint64>",
    },
}


def test_fresh_process_imports_every_message() -> None:
    """A new interpreter (no bootstrap flag, no library path) goes through the wheel's
    re-exec and finds the built C libraries of the messages."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH")}
    code = (
        "import json\n"
        "from idiotypic_interfaces import msg\n"
        "names = ['Blob', 'BlobArray', 'Antigens', 'ArbiterState', 'RunStatus']\n"
        "print(json.dumps({n: getattr(msg, n).get_fields_and_field_types() for n in names}))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=60, check=True)
    import json

    fields = json.loads(out.stdout)
    for name, expected in EXPECTED_FIELDS.items():
        assert fields[name] == expected, name
    antigens = fields["Antigens"]
    assert antigens["presenting"] == "boolean[8]"
    assert antigens["marker"] == "idiotypic_interfaces/Blob"
    for key in ("min_range", "average", "rear_mean"):
        assert antigens[key] == "double"
    for key in ("x", "y", "yaw"):
        assert antigens[key] == "double"
    assert antigens["period"] == "uint32" and antigens["phase"] == "uint8"


def test_constants() -> None:
    from idiotypic_interfaces.msg import Antigens, ArbiterState

    assert (Antigens.PHASE_ARBITRATE, Antigens.PHASE_LEARN, Antigens.PHASE_CONTROL) == (0, 1, 2)
    assert Antigens.NUM_ANTIGENS == 8 and ArbiterState.NUM_ANTIBODIES == 16


def test_definitions_installed_for_recorders() -> None:
    """The MCAP recorder needs the .msg text of every custom type."""
    share = Path(sys.prefix) / "share" / "idiotypic_interfaces" / "msg"
    for name in ("Blob", "BlobArray", "Antigens", "ArbiterState", "RunStatus"):
        text = (share / f"{name}.msg").read_text()
        assert text.strip()
    assert "Blob[] blobs" in (share / "BlobArray.msg").read_text()


def test_cdr_round_trip() -> None:
    from rclpy.serialization import deserialize_message, serialize_message

    from idiotypic_interfaces.msg import Antigens, Blob

    msg = Antigens(dominant=5, min_range=0.25, period=41, phase=Antigens.PHASE_LEARN,
                   marker_visible=True, marker=Blob(color=0x00FFFF, area=1200, range=1.5))
    msg.presenting[1] = msg.presenting[3] = msg.presenting[5] = True
    back = deserialize_message(serialize_message(msg), Antigens)
    assert back == msg
    assert list(back.presenting) == [False, True, False, True, False, True, False, False]


def test_pub_sub_round_trip(ros_env: dict[str, str]) -> None:
    """An ArbiterState goes over DDS (a real publisher and subscriber) unchanged."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from idiotypic_interfaces.msg import ArbiterState
    from idiotypic_robot.nodes.common import QOS_STREAM

    context = Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("roundtrip", context=context)
        received: list[ArbiterState] = []
        node.create_subscription(ArbiterState, "/arbiter/state", received.append, 10)
        pub = node.create_publisher(ArbiterState, "/arbiter/state", QOS_STREAM)
        sent = ArbiterState(system="S3", dominant=5, stage1_winner=14, winner=10,
                            reward=-0.5, penalised=True, period=7)
        sent.t1[14] = 1.7825
        sent.tg[10] = 1.8154
        sent.concentrations[:] = 1.0
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 10
        while not received and time.monotonic() < deadline:
            pub.publish(sent)
            executor.spin_once(timeout_sec=0.1)
        executor.shutdown()
        node.destroy_node()
    finally:
        context.try_shutdown()
    assert received, "no ArbiterState received within 10 s"
    assert received[0] == sent
