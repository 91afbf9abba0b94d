"""A tiny, self-contained calibration file (the shipped one is tuned separately): S1 in Maze
World, 5 paratopes x 4 seeds = the 20 runs a trial the CLI asks for at least, two free
parameters of the shipped params files, a seeded random sampler."""

from __future__ import annotations

from pathlib import Path

import yaml

CALIBRATION_SEEDS = [100, 101, 102, 103]  # disjoint from every experiment protocol's seeds


def calibration_doc(timeout: float = 3.0, trials: int = 2, **top: object) -> dict:
    return {
        "name": "tiny-calibration",
        "system": "S1",
        "world": "maze.yaml",
        "paratopes": ["P1", "P2", "P3", "P4", "P5"],
        "seeds": CALIBRATION_SEEDS,
        "runs_per_trial": 20,
        "timeout": timeout,
        "parameters": {
            "obstacle_gain": {"file": "params/learning.yaml", "node": "arbiter_node",
                              "key": "obstacle_gain", "low": 0.05, "high": 2.0, "log": True},
            "object_distance": {"file": "params/antigens.yaml", "node": "antigen_node",
                                "key": "object_distance", "low": 0.3, "high": 1.5},
        },
        "targets": {
            "t_mean": {"field": "t", "stat": "mean", "value": 277, "weight": 1},
            "stalls_mean": {"field": "stalls", "stat": "mean", "value": 45, "weight": 1},
        },
        "objective": {"missing_error": 1.0},
        "search": {"sampler": "random", "seed": 3, "startup_trials": 10, "multivariate": False,
                   "trials": trials, "batch": 1},
        **top,
    }


def write_yaml(folder: Path, name: str, doc: dict) -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path
