"""The Foxglove layout of config/foxglove/, generated from the project's data.

Panels: a 3D view (the world markers, the laser scan, the robot's frames, its trail), the
selected antibody and the dominant antigen over time, the concentrations of every antibody
(labelled from config/antibodies.yaml), the winner's T1 and Tg, and /arbiter/state raw.
Written in the layout JSON that Foxglove's "Import from file..." reads.

    python -m idiotypic_robot.bag.foxglove_layout          # rewrite the committed file
    python -m idiotypic_robot.bag.foxglove_layout --check  # exit 1 if it is out of date
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from idiotypic_robot.argparsing import Parser
from idiotypic_robot.bag.foxglove_server import foxglove_params
from idiotypic_robot.paths import config_path

LAYOUT_FILE = ("foxglove", "idiotypic_robot.json")
ARBITER = "/arbiter/state"
SCAN, WORLD, ODOM = "/scan", "/world", "/odom"
FIXED_FRAME, ROBOT_FRAME = "odom", "base_link"
VIEW_DISTANCE = 14.0  # m, top-down camera height over the robot
SCAN_COLOR, SCAN_POINT_PX = "#ff5050", 3
GRID_SIZE, GRID_DIVISIONS = 20, 20  # m, cells


def layout_path() -> Path:
    return config_path(*LAYOUT_FILE)


def _series(path: str, label: str) -> dict[str, Any]:
    return {"value": path, "enabled": True, "timestampMethod": "receiveTime", "label": label}


def _plot(title: str, series: list[dict[str, Any]]) -> dict[str, Any]:
    return {"foxglovePanelTitle": title, "paths": series, "showXAxisLabels": True,
            "showYAxisLabels": True, "showLegend": True, "legendDisplay": "floating",
            "showPlotValuesInLegend": False, "isSynced": True, "xAxisVal": "timestamp",
            "sidebarDimension": 240}


def _three_d(trail_topic: str) -> dict[str, Any]:
    return {
        "foxglovePanelTitle": "World, scan and trail",
        "followMode": "follow-position",
        "followTf": ROBOT_FRAME,
        "cameraState": {"perspective": False, "distance": VIEW_DISTANCE, "phi": 0.0,
                        "thetaOffset": 90.0, "target": [0, 0, 0], "targetOffset": [0, 0, 0],
                        "targetOrientation": [0, 0, 0, 1], "fovy": 45, "near": 0.5,
                        "far": 5000},
        "scene": {"transforms": {"showLabel": True, "axisScale": 0.4}},
        "transforms": {},
        "topics": {
            WORLD: {"visible": True},
            SCAN: {"visible": True, "colorMode": "flat", "flatColor": SCAN_COLOR,
                   "pointSize": SCAN_POINT_PX},
            trail_topic: {"visible": True},
            ODOM: {"visible": True, "type": "arrow"},
        },
        "layers": {"grid": {"visible": True, "layerId": "foxglove.Grid",
                            "frameId": FIXED_FRAME, "size": GRID_SIZE,
                            "divisions": GRID_DIVISIONS, "order": 1}},
    }


def build_layout() -> dict[str, Any]:
    from idiotypic_robot.core.tables import read_antibodies

    params = foxglove_params()
    names = read_antibodies().names
    winner = params["winner_topic"]
    config = {
        "3D!world": _three_d(params["trail_topic"]),
        "StateTransitions!selection": {
            "foxglovePanelTitle": "Selected antibody and dominant antigen",
            "paths": [_series(f"{ARBITER}.winner", "selected antibody"),
                      _series(f"{ARBITER}.dominant", "dominant antigen")],
            "isSynced": True},
        "Plot!concentrations": _plot("Concentrations", [
            _series(f"{ARBITER}.concentrations[{i}]", f"{i} {name}")
            for i, name in enumerate(names)]),
        "Plot!winner": _plot("Winner's T1 and Tg", [
            _series(f"{winner}.t1", "T1 (antigen stimulation)"),
            _series(f"{winner}.tg", "Tg (total strength)")]),
        "RawMessages!state": {"foxglovePanelTitle": "/arbiter/state", "topicPath": ARBITER,
                              "diffEnabled": False, "diffMethod": "custom",
                              "diffTopicPath": "", "showFullMessageForDiff": False},
    }
    plots = {"first": "Plot!concentrations", "second": "Plot!winner", "direction": "column",
             "splitPercentage": 60}
    charts = {"first": "StateTransitions!selection", "second": plots, "direction": "column",
              "splitPercentage": 25}
    right = {"first": charts, "second": "RawMessages!state", "direction": "row",
             "splitPercentage": 70}
    return {
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": {"first": "3D!world", "second": right, "direction": "row",
                   "splitPercentage": 40},
    }


def render() -> str:
    return json.dumps(build_layout(), indent=2) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = Parser(prog="python -m idiotypic_robot.bag.foxglove_layout")
    parser.add_argument("--check", action="store_true", help="exit 1 if the file is stale")
    args = parser.parse_args(argv)
    path = layout_path()
    text = render()
    if args.check:
        current = path.read_text() if path.is_file() else ""
        if current != text:
            print(f"{path} is out of date: run python -m idiotypic_robot.bag.foxglove_layout",
                  file=sys.stderr)
            return 1
        return 0
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
