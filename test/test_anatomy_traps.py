"""`idiotypic anatomy`'s traps on short runs built to have them, and to just miss them: wedged
windows (every tick's move refused), loops (two or three antibodies cycling at a positive mean
reward without route progress), wandering rooms; their rows; the refused column of the
trajectory (headless runs write it, 5-column trajectories still load)."""

from __future__ import annotations

import dataclasses
import json
import re
from typing import Any

import numpy as np
import pytest
from anatomy_helpers import MAZE, NAMES, ROOT, SETTINGS
from results_helpers import write_results

from idiotypic_robot.cli import anatomy_text
from idiotypic_robot.cli.anatomy import draw
from idiotypic_robot.cli.main import main
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.anatomy import AnatomySettings, analyse_run
from idiotypic_robot.experiments.anatomy_results import analyse_results
from idiotypic_robot.headless.metrics import check_trajectory, refused_flags
from idiotypic_robot.sim.world.files import load_world
from idiotypic_robot.sim.world.model import Pose, Room, Wall, route_left

TICKS = 10  # control ticks per period (1 s periods at 10 Hz)
DRIVE = [1, 2, 4, 5, 6, 7, 8, 9, 10, 11]  # winners while driving: no 3 of them repeat

Period = tuple[int, int, float | None, float, int]  # winner, dominant, reward, x at end, refused


@pytest.fixture(scope="module")
def maze():
    return load_world(MAZE)


@pytest.fixture(scope="module")
def corridor(maze):
    """Rooms A-D, 10 x 10 m each along x (A = [0, 10] x [0, 10], ...), walled, doorways at
    x = 10, 20, 30 (y = 5), the goal line at x = 39: route_left falls as x grows. Start
    (1, 5)."""
    names = "ABCD"
    rooms = tuple(Room(n, ((10 * i, 0), (10 * i + 10, 0), (10 * i + 10, 10), (10 * i, 10)))
                  for i, n in enumerate(names))
    doors = tuple(dataclasses.replace(maze.doorways[i], from_room=names[i],
                                      to_room=names[i + 1], at=(10.0 * (i + 1), 5.0))
                  for i in range(3))
    goal = dataclasses.replace(maze.goal, line=((39.0, 0.0), (39.0, 10.0)))
    thick = maze.walls[0].thickness
    walls = (Wall((0.0, 0.0), (40.0, 0.0), thick), Wall((40.0, 0.0), (40.0, 10.0), thick),
             Wall((40.0, 10.0), (0.0, 10.0), thick), Wall((0.0, 10.0), (0.0, 0.0), thick),
             *(Wall((10.0 * i, 0.0), (10.0 * i, 10.0), thick) for i in (1, 2, 3)))
    world = dataclasses.replace(maze, rooms=rooms, doorways=doors, goal=goal, walls=walls,
                                boxes=(), cylinders=(), start=Pose(1.0, 5.0, 0.0))
    assert world.room_order == tuple(names)
    return world


def build(periods: list[Period], columns: int = 6, world: str = "corridor") -> dict[str, Any]:
    """A summary: period p (t = p s) moves the robot along y = 5 to its x in 10 ticks, its
    first `refused` ticks flagged refused; `columns` 5 drops the refused column."""
    traj, sels, x = [], [], 1.0
    for p, (winner, dominant, reward, x_end, refused) in enumerate(periods):
        sels.append({"period": p, "t": float(p), "dominant": dominant, "presenting": [dominant],
                     "stage1_winner": winner, "winner": winner, "reward": reward})
        for k in range(1, TICKS + 1):
            row = [round(p + k / TICKS, 4), round(x + (x_end - x) * k / TICKS, 4), 5.0, 0.0,
                   winner, int(k <= refused)]
            traj.append(row[:columns])
        x = x_end
    return {"world": world, "finished": False, "t": float(len(periods)), "doorways_passed": 0,
            "system": "S1", "seed": 1, "trajectory": traj, "selections": sels}


def drive(n: int, x0: float, step: float, first: int = 0) -> list[Period]:
    return [(DRIVE[(first + i) % len(DRIVE)], 3, 0.05, round(x0 + step * (i + 1), 4), 0)
            for i in range(n)]


def wedged_run(n: int, refused: list[int] | None = None) -> list[Period]:
    """5 periods driving to x = 2.5, `n` pressed there (antibodies 0, 13, 2 in turn, antigen
    5, reward -0.1) with `refused[i]` (default all) of their ticks refused, 5 driving on."""
    refused = refused or [TICKS] * n
    pressed = [([0, 13, 2][i % 3], 5, -0.1, 2.5, refused[i]) for i in range(n)]
    return [*drive(5, 1.0, 0.3), *pressed, *drive(5, 2.5, 0.3, first=5)]


def loop_run(n: int = 25, winners: tuple[int, ...] = (0, 13),
             rewards: tuple[float, ...] = (0.1, 0.1), there: float = 0.2, back: float = 0.2
             ) -> list[Period]:
    """5 periods driving to x = 2.5, `n` cycling through `winners` (antigen 3) with their
    `rewards`, the first of each cycle moving `there` m forward, the last `back` m back (no
    progress when they are equal), 5 driving on."""
    out, x = drive(5, 1.0, 0.3), 2.5
    for i in range(n):
        j = i % len(winners)
        x += (there if j == 0 else 0.0) - (back if j == len(winners) - 1 else 0.0)
        out.append((winners[j], 3, rewards[j], round(x, 4), 0))
    return [*out, *drive(5, round(x, 4), 0.3, first=5)]


def traps_of(periods: list[Period], world, settings: AnatomySettings = SETTINGS,
             columns: int = 6) -> dict[str, Any]:
    return analyse_run(build(periods, columns), world, settings, NAMES)["traps"]


# ---- wedged ------------------------------------------------------------------------------

def test_twelve_refused_periods_are_one_wedged_window_with_its_rows(corridor) -> None:
    traps = traps_of(wedged_run(12), corridor)
    assert traps["refused_recorded"] and traps["note"] is None
    [w] = traps["wedged"]
    assert (w["kind"], w["start_period"], w["end_period"], w["periods"]) == ("wedged", 5, 16, 12)
    assert (w["t_start"], w["t_end"], w["room"], w["x"], w["y"]) == (5.0, 17.0, "A", 2.5, 5.0)
    assert (w["ticks"], w["refused_ticks"]) == (120, 120)
    assert {a["id"]: a["periods"] for a in w["antibodies"]} == {0: 4, 13: 4, 2: 4}
    assert [r["period"] for r in w["rows"]] == list(range(5, 17))
    for r in w["rows"]:  # period by period: the evidence
        assert r["refused"] == [1] * TICKS and (r["refused_ticks"], r["ticks"]) == (10, 10)
        assert (r["x"], r["y"], r["yaw_deg"], r["dominant"], r["reward"]) == \
            (2.5, 5.0, 0.0, 5, -0.1)
        assert r["winner"] == [0, 13, 2][(r["period"] - 5) % 3]
        assert r["winner_name"] == f"ab{r['winner']}" and r["dominant_name"] == "ag5"
        assert r["route_left_m"] == pytest.approx(route_left(corridor, 2.5, 5.0, 0), abs=1e-3)
    assert w["explanation"].startswith("12 periods from t = 5.0 s at (2.50, 5.00) m in room A: "
                                       "all 120 ticks' moves refused whatever antibody")
    assert w["mean_reward"] == pytest.approx(-0.1)
    assert traps["loops"] == []  # cycling 0/13/2 there at a negative reward is no loop


def test_nine_refused_periods_or_one_free_tick_are_not_wedged(corridor) -> None:
    assert traps_of(wedged_run(9), corridor)["wedged"] == []
    split = [TICKS] * 12
    split[6] = TICKS - 1  # one tick of period 11 moved: 6 + 5 periods, neither 10
    assert traps_of(wedged_run(12, split), corridor)["wedged"] == []
    assert len(traps_of(wedged_run(9), corridor,
                        dataclasses.replace(SETTINGS, wedged_periods=9))["wedged"]) == 1


def test_no_trap_spans_a_gap_in_the_period_numbers(corridor) -> None:
    """A summary rebuilt from a damaged recording may lack a period: spans stop at the gap."""
    def spans(summary: dict[str, Any], key: str) -> list[tuple[int, int]]:
        found = analyse_run(summary, corridor, SETTINGS, NAMES)["traps"][key]
        return [(f["start_period"], f["end_period"]) for f in found]

    wedge, loop = build(wedged_run(12)), build(loop_run(n=30))
    assert (spans(wedge, "wedged"), spans(loop, "loops")) == ([(5, 16)], [(5, 34)])
    for summary in (wedge, loop):
        del summary["selections"][11]  # period 11: its ticks count as period 10's
    # 6 + 5 wedged periods; the loop's 6 periods before the gap are too few, 23 after are not
    assert (spans(wedge, "wedged"), spans(loop, "loops")) == ([], [(12, 34)])


def test_without_the_refused_column_wedged_is_not_available(corridor) -> None:
    doc = analyse_run(build(wedged_run(12), columns=5), corridor, SETTINGS, NAMES)
    traps = doc["traps"]
    assert traps["wedged"] is None and not traps["refused_recorded"]
    assert "no refused column" in traps["note"]
    text = anatomy_text.run_table(doc, SETTINGS)
    assert "wedged windows (>= 10 periods in a row, every tick's move refused): not available" \
        in text and "refused ticks not recorded" in text
    # the rest still works, and a loop's rows say the flags are unknown
    [loop] = traps_of(loop_run(), corridor, columns=5)["loops"]
    assert all(r["refused"] is None and r["refused_ticks"] is None for r in loop["rows"])
    assert loop["refused_ticks"] is None and "refused ticks not recorded" in loop["explanation"]


# ---- loops --------------------------------------------------------------------------------

def test_twenty_five_periods_of_0_13_at_a_positive_reward_going_nowhere_are_a_loop(
        corridor) -> None:
    traps = traps_of(loop_run(), corridor)
    [loop] = traps["loops"]
    assert (loop["kind"], loop["start_period"], loop["end_period"], loop["periods"]) == \
        ("loop", 5, 29, 25)
    assert {a["id"]: a["periods"] for a in loop["antibodies"]} == {0: 13, 13: 12}
    assert loop["changes"] == 24 and loop["mean_reward"] == pytest.approx(0.1)
    assert loop["refused_ticks"] == 0 and traps["wedged"] == []
    rows = loop["rows"]
    assert [r["winner"] for r in rows] == [0, 13] * 12 + [0]
    assert all(r["reward"] == 0.1 and r["refused"] == [0] * TICKS for r in rows)
    assert [r["x"] for r in rows] == [2.5, 2.7] * 12 + [2.5]
    start, end = route_left(corridor, 2.5, 5.0, 0), route_left(corridor, 2.7, 5.0, 0)
    assert (loop["route_left_start_m"], loop["route_left_end_m"]) == \
        (pytest.approx(start, abs=1e-3), pytest.approx(end, abs=1e-3))
    assert loop["progress_m"] == pytest.approx(0.2, abs=1e-3)
    assert "cycling between 0/13 (ab0/ab13) (24 changes), mean reward +0.1000" in \
        loop["explanation"]
    # less tolerance: 0.2 m is progress, so the loop stops one period short (back at 2.5)
    strict = dataclasses.replace(SETTINGS, loop_progress_tolerance=0.1)
    assert [(f["start_period"], f["end_period"]) for f in
            traps_of(loop_run(), corridor, strict)["loops"]] == [(5, 28)]


@pytest.mark.parametrize(("case", "periods"), [
    ("negative mean reward", loop_run(rewards=(-0.1, -0.1))),
    ("mean reward below 0", loop_run(rewards=(0.1, -0.2))),
    ("progress", loop_run(there=0.5, back=0.3)),
    ("19 periods", loop_run(n=19)),
    ("four antibodies", loop_run(n=28, winners=(0, 13, 2, 3), rewards=(0.1,) * 4)),
    ("one antibody", loop_run(winners=(0, 0), rewards=(0.1, 0.1))),
    ("no return", [*drive(5, 1.0, 0.3), *[(0, 3, 0.1, 2.5, 0)] * 12,
                   *[(13, 3, 0.1, 2.5, 0)] * 13, *drive(5, 2.5, 0.3, first=5)]),
])
def test_what_just_misses_a_loop(corridor, case, periods) -> None:
    assert traps_of(periods, corridor)["loops"] == [], case


def test_three_antibodies_cycling_are_a_loop_and_the_settings_bound_them(corridor) -> None:
    run = loop_run(n=24, winners=(0, 13, 6), rewards=(0.1, 0.1, 0.1))
    [loop] = traps_of(run, corridor)["loops"]
    assert (loop["start_period"], loop["periods"]) == (5, 24)
    assert {a["id"] for a in loop["antibodies"]} == {0, 13, 6}
    two = dataclasses.replace(SETTINGS, loop_max_antibodies=2)
    assert traps_of(run, corridor, two)["loops"] == []
    assert traps_of(loop_run(), corridor, dataclasses.replace(SETTINGS, loop_periods=26))[
        "loops"] == []
    assert traps_of(loop_run(), corridor, dataclasses.replace(SETTINGS, loop_min_turns=13))[
        "loops"] == []  # antibody 13 wins 12 stretches
    one = loop_run(winners=(0, 0), rewards=(0.1, 0.1))  # one stretch of one antibody
    once = dataclasses.replace(SETTINGS, loop_min_turns=1)
    assert traps_of(one, corridor, once)["loops"] == []  # still fewer than 2 antibodies
    [single] = traps_of(one, corridor, dataclasses.replace(once, loop_min_antibodies=1))["loops"]
    assert single["antibodies"][0]["id"] == 0 and single["periods"] >= 25


# ---- wandering ----------------------------------------------------------------------------

def rooms_run(b_periods: int) -> list[Period]:
    """A for about 10 s, then B for `b_periods` (0/13 about x = 15, reward +0.1), C and D
    for about 10 s each."""
    out = drive(9, 1.0, 0.95)  # x = 9.55 at the end of period 8: B from t = 9.1 s
    out += [((0, 13)[i % 2], 3, 0.1, 15.2 if i % 2 == 0 else 15.0, 0) for i in range(b_periods)]
    out += [(DRIVE[i], 3, 0.05, 20.5 + i, 0) for i in range(10)]  # C from the first
    out += [(DRIVE[i], 3, 0.05, 30.55 + 0.8 * i, 0) for i in range(10)]  # D from the first
    return out


def test_a_room_far_longer_than_the_median_room_is_wandering(corridor) -> None:
    doc = analyse_run(build(rooms_run(60)), corridor, SETTINGS, NAMES)
    times = {r["room"]: r["time_s"] for r in doc["rooms"]}
    median = float(np.median(list(times.values())))
    assert times["B"] > 2 * median > max(times["A"], times["C"], times["D"])
    traps = doc["traps"]
    assert traps["median_room_time_s"] == pytest.approx(median) and traps["rooms_entered"] == 4
    [w] = traps["wandering"]
    assert (w["kind"], w["room"], w["time_s"], w["visits"]) == ("wandering", "B", times["B"], 1)
    assert w["ratio"] == pytest.approx(times["B"] / median, abs=1e-3)
    assert w["excess_s"] == pytest.approx(times["B"] - median, abs=1e-3)
    assert [r["period"] for r in w["rows"]] == list(range(10, 70))  # the periods begun in B
    assert all(r["room"] == "B" for r in w["rows"])
    [loop] = traps["loops"]  # 0/13 in B at +0.1 going nowhere is also a loop
    assert w["loop_periods"] == loop["periods"] and w["wedged_periods"] == 0
    assert w["explanation"].startswith(f"room B: {times['B']:.1f} s in 1 visit(s), ")


def test_a_room_within_the_factor_is_not_wandering(corridor) -> None:
    assert traps_of(rooms_run(15), corridor)["wandering"] == []
    assert traps_of(rooms_run(60), corridor,
                    dataclasses.replace(SETTINGS, wander_factor=7.0))["wandering"] == []


# ---- output: text, JSON, picture, results dir, settings -----------------------------------

def test_cli_text_json_and_picture_name_the_traps(tmp_path, capsys, maze) -> None:
    path = tmp_path / "run.json"
    path.write_text(json.dumps(build(wedged_run(12), world=maze.name)))
    png = tmp_path / "anatomy.png"
    assert main(["anatomy", str(path), "--json", "--png", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    [w] = doc["traps"]["wedged"]
    assert w["periods"] == 12 and w["rows"][0]["refused"] == [1] * TICKS
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["anatomy", str(path)]) == 0
    text = capsys.readouterr().out
    assert "wedged windows (>= 10 periods in a row, every tick's move refused): 1" in text
    assert "  1. 12 periods from t = 5.0 s at (2.50, 5.00) m in room A" in text
    assert "(the first 10 of 12 rows; --json has all)" in text
    assert any(line.split()[:2] == ["5", "5.0"] and "10/10" in line for line in text.splitlines())
    assert main(["anatomy", str(path), "--json", "--wedged-periods", "13"]) == 0
    assert json.loads(capsys.readouterr().out)["traps"]["wedged"] == []


def test_the_picture_marks_every_kind(tmp_path, monkeypatch, corridor) -> None:
    from idiotypic_robot import pictures

    summary = build([*wedged_run(12), *rooms_run(60)[9:]])
    doc = analyse_run(summary, corridor, SETTINGS, NAMES)
    traps = doc["traps"]
    assert (len(traps["wedged"]), len(traps["loops"]), len(traps["wandering"])) == (1, 1, 1)
    figures = []
    monkeypatch.setattr(pictures, "save", lambda fig, out, dpi=pictures.DPI: figures.append(fig))
    draw(corridor, doc, tmp_path / "a.png", "summary", summary)
    draw(corridor, {**doc, "traps": {**traps, "wedged": [], "loops": [], "wandering": []}},
         tmp_path / "b.png", "summary", summary)
    marked, plain = ({t for ax in f.axes for t in ax.get_legend_handles_labels()[1]}
                     for f in figures)
    assert {"wedged (1; size: periods)", "loop (1; size: periods)", "wandering room"} <= marked
    assert not any(t.startswith(("wedged", "loop", "wandering")) for t in plain)
    shaded = [p for p in figures[0].axes[0].patches if p.get_facecolor()[:3] ==
              pytest.approx((1.0, 0.843, 0.0), abs=1e-3)]  # gold: room B
    assert len(shaded) == 1 and shaded[0].get_xy()[:, 0].min() == pytest.approx(10.0)
    pictures.pyplot().close("all")


def test_a_results_dir_counts_the_traps_per_kind(tmp_path, maze) -> None:
    spec = {"world": str(MAZE)}
    folder = write_results(tmp_path / "res", "smoke", [], [
        {"run_id": "a", "status": "ok", "spec": spec,
         "result": build(wedged_run(12), world=maze.name)},
        {"run_id": "b", "status": "ok", "spec": spec,
         "result": build(loop_run(), columns=5, world=maze.name)}], 9.0)
    doc = analyse_results(folder, SETTINGS, NAMES)
    kinds = {k["kind"]: k for k in doc["traps"]["kinds"]}
    assert (kinds["wedged"]["runs"], kinds["wedged"]["periods"]) == (1, 12)
    assert (kinds["loop"]["runs"], kinds["loop"]["periods"]) == (1, 25)
    assert doc["traps"]["refused_not_recorded"] == 1
    assert [(f["run_id"], f["kind"]) for f in doc["traps"]["findings"]] == \
        [("b", "loop"), ("a", "wedged")]
    text = anatomy_text.results_table(doc, SETTINGS)
    assert "wedged: not available for 1 of 2 runs" in text and "  b loop: 25 periods" in text
    draw(maze, doc, tmp_path / "res.png", "results", None)


def test_loop_antibody_bounds_are_checked() -> None:
    with pytest.raises(InputError, match="loop_min_antibodies 3 is more than"):
        AnatomySettings.load(loop_min_antibodies=3, loop_max_antibodies=2)
    with pytest.raises(InputError, match="wander_factor"):
        AnatomySettings.load(wander_factor=1.0)


# ---- the trajectory's refused column ------------------------------------------------------

def test_five_and_six_column_trajectories_load_and_bad_ones_do_not() -> None:
    five, six = [[0.1, 1.0, 2.0, 0.0, 3]], [[0.1, 1.0, 2.0, 0.0, 3, 1]]
    assert check_trajectory(five, "x") == five and refused_flags(five) is None
    assert check_trajectory(six, "x") == six and refused_flags(six) == [1]
    assert refused_flags([]) is None
    for bad, fragment in [([[0.1, 1.0, 2.0, 0.0, 3, 2]], "refused flag must be 0 or 1"),
                          ([six[0], five[0]], "one width throughout"),
                          ([[0.1, 1.0, 2.0, 0.0, 3, 1, 0]], "trajectory[0]"),
                          ([[0.1, 1.0, float("nan"), 0.0, 3]], "trajectory[0]")]:
        with pytest.raises(InputError, match=re.escape(fragment)):
            check_trajectory(bad, "x")


def test_a_headless_run_records_each_ticks_refused_flag() -> None:
    from idiotypic_robot.headless.runner import HeadlessRun, RunConfig

    run = HeadlessRun(RunConfig(world=str(MAZE), system="S1", seed=10, timeout=40.0,
                                paratope=str(ROOT / "config" / "paratope" / "P5.csv")))
    flags = []
    while not run.sim.finished and run.sim.time < run.timeout - 1e-9:
        run.tick()
        flags.append(int(run.sim.refused))
    assert len(run.trajectory[0]) == 6
    assert [row[5] for row in run.trajectory] == flags and set(flags) <= {0, 1}
