"""`idiotypic anatomy`: rooms, stuck windows, antibody cycles and rewards of a run with a known
6/7 alternation, the CLI's bad inputs and JSON, a bag, a results dir, and one real short run."""

from __future__ import annotations

import dataclasses
import json
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from anatomy_helpers import MAZE, NAMES, ROOT, SETTINGS
from results_helpers import write_results

from idiotypic_robot.cli.main import main
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.anatomy import AnatomySettings, analyse_run
from idiotypic_robot.experiments.anatomy_results import analyse_results
from idiotypic_robot.sim.geometry import point_in_polygon
from idiotypic_robot.sim.world.files import load_world
from idiotypic_robot.sim.world.model import Pose, Room

# Winners of the two moving phases: no pattern of 1-3 repeats 5 times in a row.
MOVING_1 = [0, 1, 2, 3, 4, 5, 0, 2, 1, 3, 5, 4, 0, 1, 3, 2, 4, 5, 1, 0]
MOVING_3 = [15, 0, 2, 15, 1, 0, 15, 2, 1, 15, 0, 1, 2, 15, 0, 2, 1, 15, 1, 0]


@pytest.fixture(scope="module")
def maze():
    return load_world(MAZE)


@pytest.fixture(scope="module")
def two_rooms(maze):
    """Room A = [0, 10] x [0, 10], room B = [10, 20] x [0, 10], one doorway A -> B, start
    (1, 5); the rest of the maze stays (the anatomy reads rooms, doorways, start)."""
    door = dataclasses.replace(maze.doorways[0], from_room="A", to_room="B")
    return dataclasses.replace(
        maze, rooms=(Room("A", ((0, 0), (10, 0), (10, 10), (0, 10))),
                     Room("B", ((10, 0), (20, 0), (20, 10), (10, 10)))),
        doorways=(door,), start=Pose(1.0, 5.0, 0.0))


def known_run() -> dict[str, Any]:
    """60 periods of 1 s at 10 ticks each along y = 5: periods 0-19 driving at 0.3 m/s from
    x = 1 to 7, periods 20-39 still at x = 7 alternating antibodies 6 (antigen 1) and 7
    (antigen 2), periods 40-59 driving at 0.35 m/s into room B (x > 10 from t = 48.6 s)."""
    traj = []
    for k in range(1, 601):
        t = k / 10
        x = 1 + 0.3 * min(t, 20) + (0.35 * (t - 40) if t > 40 else 0.0)
        p = min(int(t), 59) if k % 10 else k // 10 - 1  # the period that produced the step
        winner = (MOVING_1 + [6, 7] * 10 + MOVING_3)[p]
        traj.append([round(t, 4), round(x, 4), 5.0, 0.0, winner])
    sels = []
    for p in range(60):
        if p < 20:
            winner, dominant, reward = MOVING_1[p], 3, 0.05
        elif p < 40:
            winner = 6 if p % 2 == 0 else 7
            dominant = 1 if winner == 6 else 2
            reward = 0.01 if winner == 6 else (-0.02 if p % 4 == 1 else 0.04)
        else:
            winner, dominant, reward = MOVING_3[p - 40], 7, 0.1
        sels.append({"period": p, "t": float(p), "dominant": dominant, "presenting": [dominant],
                     "stage1_winner": winner, "winner": winner,
                     "reward": None if p == 59 else reward})
    return {"world": "two rooms", "finished": False, "t": 60.0, "doorways_passed": 1,
            "system": "S1", "seed": 1, "trajectory": traj, "selections": sels}


def test_known_cycle_stuck_window_and_rooms(two_rooms) -> None:
    doc = analyse_run(known_run(), two_rooms, SETTINGS, NAMES)
    assert [(w["start_period"], w["end_period"], w["t_start"], w["t_end"]) for w in doc["stuck"]] \
        == [(20, 39, 20.0, 40.0)]
    stuck = doc["stuck"][0]
    assert (stuck["room"], stuck["x"], stuck["y"], stuck["displacement_m"]) == ("A", 7.0, 5.0, 0)
    assert {a["id"]: a["periods"] for a in stuck["antigens"]} == {1: 10, 2: 10}
    assert {a["id"]: a["periods"] for a in stuck["antibodies"]} == {6: 10, 7: 10}
    assert {(q["antibody"], q["antigen"]): q["periods"] for q in stuck["pairs"]} == \
        {(6, 1): 10, (7, 2): 10}
    assert [(c["pattern"], c["repeats"], c["start_period"], c["end_period"], c["t_start"],
             c["t_end"], c["displacement_m"]) for c in doc["cycles"]] == \
        [([6, 7], 10, 20, 39, 20.0, 40.0, 0.0)]
    assert doc["cycles"][0]["names"] == ["ab6", "ab7"] and doc["cycles"][0]["goes_nowhere"]
    rooms = {r["room"]: r for r in doc["rooms"]}
    assert rooms["A"]["time_s"] == pytest.approx(48.6) and rooms["B"]["time_s"] == \
        pytest.approx(11.4)
    assert (rooms["B"]["first_in"], rooms["A"]["visits"], rooms["B"]["visits"]) == (48.6, 1, 1)
    assert doc["doorways"] == [{"doorway": 1, "from": "A", "to": "B", "entered_at": 48.6}]
    assert doc["end"]["room"] == "B" and doc["end"]["x"] == pytest.approx(14.0)
    assert doc["verdict"].startswith(
        "did not finish: 20 of 60 periods stuck in 1 window(s), the longest 20 periods in room "
        "A from t = 20 s alternating 6/7 (ab6/ab7) in 100% of them under antigens 1/2 "
        "(ag1/ag2) with 0.00 m displacement; ended in room B (11 s of the run there) at (14.00, "
        "5.00) m")
    assert doc["verdict_key"] == "not finished in room B: stuck 6/7"


def test_shorter_windows_longer_distance_and_repeats_change_what_is_found(two_rooms) -> None:
    loose = dataclasses.replace(SETTINGS, stuck_distance=0.5)  # 0.3 m in the last period
    assert [(w["start_period"], w["end_period"]) for w in
            analyse_run(known_run(), two_rooms, loose, NAMES)["stuck"]] == [(19, 40)]
    strict = dataclasses.replace(SETTINGS, cycle_min_repeats=11)
    assert analyse_run(known_run(), two_rooms, strict, NAMES)["cycles"] == []
    single = dataclasses.replace(SETTINGS, cycle_max_period=1)
    assert analyse_run(known_run(), two_rooms, single, NAMES)["cycles"] == []


def test_a_cycle_that_moves_is_not_a_loss(two_rooms) -> None:
    run = known_run()
    for s in run["selections"][40:]:
        s["winner"] = 15  # one antibody for periods 40-59 while the robot drives 7 m
    doc = analyse_run(run, two_rooms, SETTINGS, NAMES)
    moving = [c for c in doc["cycles"] if c["pattern"] == [15]]
    assert [(c["start_period"], c["end_period"], c["goes_nowhere"]) for c in moving] == \
        [(40, 59, False)]
    assert moving[0]["displacement_m"] == pytest.approx(7.0)
    assert doc["verdict_key"] == "not finished in room B: stuck 6/7"
    no_windows = dataclasses.replace(SETTINGS, stuck_periods=100)  # longer than the run
    doc = analyse_run(run, two_rooms, no_windows, NAMES)
    assert doc["stuck"] == [] and doc["verdict_key"] == "not finished in room B: cycle 6/7"
    assert "20 of 60 periods in 1 cycle(s) going nowhere" in doc["verdict"]


def test_reward_statistics_per_pair(two_rooms) -> None:
    rows = {(r["antibody"], r["antigen"]): r for r in
            analyse_run(known_run(), two_rooms, SETTINGS, NAMES)["rewards"]}
    six, seven = rows[(6, 1)], rows[(7, 2)]
    assert (six["count"], six["scored"], six["mean"], six["min"], six["max"], six["positive"]) \
        == (10, 10, 0.01, 0.01, 0.01, 1.0)
    assert (seven["count"], seven["mean"], seven["min"], seven["max"], seven["positive"]) == \
        (10, 0.01, -0.02, 0.04, 0.5)
    last = rows[(MOVING_3[-1], 7)]  # period 59 was never scored
    assert last["count"] == last["scored"] + 1
    assert sum(r["count"] for r in rows.values()) == 60


def test_settings_come_from_the_params_file_and_are_checked() -> None:
    from idiotypic_robot.params import table

    assert AnatomySettings.load() == AnatomySettings(**table.ANATOMY.load())
    assert AnatomySettings.load(stuck_periods=3).stuck_periods == 3
    with pytest.raises(InputError, match="stuck_distance"):
        AnatomySettings.load(stuck_distance=-1.0)


@pytest.mark.parametrize(("content", "expected"), [
    (None, "no such file"),
    ("{not json", "not valid JSON"),
    ('{"trajectory": [], "t": 1, "finished": false}', "'selections' missing"),
    ('{"trajectory": [[0, 1]], "selections": [], "t": 1, "finished": false}', "trajectory[0]"),
    ('{"trajectory": [], "selections": [{"period": 0, "t": 0, "dominant": 3, "winner": 0}], '
     '"t": 1, "finished": false}', "'trajectory' is empty"),
])
def test_bad_input_is_one_line_and_status_2(tmp_path, capsys, content, expected) -> None:
    path = tmp_path / "run.json"
    if content is not None:
        path.write_text(content)
    assert main(["anatomy", str(path)]) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1 and "Traceback" not in err
    assert main(["anatomy", str(path), "--stuck-periods", "0"]) == 2


def _write(tmp_path: Path, doc: dict[str, Any]) -> Path:
    path = tmp_path / "run.json"
    path.write_text(json.dumps(doc))
    return path


def test_cli_json_parses_and_names_the_world(tmp_path, capsys, maze) -> None:
    path = _write(tmp_path, {**known_run(), "world": maze.name})  # found by its name
    assert main(["anatomy", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["world"] == maze.name and doc["periods"] == 60
    assert sum(r["time_s"] for r in doc["rooms"]) == pytest.approx(60.0)
    assert doc["cycles"][0]["pattern"] == [6, 7]
    unknown = _write(tmp_path, {**known_run(), "world": "no such world"})
    assert main(["anatomy", str(unknown)]) == 2
    assert "give --world" in capsys.readouterr().err


def test_results_dir_aggregates_the_runs(tmp_path, maze) -> None:
    full = {**known_run(), "world": maze.name}
    short = {k: v for k, v in full.items() if k not in ("trajectory", "selections")}
    short.update(doorways_passed=2, stall_selections=[[3, 8], [4, 8]])
    spec = {"world": str(MAZE)}
    folder = write_results(tmp_path / "res", "smoke", [], [
        {"run_id": "a", "status": "ok", "spec": spec, "result": full},
        {"run_id": "b", "status": "ok", "spec": spec, "result": short},
        {"run_id": "c", "status": "failed", "spec": spec, "result": None}], 9.0)
    doc = analyse_results(folder, SETTINGS, NAMES)
    one = analyse_run(full, maze, SETTINGS, NAMES)
    assert (doc["runs"], doc["failed"], doc["detailed"], doc["finished"]) == (2, 1, 1, 0)
    assert doc["note"] is not None  # run b kept no trajectory
    assert {r["room"]: r["time_s"] for r in doc["rooms"]} == \
        {r["room"]: r["time_s"] for r in one["rooms"]}
    ended = {r["room"]: r["ended_here"] for r in doc["rooms"]}
    x_end, y_end = full["trajectory"][-1][1:3]  # run a ends where its trajectory does,
    end_room = next(r.name for r in maze.rooms if point_in_polygon(x_end, y_end, r.polygon))
    expected = Counter([maze.room_order[2], end_room])  # run b after its 2 doorways
    assert {room: n for room, n in ended.items() if n} == dict(expected)
    assert [(c["pattern"], c["runs"], c["periods"]) for c in doc["cycles"]] == [([6, 7], 1, 20)]
    assert {a["id"]: a["periods"] for a in doc["stuck_antigens"]} == {1: 10, 2: 10}
    assert {(q["antibody"], q["antigen"]): q["periods"] for q in doc["stuck_pairs"]} == \
        {(6, 1): 10, (7, 2): 10}
    assert doc["stall_antibodies"] == [{"id": 8, "name": "ab8", "periods": 2}]
    assert sum(v["runs"] for v in doc["verdicts"]) == 2


def test_a_bag(tmp_path, capsys) -> None:
    from test_bag_report import write_run_bag

    bag = tmp_path / "run.mcap"
    write_run_bag(bag)
    assert main(["anatomy", str(bag), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["source"]["kind"] == "bag" and doc["finished"] and doc["periods"] == 5
    assert doc["verdict"].startswith("finished at t = 5.4 s")


def test_a_real_short_run_end_to_end(tmp_path, capsys) -> None:
    paratope = ROOT / "config" / "paratope" / "P5.csv"
    assert main(["run", "--world", str(MAZE), "--system", "S1", "--paratope", str(paratope),
                 "--seed", "10", "--timeout", "60", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    run = _write(tmp_path, summary)
    png = tmp_path / "anatomy.png"
    assert main(["anatomy", str(run), "--json", "--png", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert doc["periods"] == len(summary["selections"]) and doc["t"] == summary["t"]
    assert sum(r["time_s"] for r in doc["rooms"]) == pytest.approx(summary["t"])
    assert doc["verdict"].startswith("finished" if summary["finished"] else "did not finish")
    assert sum(r["count"] for r in doc["rewards"]) == len(summary["selections"])
    assert main(["anatomy", str(run)]) == 0
    text = capsys.readouterr().out
    assert text.splitlines()[0].endswith(doc["verdict"]) and "stuck windows" in text
