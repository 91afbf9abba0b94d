"""`idiotypic world generate`: same seed same bytes, worlds the loader proves, bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from idiotypic_robot.cli.main import main as cli_main
from idiotypic_robot.errors import InputError
from idiotypic_robot.params.files import read_yaml
from idiotypic_robot.sim import SimParams, load_world
from idiotypic_robot.sim import geometry as geo
from idiotypic_robot.sim.world.generator import check_options, generate_world, generator_config
from idiotypic_robot.sim.world.model import doorway_geometry
from idiotypic_robot.sim.world.planning import plan_route


def _options(**raw):
    return check_options(raw, lambda name: f"--{name}")


@pytest.fixture(scope="module")
def worlds(tmp_path_factory) -> list[tuple[Path, dict]]:
    """Three worlds: the defaults (two seeds) and a small one with other options."""
    folder = tmp_path_factory.mktemp("worlds")
    out = []
    for raw in ({"seed": 1}, {"seed": 4}, {"seed": 9, "rooms": 3, "size": 7.0,
                                           "obstacles": [1, 2], "door_width": 1.5}):
        path = folder / f"w{raw['seed']}.yaml"
        path.write_text(generate_world(_options(**raw)))
        out.append((path, raw))
    return out


def test_same_seed_and_options_give_the_same_bytes(tmp_path, capsys):
    args = ["world", "generate", "--seed", "3", "--rooms", "4", "--obstacles", "2-4"]
    assert cli_main([*args, "--out", str(tmp_path / "a.yaml")]) == 0
    assert cli_main([*args, "--out", str(tmp_path / "b.yaml")]) == 0
    a, b = (tmp_path / "a.yaml").read_bytes(), (tmp_path / "b.yaml").read_bytes()
    assert a == b
    assert a.decode() == generate_world(_options(seed=3, rooms=4, obstacles=[2, 4]))
    assert generate_world(_options(seed=4, rooms=4, obstacles=[2, 4])) != a.decode()
    assert "idiotypic world generate --seed 3 --rooms 4" in capsys.readouterr().err


def test_generated_worlds_load_and_pass_every_room_in_order(worlds):
    params = SimParams.from_yaml()
    cfg = generator_config()
    defaults = cfg["options"]
    for path, raw in worlds:
        world = load_world(path)  # format, start, goal and the solvability proof
        rooms = raw.get("rooms", defaults["rooms"]["default"])
        size = raw.get("size", defaults["size"]["default"])
        lo, hi = raw.get("obstacles", defaults["obstacles"]["default"])
        assert len(world.rooms) == rooms and world.room_order == tuple(
            cfg["room_names"][:rooms])
        for a, b in zip(world.room_order, world.room_order[1:], strict=False):
            pa, pb = set(world.room(a).polygon), set(world.room(b).polygon)
            assert len(pa & pb) == 2  # consecutive rooms share a wall (two corners)
        for room in world.rooms:
            xs = [p[0] for p in room.polygon]
            assert math.isclose(max(xs) - min(xs), size)
        # start: in room A, its footprint clear of every obstacle
        s = world.start
        assert geo.point_in_polygon(s.x, s.y, world.room("A").polygon)
        foot = geo.box_corners((s.x, s.y), params.robot_length, params.robot_width,
                               math.radians(s.yaw_deg))
        for box in world.boxes:
            corners = geo.box_corners(box.center, box.length, box.width,
                                      math.radians(box.yaw_deg))
            assert not geo.convex_overlap(foot, corners)
        for cyl in world.cylinders:
            assert not geo.circle_polygon_overlap(cyl.center, cyl.radius, foot)
        # obstacles per room within LO-HI, none near a doorway
        centres = [b.center for b in world.boxes] + [c.center for c in world.cylinders]
        for room in world.rooms:
            n = sum(geo.point_in_polygon(x, y, room.polygon) for x, y in centres)
            assert lo <= n <= hi, (path, room.name, n)
        for door in world.doorways:
            for cyl in world.cylinders:
                assert math.dist(cyl.center, door.at) >= cfg["door_clearance"] + cyl.radius
        # a route through every doorway in order: each leg ends in the next room
        route = plan_route(world, params)
        assert route is not None and len(route.legs) == rooms - 1
        for i, leg in enumerate(route.legs):
            x, y = route.points[leg]  # the cell where doorway i counts as passed
            assert geo.point_in_polygon(x, y, world.room(world.room_order[i + 1]).polygon)
        assert len(doorway_geometry(world)) == rooms - 1
        last = world.room(world.room_order[-1]).polygon
        assert all(geo.point_in_polygon(*p, last) for p in world.goal.line)


def test_generated_world_runs_headless(worlds, capsys):
    path = worlds[2][0]
    par = Path(__file__).parents[1] / "config" / "paratope" / "P1.csv"
    assert cli_main(["run", "--world", str(path), "--paratope", str(par), "--system", "S3",
                     "--seed", "10", "--timeout", "20", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["t"] == 20.0 and summary["periods"] > 0


def test_the_file_is_the_maze_format_with_every_value_from_the_config(worlds):
    cfg = generator_config()
    doc = read_yaml(worlds[0][0])
    assert doc["name"] == cfg["name_format"].format(seed=1)
    assert doc["finish_area"] == cfg["finish_area"]
    assert doc["marker_defaults"] == cfg["marker"]
    assert doc["doorway_width"] == cfg["options"]["door_width"]["default"]
    size = cfg["options"]["size"]["default"]  # the line crosses the last room wall to wall
    assert math.dist(*doc["goal"]["line"]) == pytest.approx(size - 2 * cfg["goal"]["inset"])
    assert {w["thickness"] for w in doc["walls"]} == {cfg["outer_wall_thickness"],
                                                      cfg["partition_thickness"]}


BAD = [
    (["--seed", "-1"], "--seed -1: must be in 0..2147483647"),
    (["--seed", "2147483648"], "--seed 2147483648: must be in"),
    (["--seed", "x"], "argument --seed: invalid int value: 'x'"),
    (["--seed", "1", "--rooms", "1"], "--rooms 1: must be in 2..16"),
    (["--seed", "1", "--rooms", "17"], "--rooms 17: must be in 2..16"),
    (["--seed", "1", "--size", "4"], "--size 4.0: must be in [5, 20] m"),
    (["--seed", "1", "--obstacles", "5-3"], "--obstacles '5-3': LO 5 is above HI 3"),
    (["--seed", "1", "--obstacles", "3"], "--obstacles '3': expected LO-HI"),
    (["--seed", "1", "--obstacles", "a-b"], "--obstacles 'a-b': expected LO-HI"),
    (["--seed", "1", "--obstacles", "0-13"], "--obstacles '0-13': counts must be in 0..12"),
    (["--seed", "1", "--door-width", "0.5"], "--door-width 0.5: must be in [0.8, 4] m"),
    (["--seed", "1", "--size", "5", "--door-width", "3.6"],
     "--door-width 3.6: too wide for a 5 m wall (at most size - 2 x door_corner_margin = 3.4"),
    (["--seed", "1", "--out", "{tmp}/no/such/dir/w.yaml"], "folder {tmp}/no/such/dir does not"),
    (["--seed", "1", "--out", "{tmp}"], "--out {tmp}: is a folder"),
    (["--seed", "1", "--out", "/proc/idiotypic-w.yaml"], "/proc/idiotypic-w.yaml: cannot "
                                                         "write"),
    (["--seed", "1"], "the following arguments are required: --out"),
]


@pytest.mark.parametrize(("args", "message"), BAD)
def test_bad_input_is_one_line_and_exit_2(args, message, tmp_path, capsys):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if "--out" not in args and "required" not in message:
        args += ["--out", str(tmp_path / "w.yaml")]
    assert cli_main(["world", "generate", *args]) == 2
    err = capsys.readouterr().err
    assert message.replace("{tmp}", str(tmp_path)) in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "w.yaml").exists()


def test_obstacles_that_cannot_fit_are_refused_naming_the_option():
    with pytest.raises(InputError, match=r"--obstacles 12-12: 12 obstacles find no place"):
        generate_world(_options(seed=1, rooms=2, size=5.0, obstacles=[12, 12]))


def test_a_layout_the_proof_rejects_is_redrawn(tmp_path, monkeypatch):
    """These options' first layout has no route through doorway 1: the generator redraws it
    and writes the second, which the loader proves; a proof that never passes is an error."""
    from idiotypic_robot.sim.world import solvability

    legs: list[int | None] = []
    proof = solvability.unsolved_leg_cached

    def counted(*args):
        legs.append(proof(*args))
        return legs[-1]

    monkeypatch.setattr(solvability, "unsolved_leg_cached", counted)
    # The aria-p3dx robot (0.511 x 0.425 m): Stage's smaller pioneer2dx passes this layout.
    aria = SimParams.profile("aria-p3dx")
    opts = _options(seed=1, rooms=3, size=6.0, obstacles=[5, 6], door_width=0.8)
    text = generate_world(opts, aria)
    assert legs == [1, None]
    (tmp_path / "w.yaml").write_text(text)
    assert len(load_world(tmp_path / "w.yaml", aria).doorways) == 2
    monkeypatch.setattr(solvability, "unsolved_leg_cached", lambda *a: 0)
    cfg = {**generator_config(), "proof_attempts": 3}
    with pytest.raises(InputError, match=r"--obstacles 5-6: no layout of seed 1 passed the "
                                         r"solvability proof in 3 attempts"):
        generate_world(opts, cfg=cfg)
