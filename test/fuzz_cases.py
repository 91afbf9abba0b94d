"""Fuzzed input files, mutated from the shipped ones, and the property every loader must keep:
a file is either loaded or refused with one line (InputError); any other exception, or a
message of more than one line, is a defect. Shared by test/test_fuzz_inputs.py (a fixed seed,
few examples) and benchmarks/bench_fuzz.py (many more).

Two kinds of mutation: of the text (bytes inserted, deleted or replaced; lines cut, doubled or
swapped) and, for YAML, of the document (a value replaced by one of another type or an extreme
number, a key deleted or added, a list emptied), then written back as YAML.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml
from hypothesis import strategies as st

from idiotypic_robot.errors import InputError
from idiotypic_robot.paths import config_path, world_path

ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-2**70, 2**70),
    st.sampled_from([0, -1, 1, 2**31, 2**63, 10**18]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.inf, -math.inf, math.nan, 1e308, -1e-308, 0.0, -0.0]),
    st.text(max_size=12), st.sampled_from(["", "P1", "maze.yaml", "S4", "../x", "/dev/zero"]),
    st.lists(st.integers(-3, 20), max_size=4), st.just({}), st.just([]),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


def _loaders() -> dict[str, tuple[Path, Callable[[Path], Any]]]:
    """Input kind -> (the shipped file mutated, the loader that reads it as the project does;
    worlds are parsed and validated but not proved solvable, which takes seconds a file)."""
    from idiotypic_robot.core.antigens import Thresholds
    from idiotypic_robot.core.files import limits
    from idiotypic_robot.core.idiotope import IdiotopeRates
    from idiotypic_robot.core.learning import RewardParams
    from idiotypic_robot.core.tables import read_antibodies, read_idiotope, read_paratope
    from idiotypic_robot.experiments.calibration.plan import load_plan as calibration_plan
    from idiotypic_robot.experiments.protocol import build_protocol, load_settings
    from idiotypic_robot.headless.runner import LoopTiming
    from idiotypic_robot.params import table
    from idiotypic_robot.params.files import read_yaml
    from idiotypic_robot.sim.params import SimParams
    from idiotypic_robot.sim.world.files import parse_world

    def evolution_plan(path: Path) -> Any:
        from idiotypic_robot.experiments.evolution.plan import load_plan

        return load_plan(str(path))

    def world(path: Path) -> Any:
        return parse_world(read_yaml(path, limits()["world_file_bytes"], "world file"),
                           str(path))

    def protocol(path: Path) -> Any:
        doc = read_yaml(path, limits()["protocol_file_bytes"], "protocol file")
        return build_protocol(doc, str(path), load_settings())

    return {
        "calibration": (config_path("calibration", "paper-s1.yaml"), calibration_plan),
        "evolution": (config_path("evolution", "paratopes.yaml"), evolution_plan),
        "world": (world_path("maze.yaml"), world),
        "paratope": (config_path("paratope", "P1.csv"), read_paratope),
        "idiotope": (config_path("idiotope.csv"), read_idiotope),
        "antibodies": (config_path("antibodies.yaml"), read_antibodies),
        "protocol": (config_path("experiments", "main.yaml"), protocol),
        "params-control": (config_path("params", "control.yaml"), LoopTiming.from_yaml),
        "params-sim": (config_path("params", "sim.yaml"), SimParams.from_yaml),
        "params-learning": (config_path("params", "learning.yaml"), RewardParams.from_yaml),
        "params-antigens": (config_path("params", "antigens.yaml"), Thresholds.from_yaml),
        "params-idiotope": (config_path("params", "idiotope.yaml"), IdiotopeRates.from_yaml),
        "params-network": (config_path("params", "network.yaml"), table.NETWORK.load),
    }


LOADERS = _loaders()
KINDS = sorted(LOADERS)


@st.composite
def mutated_text(draw: st.DrawFn, text: str) -> bytes:
    data = bytearray(text.encode("utf-8"))
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["insert", "delete", "replace", "cut", "double", "swap"]))
        at = draw(st.integers(0, max(0, len(data) - 1)))
        if op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=8) | st.sampled_from(
                [b":", b"-", b"[", b"{", b"\n  ", b"&a ", b"*a", b"!!python/object ", b"\t",
                 b"e308", b"nan", b"\xff", b"\x00", b"# "]))
        elif op == "delete":
            del data[at:at + draw(st.integers(1, 40))]
        elif op == "replace" and data:
            data[at] = draw(st.integers(0, 255))
        else:
            lines = bytes(data).split(b"\n")
            i = draw(st.integers(0, len(lines) - 1))
            if op == "cut":
                lines = lines[:i]
            elif op == "double":
                lines.insert(i, lines[i])
            else:
                j = draw(st.integers(0, len(lines) - 1))
                lines[i], lines[j] = lines[j], lines[i]
            data = bytearray(b"\n".join(lines))
    return bytes(data)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (keys and indexes) to a node of a YAML document."""
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


@st.composite
def mutated_doc(draw: st.DrawFn, text: str) -> bytes:
    doc = yaml.safe_load(text)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        path = draw(st.sampled_from(paths))
        if not path:
            doc = draw(ODD_VALUES) if draw(st.integers(0, 9)) == 0 else doc
            continue
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        op = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        if op == "replace":
            parent[path[-1]] = draw(ODD_VALUES)
        elif op == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(ODD_VALUES)
        else:
            parent.append(draw(ODD_VALUES))
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True).encode("utf-8")


def mutation(kind: str) -> st.SearchStrategy[bytes]:
    """A mutated copy of the shipped file of `kind` (document-level too for YAML)."""
    source, _ = LOADERS[kind]
    text = source.read_text(encoding="utf-8")
    if source.suffix == ".yaml":
        return st.one_of(mutated_text(text), mutated_doc(text))
    return mutated_text(text)


def check(kind: str, data: bytes, folder: Path) -> str:
    """Load `data` as an input of `kind`: "loaded" or "refused"; an exception that is not an
    InputError, or a message of more than one line, fails (AssertionError with a reproducer)."""
    source, loader = LOADERS[kind]
    path = folder / source.name
    path.write_bytes(data)
    try:
        loader(path)
    except InputError as exc:
        message = str(exc)
        assert message and "\n" not in message and "Traceback" not in message, \
            f"{kind}: a refusal of more than one line for {data!r}: {message!r}"
        return "refused"
    except Exception as exc:
        raise AssertionError(f"{kind}: {type(exc).__name__}: {exc} (input {data[:2000]!r})") \
            from exc
    return "loaded"
