"""The MCAP layout rosbag2 writes, read back by independent readers; damaged files (no ROS)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String

from idiotypic_robot.bag import qos as qosmod
from idiotypic_robot.bag.msgdefs import DELIMITER, full_definition, msg_dependencies
from idiotypic_robot.bag.reader import BagReader, recover
from idiotypic_robot.bag.tf import (
    TF_TYPE,
    Transform,
    encode_tf,
    encode_tf_generated,
    static_transforms,
    transform_from_odom,
    transform_from_odom_cdr,
)
from idiotypic_robot.bag.writer import BagWriter, check_output
from idiotypic_robot.cli.main import main
from idiotypic_robot.errors import InputError

N = 300


def _scan(i: int) -> LaserScan:
    msg = LaserScan()
    msg.header.frame_id = "laser"
    msg.header.stamp.sec = 100 + i
    msg.angle_min, msg.angle_max = -1.5707963, 1.5707963
    msg.range_max = 8.0
    msg.ranges = [0.5 + 0.01 * ((i + k) % 300) for k in range(361)]
    return msg


def write_sample(path: Path, n: int = N) -> None:
    """n strings and n scans at 100 Hz from t = 1 s, plus one /tf_static."""
    offer = [qosmod.default_profile(10)]
    with BagWriter(path, flush_period=1e9, chunk_size=16 * 1024) as w:
        w.add_topic("/chatter", "std_msgs/msg/String", offer, "RIHS01_" + "ab" * 32)
        w.add_topic("/scan", "sensor_msgs/msg/LaserScan", offer + offer)
        w.add_topic(
            "/tf_static", TF_TYPE, [qosmod.default_profile(1, durability="transient_local")]
        )
        frames = static_transforms({"laser": [0.1, 0.0, 0.3, 0.0]}, "base_link", 10**9)
        w.write("/tf_static", encode_tf(frames), 10**9)
        for i in range(n):
            t = 10**9 + i * 10**7
            w.write("/chatter", serialize_message(String(data=f"hello {i}")), t)
            w.write("/scan", serialize_message(_scan(i)), t + 1)


@pytest.fixture
def sample(tmp_path: Path) -> Path:
    path = tmp_path / "sample.mcap"
    write_sample(path)
    return path


def test_header_schemas_and_channel_metadata(sample: Path) -> None:
    with open(sample, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
    assert header.profile == "ros2"
    assert "idiotypic_robot" in header.library
    assert summary is not None and summary.chunk_indexes  # indexed, chunked
    assert all(c.compression == "zstd" for c in summary.chunk_indexes)
    assert len(summary.chunk_indexes) > 1  # the 16 KiB chunk size was honoured
    schemas = {s.name: s for s in summary.schemas.values()}
    assert set(schemas) == {"std_msgs/msg/String", "sensor_msgs/msg/LaserScan", TF_TYPE}
    assert {s.encoding for s in schemas.values()} == {"ros2msg"}
    scan_text = schemas["sensor_msgs/msg/LaserScan"].data.decode()
    assert f"\n{DELIMITER}MSG: std_msgs/Header\n" in scan_text
    assert f"\n{DELIMITER}MSG: builtin_interfaces/Time\n" in scan_text
    tf_text = schemas[TF_TYPE].data.decode()
    assert tf_text.startswith("geometry_msgs/TransformStamped[] transforms\n")
    for dep in ("TransformStamped", "Transform", "Vector3", "Quaternion"):
        assert tf_text.count(f"MSG: geometry_msgs/{dep}\n") == 1
    channels = {c.topic: c for c in summary.channels.values()}
    assert {c.message_encoding for c in channels.values()} == {"cdr"}
    chatter = channels["/chatter"].metadata
    assert chatter["topic_type_hash"] == "RIHS01_" + "ab" * 32
    offered = yaml.safe_load(chatter["offered_qos_profiles"])
    assert offered[0]["reliability"] == "reliable" and offered[0]["history"] == "keep_last"
    assert offered[0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    assert len(yaml.safe_load(channels["/scan"].metadata["offered_qos_profiles"])) == 2
    assert summary.statistics.message_count == 2 * N + 1


@pytest.mark.parametrize("frames", [("odom", "base_link"), ("", ""), ("o", "a_longer_child")])
def test_odometry_bytes_give_the_transform_the_message_does(frames: tuple[str, str]) -> None:
    from nav_msgs.msg import Odometry

    odom = Odometry()
    odom.header.frame_id, odom.child_frame_id = frames
    odom.header.stamp.sec, odom.header.stamp.nanosec = 12, 345_000_000
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    p.x, p.y, p.z, q.z, q.w = 1.25, -3.5, 0.0, 0.3826834, 0.9238795
    odom.twist.twist.linear.x = 0.2
    assert transform_from_odom_cdr(serialize_message(odom)) == transform_from_odom(odom)
    with pytest.raises(ValueError):
        transform_from_odom_cdr(serialize_message(odom)[:40])


def test_the_tf_encoder_writes_the_bytes_of_the_generated_one() -> None:
    many = static_transforms({"laser": [0.1, 0.0, 0.3, 0.0], "sonar_rear_3": [-0.2, 0.1, 0.2, 2.9],
                              "c": [0.0, 0.0, 0.0, -1.0]}, "base_link", 7 * 10**9 + 5)
    odd = [Transform("odom", "base_link", 0, (1.0, 2.0, 3.0), (0.0, 0.0, 0.5, 0.75))]
    for transforms in ([], many[:1], many, odd):
        assert encode_tf(transforms) == encode_tf_generated(transforms)


def test_dependencies_sorted_once_like_rosbag2() -> None:
    text = "std_msgs/Header header\nPoint[] a  # c\nPoint b\nuint8 K=1\nstring<=5 s\n"
    assert msg_dependencies(text, "geometry_msgs") == ["geometry_msgs/Point", "std_msgs/Header"]
    odom = full_definition("nav_msgs/msg/Odometry").text
    blocks = odom.split(DELIMITER)
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert len(names) == len(set(names))  # each type once
    # Depth first, children in sorted order: Header's Time comes right after Header.
    assert names.index("MSG: std_msgs/Header") + 1 == names.index("MSG: builtin_interfaces/Time")


def test_custom_interface_definition_is_complete() -> None:
    d = full_definition("idiotypic_interfaces/msg/BlobArray")
    assert d.encoding == "ros2msg"
    assert "MSG: idiotypic_interfaces/Blob\n" in d.text
    assert "MSG: std_msgs/Header\n" in d.text


def test_rosbags_reads_values_with_types_from_the_bag_schemas(sample: Path) -> None:
    typestore = get_typestore(Stores.EMPTY)
    with open(sample, "rb") as f:
        summary = make_reader(f).get_summary()
    for schema in summary.schemas.values():
        typestore.register(get_types_from_msg(schema.data.decode(), schema.name))
    strings, scans, tfs = [], [], []
    with AnyReader([sample], default_typestore=typestore) as reader:
        for conn, stamp, raw in reader.messages():
            msg = typestore.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == "/chatter":
                strings.append(msg.data)
            elif conn.topic == "/scan":
                scans.append((stamp, msg))
            else:
                tfs.append(msg)
    assert strings == [f"hello {i}" for i in range(N)]
    assert len(scans) == N
    for i, (stamp, msg) in enumerate(scans):
        assert stamp == 10**9 + i * 10**7 + 1
        assert msg.header.stamp.sec == 100 + i
        assert list(msg.ranges) == pytest.approx(list(_scan(i).ranges), abs=1e-6)
    (tf,) = tfs
    t = tf.transforms[0]
    assert (t.header.frame_id, t.child_frame_id) == ("base_link", "laser")
    assert (t.transform.translation.x, t.transform.translation.z) == pytest.approx((0.1, 0.3))


def test_mcap_ros2_decodes_values(sample: Path) -> None:
    with open(sample, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        got = [(ch.topic, m) for _s, ch, _r, m in reader.iter_decoded_messages(["/chatter"])]
    assert [m.data for _t, m in got] == [f"hello {i}" for i in range(N)]


def test_own_reader_info_counts_and_rates(sample: Path) -> None:
    with BagReader(sample) as reader:
        info = reader.info()
    assert info.recovery.complete and info.recovery.error is None
    assert info.message_count == 2 * N + 1
    assert info.topics["/chatter"].count == N
    assert info.topics["/chatter"].frequency == pytest.approx(100.0, rel=1e-6)
    assert info.duration_s == pytest.approx((N - 1) * 0.01 + 1e-9, abs=1e-8)
    assert "rosbag2" in info.metadata  # rosbag2's serialized_metadata record


def test_truncated_file_is_read_transparently_and_recovered(sample: Path, tmp_path: Path) -> None:
    data = sample.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    with BagReader(cut) as reader:
        count = sum(1 for _ in reader.messages())
        rec = reader.recovery
    assert rec is not None and not rec.complete and rec.error
    assert 0 < count < 2 * N + 1
    out = tmp_path / "fixed.mcap"
    result = recover(cut, out)
    assert result.messages == count
    with open(out, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == count
    # All channels survive with their metadata, including ones that were only declared.
    assert {c.topic for c in summary.channels.values()} == {"/chatter", "/scan", "/tf_static"}
    assert main(["bag", "info", str(cut)]) == 0


@pytest.mark.parametrize("damage", ["empty", "garbage", "header_cut", "first_chunk_cut"])
def test_damaged_file_exits_2_with_one_line(
    damage: str, sample: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = bytearray(sample.read_bytes())
    bad = tmp_path / "bad.mcap"
    if damage == "empty":
        bad.write_bytes(b"")
    elif damage == "garbage":
        bad.write_bytes(b"this is not an mcap file at all\n" * 10)
    elif damage == "header_cut":
        bad.write_bytes(bytes(data[:20]))
    else:  # cut inside the first chunk: no message readable
        bad.write_bytes(bytes(data[:200]))
    for command in (["bag", "info"], ["bag", "report", "--out", str(tmp_path / "r")]):
        capsys.readouterr()
        assert main([*command, str(bad)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "Traceback" not in err
        assert str(bad) in err


def test_missing_file_and_bad_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bag", "info", str(tmp_path / "none.mcap")]) == 2
    assert "no such file" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(InputError, match="cannot create folder"):
        check_output(blocker / "sub" / "x.mcap")
    with pytest.raises(InputError, match="MiB free"):
        check_output(tmp_path / "x.mcap", min_free=1 << 60)
    (tmp_path / "exists.mcap").write_bytes(b"")
    with pytest.raises(InputError, match="already exists"):
        check_output(tmp_path / "exists.mcap")


def test_qos_yaml_round_trip_and_integer_form() -> None:
    profiles = [qosmod.default_profile(5, "best_effort", "transient_local")]
    assert qosmod.profiles_from_yaml(qosmod.profiles_to_yaml(profiles)) == profiles
    old = "- history: 1\n  depth: 5\n  reliability: 2\n  durability: 1\n"
    (parsed,) = qosmod.profiles_from_yaml(old)
    assert (parsed["reliability"], parsed["durability"]) == ("best_effort", "transient_local")
    with pytest.raises(InputError, match="reliability"):
        qosmod.profiles_from_yaml("- reliability: sometimes\n")
    offers = [qosmod.default_profile(1, "reliable", "transient_local"),
              qosmod.default_profile(1, "best_effort", "transient_local")]
    request = qosmod.request_for_offers(offers, 100)
    assert (request["reliability"], request["durability"]) == ("best_effort", "transient_local")
