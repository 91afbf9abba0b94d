"""The `ros2 launch` file (src/idiotypic_robot/launch/idiotypic.launch.py), checked without the
`launch` packages (not installable here): it parses, every executable it names is a console
script of setup.py, every parameter it passes is one the node declares (params/table.py), its
arguments are `idiotypic launch`'s options; and, run against stand-ins of launch's classes,
the nodes it starts get values the nodes accept (nodes/preflight.py). test_colcon.py checks
that the install tree holds it."""

from __future__ import annotations

import ast
import importlib.util
import sys
import types
from pathlib import Path
from typing import Any

import pytest

from idiotypic_robot.cli.main import build_parser
from idiotypic_robot.params import sim_time, table

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILE = ROOT / "src" / "idiotypic_robot" / "launch" / "idiotypic.launch.py"
# the summary, the domain guard and the timeline (a developer aid) are the CLI's
CLI_ONLY = {"help", "json", "domain_id", "timeline"}
TREE = ast.parse(LAUNCH_FILE.read_text(), str(LAUNCH_FILE))


def console_scripts() -> set[str]:
    """The executables setup.py's entry_points declare."""
    setup = ast.parse((ROOT / "src" / "idiotypic_robot" / "setup.py").read_text())
    for node in ast.walk(setup):
        if isinstance(node, ast.keyword) and node.arg == "entry_points":
            scripts = ast.literal_eval(node.value)["console_scripts"]
            return {line.split("=")[0].strip() for line in scripts}
    raise AssertionError("setup.py declares no entry_points")


def constant(name: str) -> Any:
    for node in TREE.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError(f"{LAUNCH_FILE.name} defines no {name}")


def launch_options() -> set[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return {a.dest for a in sub.choices["launch"]._actions}


def declared(node: str) -> set[str]:
    return {s.name for s in table.node_specs(node)} | set(table.ROS_BUILTIN_PARAMS)


def test_executables_are_console_scripts_and_parameters_are_declared() -> None:
    nodes, scripts = constant("NODES"), console_scripts()
    assert {"sim_node", "antigen_node", "arbiter_node"} <= set(nodes)
    assert set(nodes) <= scripts
    for call in (n for n in ast.walk(TREE) if isinstance(n, ast.Call)
                 and getattr(n.func, "id", "") == "Node"):
        exe = next(k.value for k in call.keywords if k.arg == "executable")
        assert not isinstance(exe, ast.Constant) or exe.value in scripts
    for node, parameters in nodes.items():
        assert set(parameters) <= declared(node), node
        for lockstep in (False, True):  # what the launchers give it about time
            assert set(sim_time.clock_parameters(node, lockstep)) <= declared(node), node
    assert set(constant("GATES")) <= set(nodes)


def test_arguments_mirror_idiotypic_launch() -> None:
    arguments = constant("ARGUMENTS")
    assert set(arguments) == launch_options() - CLI_ONLY
    used = {arg for parameters in constant("NODES").values() for arg in parameters.values()}
    assert used | {"params"} == set(arguments)


class _Recorded:
    """Stand-in for a launch action: keeps what it was built with."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs


class _Configuration:
    def __init__(self, name: str) -> None:
        self.name = name

    def perform(self, context: dict[str, str]) -> str:
        return context.get(self.name, "")


@pytest.fixture
def launch_file(monkeypatch: pytest.MonkeyPatch) -> types.ModuleType:
    """The launch file imported against stand-ins of `launch` and `launch_ros`."""
    stand_ins = {"launch": {"LaunchDescription": _Recorded},
                 "launch.actions": {"DeclareLaunchArgument": _Recorded,
                                    "OpaqueFunction": _Recorded},
                 "launch.substitutions": {"LaunchConfiguration": _Configuration},
                 "launch_ros": {}, "launch_ros.actions": {"Node": _Recorded}}
    for name, attrs in stand_ins.items():
        module = types.ModuleType(name)
        module.__dict__.update(attrs)
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location("idiotypic_launch_file", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_started_nodes_get_values_they_accept(launch_file: types.ModuleType,
                                              tmp_path: Path) -> None:
    from idiotypic_robot.nodes.preflight import check_node_parameters

    description = launch_file.generate_launch_description()
    names = [a.args[0] for a in description.args[0] if a.args]
    assert names == list(launch_file.ARGUMENTS)
    params = tmp_path / "p.yaml"
    params.write_text("/**:\n  ros__parameters:\n    timeout: 30.0\n")
    context = {"world": "maze", "paratope": "P2", "system": "S2", "seed": "4", "weak": "true",
               "k1": "0.4", "b": "60", "lockstep": "true", "real_time_factor": "0",
               "params": str(params), "record": str(tmp_path / "run.mcap")}
    started = {a.kwargs["executable"]: a.kwargs for a in launch_file._nodes(context)}
    assert list(started) == ["sim_node", "antigen_node", "arbiter_node", "recorder_node"]
    sim = started["sim_node"]["parameters"][-1]
    assert sim["world"] == str(ROOT / "worlds" / "maze.yaml") and sim["lockstep"] is True
    arbiter = started["arbiter_node"]["parameters"][-1]
    assert arbiter["paratope_file"] == str(ROOT / "config" / "paratope" / "P2.csv")
    assert (arbiter["system"], arbiter["learning"], arbiter["b"], arbiter["seed"]) == \
        ("S2", "weak", 60.0, 4)
    for exe, kwargs in started.items():
        *files, values = kwargs["parameters"]
        assert files == ([str(params)] if exe != "recorder_node" else [])
        checked = check_node_parameters(exe, files, values)
        # lockstep:=true: on the sim's /clock are only the taps (antigen_node keeps no time,
        # the lockstep arbiter's one clock reading, its stale stop, is off)
        assert checked["use_sim_time"] is (exe not in table.GRAPH_NODES)
        assert checked["use_sim_time"] is (exe not in sim_time.clockless_nodes(True))
    assert started["arbiter_node"]["parameters"][-1]["stale_periods"] == table.STALE_OFF


def test_the_launch_file_keeps_the_arbiter_on_sim_time_when_free_running(
        launch_file: types.ModuleType) -> None:
    context = {"world": "maze", "paratope": "P2", "lockstep": ""}  # graph.yaml: false
    started = {a.kwargs["executable"]: a.kwargs for a in launch_file._nodes(context)}
    arbiter = started["arbiter_node"]["parameters"][-1]
    assert arbiter["use_sim_time"] is True and "stale_periods" not in arbiter
    assert started["antigen_node"]["parameters"][-1]["use_sim_time"] is False


@pytest.mark.parametrize(("argument", "text", "named"), [
    ("k1", "1.5", "k1"), ("system", "S9", "system"), ("world", "mazee", "world 'mazee'"),
    ("seed", "-1", "seed")])
def test_a_bad_argument_is_refused_naming_it(launch_file: types.ModuleType, argument: str,
                                             text: str, named: str) -> None:
    context = {"world": "maze", "paratope": "P1", argument: text}
    with pytest.raises(RuntimeError, match=f"^{argument}:={text}: .*{named}"):
        launch_file._nodes(context)
