"""The calibration objective's progress term and finishing gate, and pruning by rungs."""

from __future__ import annotations

import itertools
import json
import math
import statistics
from pathlib import Path

import pytest
import yaml

from idiotypic_robot.experiments.calibration.objective import run_progress, trial_value
from idiotypic_robot.experiments.calibration.plan import Gate, load_plan
from idiotypic_robot.experiments.calibration.search import calibrate, open_study
from idiotypic_robot.headless.metrics import ScoreParams, summarise_selections
from idiotypic_robot.paths import config_path, world_path
from idiotypic_robot.sim.world.files import load_world
from idiotypic_robot.sim.world.model import route_left, route_length

MAZE = load_world(world_path("maze.yaml"))


def result(finished: bool, pose: tuple[float, float], passed: int, t: float = 1200.0) -> dict:
    out = summarise_selections([], t=t, finished=finished,
                               params=ScoreParams(phi=1.0, good_score=1.0, bad_score=2.0))
    out.update(doorways_passed=passed, final_pose=[pose[0], pose[1], 0.0])
    return out


def test_route_is_doorway_centres_then_the_goal_line():
    doors = [d.at for d in MAZE.doorways]
    start = (MAZE.start.x, MAZE.start.y)
    legs = [start, *doors]
    (ax, _), _ = MAZE.goal.line  # the line across room F is vertical at x = ax
    expected = sum(math.dist(a, b) for a, b in itertools.pairwise(legs)) + abs(doors[-1][0] - ax)
    assert route_length(MAZE) == pytest.approx(expected)
    # at doorway 2's centre having passed two: the legs from doorway 2 on are left
    assert route_left(MAZE, *doors[2], 2) == pytest.approx(expected - sum(
        math.dist(a, b) for a, b in itertools.pairwise(legs[:4])))


def test_progress_of_finished_unfinished_and_started_runs():
    assert run_progress(result(True, (0.0, 0.0), 5, t=300.0), MAZE) == 1.0
    assert run_progress(result(False, (MAZE.start.x, MAZE.start.y), 0), MAZE) == 0.0
    door = MAZE.doorways[0].at
    expected = math.dist((MAZE.start.x, MAZE.start.y), door) / route_length(MAZE)
    assert run_progress(result(False, door, 1), MAZE) == pytest.approx(expected)
    assert run_progress({"finished": False, "doorways_passed": 0}, MAZE) == 0.0  # no pose


def test_gate_ranks_every_trial_through_it_above_every_trial_short_of_it(tmp_path: Path):
    plan = load_plan("paper-s1")
    gate = Gate(finished=0.9, offset=10.0)
    door = MAZE.doorways[2].at
    all_done = [result(True, (0.0, 0.0), 5, t=1100.0) for _ in range(10)]
    short = [result(True, (0.0, 0.0), 5, t=300.0) for _ in range(8)] + [
        result(False, door, 3) for _ in range(2)]
    v_done, _, info = trial_value(plan.targets, all_done, plan.missing_error, gate, MAZE)
    assert info == {"finished_fraction": 1.0, "progress": 1.0, "distance": v_done}
    v_short, _, info = trial_value(plan.targets, short, plan.missing_error, gate, MAZE)
    progress = (8 + 2 * run_progress(short[-1], MAZE)) / 10
    assert info["progress"] == pytest.approx(progress)
    assert v_short == pytest.approx(10.0 + 1.0 - progress)
    assert v_done < 10.0 < v_short  # 1100 s each is far off the paper, yet through the gate
    further = short[:8] + [result(False, MAZE.doorways[4].at, 5) for _ in range(2)]
    v_further, _, _ = trial_value(plan.targets, further, plan.missing_error, gate, MAZE)
    assert v_further < v_short  # short of the gate, the run that got further ranks higher


def progress_runner(config) -> dict:
    """A stand-in runner: the run gets as far along the route as obstacle_gain / 2 says (the
    trial's sampled value), never finishing; so trials rank by that value."""
    gain = config["config_files"]["params/learning.yaml"]["arbiter_node"]["ros__parameters"][
        "obstacle_gain"]
    world = load_world(config["world"])
    (x0, y0), (x1, y1) = (world.start.x, world.start.y), world.doorways[0].at
    f = min(1.0, gain / 2.0)
    return {**result(False, (x0 + f * (x1 - x0), y0 + f * (y1 - y0)), 0), "world": world.name}


def tiny_pruned(tmp_path: Path) -> Path:
    doc = yaml.safe_load(config_path("calibration", "paper-s1.yaml").read_text())
    doc.update(name="pruned", paratopes=["P1", "P2"], seeds=[100, 101], runs_per_trial=4,
               timeout=5.0)
    doc["parameters"] = {k: v for k, v in doc["parameters"].items()
                         if k in ("obstacle_gain", "enclosed_gain")}
    doc["search"].update(trials=6, startup_trials=10, batch=1)
    doc["search"]["prune"] = {"pruner": "median", "after_runs": [2], "startup_trials": 1}
    path = tmp_path / "pruned.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_a_trial_worse_than_the_median_at_a_rung_stops_there(tmp_path: Path):
    plan = load_plan(str(tiny_pruned(tmp_path)), min_runs=4)
    out = tmp_path / "out"
    calibrate(plan, out, workers=1, progress=False, runner=progress_runner)
    trials = open_study(plan, out, resume=True).get_trials()
    assert len(trials) == 6
    seen: list[float] = []  # rung values of the trials before, as MedianPruner compares
    for t in trials:
        rung = t.intermediate_values[2]
        assert rung == pytest.approx(10.0 + 1.0 - min(1.0, t.params["obstacle_gain"] / 2.0)
                                     * math.dist((MAZE.start.x, MAZE.start.y),
                                                 MAZE.doorways[0].at) / route_length(MAZE))
        pruned = bool(seen) and rung > statistics.median(seen)
        assert t.state.name == ("PRUNED" if pruned else "COMPLETE"), t.number
        lines = (out / "trials" / f"trial-{t.number:04d}" / "results.jsonl").read_text()
        runs = [json.loads(x)["run_id"] for x in lines.splitlines()]
        assert len(runs) == (2 if pruned else 4)  # a pruned trial runs no further
        assert {r.split("/")[-1] for r in runs[:2]} == {"s100"}  # the first rung: one seed
        seen.append(rung)
    assert {t.state.name for t in trials} == {"PRUNED", "COMPLETE"}
