"""What the anatomy tests share: Maze World's file and the analysis settings and names they
build their runs against (fixed here, not read from config/params/anatomy.yaml, so the runs
built to just meet or just miss a threshold stay so when the config changes)."""

from __future__ import annotations

from pathlib import Path

from idiotypic_robot.experiments.anatomy import AnatomySettings, Names

ROOT = Path(__file__).resolve().parents[1]
MAZE = ROOT / "worlds" / "maze.yaml"
SETTINGS = AnatomySettings(stuck_distance=0.25, stuck_periods=10, cycle_max_period=3,
                           cycle_min_repeats=5, table_rows=10, wedged_periods=10,
                           loop_periods=20, loop_min_antibodies=2, loop_max_antibodies=3,
                           loop_min_turns=2, loop_progress_tolerance=0.25, wander_factor=2.0)
NAMES = Names(tuple(f"ab{i}" for i in range(16)), tuple(f"ag{i}" for i in range(8)))
