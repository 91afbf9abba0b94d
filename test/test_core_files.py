"""The project's one YAML loader and text reader: duplicate keys, YAML 1.2 floats, binary and
non-UTF-8 files named with the byte offset, size limits."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from idiotypic_robot.core.files import limits
from idiotypic_robot.errors import InputError
from idiotypic_robot.params.files import parse_yaml, read_text, read_yaml


def test_exponent_numbers_are_floats() -> None:
    doc = parse_yaml("a: 1e308\nb: 2E-3\nc: -1.5e+2\nd: 1.0e5\ne: 3\nf: .inf\ng: '1e3'\n", "t")
    assert doc["a"] == 1e308 and isinstance(doc["a"], float)
    assert doc["b"] == 2e-3 and doc["c"] == -150.0 and doc["d"] == 1e5
    assert doc["e"] == 3 and isinstance(doc["e"], int)
    assert math.isinf(doc["f"])
    assert doc["g"] == "1e3"  # quoted stays a string
    assert parse_yaml("v: 1.5\nw: 0.05\nx: 1_000.5\n", "t") == {"v": 1.5, "w": 0.05, "x": 1000.5}
    assert parse_yaml("name: e5\nid: 12e\n", "t") == {"name": "e5", "id": "12e"}


def test_duplicate_keys_are_errors_naming_key_and_lines() -> None:
    with pytest.raises(InputError) as info:
        parse_yaml("a: 1\nb:\n  c: 2\n  c: 3\n", "dup.yaml")
    msg = str(info.value)
    assert msg.startswith("dup.yaml: ") and "'c'" in msg and "lines 3 and 4" in msg, msg
    # the same key in two different mappings is fine; merge keys still work
    assert parse_yaml("x: {a: 1}\ny: {a: 2}\n", "t") == {"x": {"a": 1}, "y": {"a": 2}}
    merged = parse_yaml("base: &b {a: 1, b: 2}\nmore:\n  <<: *b\n  b: 3\n", "t")
    assert merged["more"] == {"a": 1, "b": 3}


def test_invalid_yaml_is_one_line_with_the_line_number() -> None:
    with pytest.raises(InputError) as info:
        parse_yaml("a: [1, 2\nb: 3\n", "bad.yaml")
    msg = str(info.value)
    assert msg.startswith("bad.yaml: not valid YAML") and "line" in msg and "\n" not in msg


@pytest.mark.parametrize(("data", "offset", "what"), [
    (b"name: maze\n\x00\x01\x02binary", 11, "NUL byte at offset 11"),
    (b"name: caf\xe9\n", 9, "byte 0xe9 at offset 9"),
    (b"\x89PNG\r\n\x1a\n\x00\x00", 0, "byte 0x89 at offset 0"),
])
def test_binary_and_non_utf8_files_name_the_byte_offset(
    tmp_path: Path, data: bytes, offset: int, what: str
) -> None:
    path = tmp_path / "in.yaml"
    path.write_bytes(data)
    for read in (read_text, read_yaml):
        with pytest.raises(InputError) as info:
            read(path)
        msg = str(info.value)
        assert msg.startswith(f"{path}: ") and what in msg and "\n" not in msg, msg


def test_size_limit_is_refused_before_reading(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    path.write_text("".join(f"k{i:03d}: {i:03d}\n" for i in range(50)))  # 50 lines of 10 bytes
    with pytest.raises(InputError, match=r"500 bytes is above the limit of 499 bytes"):
        read_yaml(path, max_bytes=499, what="world file")
    assert len(read_yaml(path, max_bytes=500)) == 50


def test_directories_and_missing_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="is a directory"):
        read_text(tmp_path)
    with pytest.raises(InputError, match="cannot read"):
        read_text(tmp_path / "none.yaml")


def test_limits_file() -> None:
    values = limits()
    assert values["world_file_bytes"] >= 100_000 and values["protocol_runs"] >= 1000


@pytest.mark.parametrize("value", ["null", "[1, null]", "[true]", "[99]", "'1, 2'"])
def test_obstacle_avoidance_that_is_not_a_list_of_ids_is_one_line(tmp_path: Path,
                                                                  value: str) -> None:
    from idiotypic_robot.core.tables import read_antibodies
    from idiotypic_robot.paths import config_path

    text = config_path("antibodies.yaml").read_text()
    bad = tmp_path / "antibodies.yaml"
    bad.write_text(re.sub(r"(?m)^obstacle_avoidance:.*$", f"obstacle_avoidance: {value}", text))
    with pytest.raises(InputError, match=r"antibodies.yaml: obstacle_avoidance must be a list "
                                         r"of antibody ids 0-15"):
        read_antibodies(bad)
