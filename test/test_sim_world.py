"""World files: validation of each kind of bad input, the mirror image, solvability."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from idiotypic_robot.errors import InputError
from idiotypic_robot.params.files import read_yaml
from idiotypic_robot.paths import world_path
from idiotypic_robot.sim import SimParams, load_world, mirror_world
from idiotypic_robot.sim.sensors import blobfinder
from idiotypic_robot.sim.world.files import parse_world
from idiotypic_robot.sim.world.model import (
    blocking_polygon,
    build_ray_geometry,
    clearance,
    doorway_geometry,
    goal_face,
    wall_pieces,
)
from idiotypic_robot.sim.world.planning import plan_route

PARAMS = SimParams.from_yaml()
ARIA = SimParams.profile("aria-p3dx")


def small_world_doc() -> dict:
    """Two 5 x 4 m rooms, A (x 0-5) and B (x 5-10), a 1 m doorway at (5, 2), goal board at x=8."""
    return {
        "name": "small",
        "finish_area": 1000,
        "doorway_width": 1.0,
        "blocking_thickness": 0.05,
        "marker_defaults": {"size": 0.25, "height": 0.8, "color": "cyan"},
        "start": {"x": 2.5, "y": 2.0, "yaw_deg": 0.0},
        "walls": [
            {"from": [0, 0], "to": [10, 0], "thickness": 0.2},
            {"from": [10, 0], "to": [10, 4], "thickness": 0.2},
            {"from": [10, 4], "to": [0, 4], "thickness": 0.2},
            {"from": [0, 4], "to": [0, 0], "thickness": 0.2},
            {"from": [5, 0], "to": [5, 4], "thickness": 0.15},
        ],
        "obstacles": [],
        "rooms": [
            {"name": "A", "polygon": [[0, 0], [5, 0], [5, 4], [0, 4]]},
            {"name": "B", "polygon": [[5, 0], [10, 0], [10, 4], [5, 4]]},
        ],
        "doorways": [{"from": "A", "to": "B", "at": [5, 2], "marker": {}}],
        "goal": {"line": [[8, 1.5], [8, 2.5]], "thickness": 0.05,
                 "marker": {"size": 0.5, "height": 0.45}},
    }


def small_world(**changes):
    doc = small_world_doc()
    doc.update(changes)
    return parse_world(doc, "small.yaml", PARAMS)


def test_small_world_loads_and_places_marker_above_gap():
    w = small_world()
    d = w.doorways[0]
    assert d.marker.position == pytest.approx((5 - 0.075 - 0.01, 2.0))
    assert d.marker.facing_deg == pytest.approx(180.0)  # faces room A
    assert d.marker.color_value == 0x00FFFF
    # the partition is cut in two around the 1 m gap
    pieces = [p for p in wall_pieces(w) if p.start[0] == 5 and p.end[0] == 5]
    assert sorted((p.start[1], p.end[1]) for p in pieces) == [(0, 1.5), (2.5, 4)]
    assert doorway_geometry(w)[0].gap == ((5.0, 1.5), (5.0, 2.5))
    assert w.goal.marker.facing_deg == pytest.approx(180.0)  # towards the doorway


def bad(mutate, *fragments):
    doc = small_world_doc()
    mutate(doc)
    with pytest.raises(InputError) as info:
        parse_world(doc, "bad.yaml", PARAMS)
    msg = str(info.value)
    assert msg.startswith("bad.yaml: "), msg
    assert "\n" not in msg
    for frag in fragments:
        assert frag in msg, msg
    return msg


def test_missing_key():
    bad(lambda d: d.pop("finish_area"), "'finish_area'", "missing")
    bad(lambda d: d["walls"][2].pop("thickness"), "'walls[2].thickness'", "missing")


def test_unknown_key():
    bad(lambda d: d.update(colour="red"), "'colour'", "unknown key")
    bad(lambda d: d["start"].update(theta=1), "'start.theta'", "unknown key")


def test_not_a_number():
    bad(lambda d: d["start"].update(x="two"), "'start.x'", "'two'")
    bad(lambda d: d["walls"][0].update(thickness=True), "'walls[0].thickness'", "True")
    bad(lambda d: d["obstacles"].append({"type": "cylinder", "center": [2, "a"], "radius": 1}),
        "'obstacles[0].center[1]'", "'a'")
    bad(lambda d: d.update(doorway_width=-1), "'doorway_width'", "-1")


def test_start_inside_obstacle_or_wall():
    bad(lambda d: d["obstacles"].append({"type": "box", "center": [2.6, 2.1], "size": [0.4, 0.4],
                                         "yaw_deg": 10}), "'start'", "overlaps")
    bad(lambda d: d["obstacles"].append({"type": "cylinder", "center": [2.8, 2.0],
                                         "radius": 0.2}), "'start'", "cylinder")
    bad(lambda d: d["start"].update(x=0.2), "'start'", "overlaps")
    bad(lambda d: d["start"].update(x=7.0), "'start'", "not inside room 'A'")


def test_doorway_without_marker_or_misplaced():
    bad(lambda d: d["doorways"][0].pop("marker"), "'doorways[0].marker'", "missing")
    bad(lambda d: d["doorways"][0].update(at=[4.0, 2.0]), "'doorways[0].at'", "not on any wall")
    bad(lambda d: d["doorways"][0].update(to="C"), "'doorways[0].to'", "'C'")
    bad(lambda d: d["doorways"][0].update(width=4.5), "'doorways[0].width'", "4.5")
    bad(lambda d: d["doorways"][0]["marker"].update(facing_deg=0.0),
        "'doorways[0].marker.facing_deg'", "faces away")


def test_unknown_colour():
    bad(lambda d: d["doorways"][0]["marker"].update(color="cyna"),
        "'doorways[0].marker.color'", "'cyna'", "cyan")
    bad(lambda d: d["marker_defaults"].update(color="teal"), "'marker_defaults.color'", "'teal'")


def test_goal_that_cannot_be_seen():
    # Marker turned to face the east wall, 0.2 m from it: no robot pose can see it.
    def away(d):
        d["goal"]["line"] = [[9.7, 1.5], [9.7, 2.5]]
        d["goal"]["marker"].update(position=[9.735, 2.0], facing_deg=0.0)
    bad(away, "'goal.marker'", "1000")
    # Stage's blob finder: no blob has more than 79 x 59 = 4661 px.
    bad(lambda d: d.update(finish_area=4700), "'goal.marker'", "never exceed")
    bad(lambda d: d["goal"].update(line=[[3, 1], [3, 2]]), "'goal.line[0]'", "room 'B'")


def test_goal_marker_too_small_for_the_pinhole_camera():
    """The aria-p3dx profile's pinhole camera sees the goal marker square, not the line: one
    too small never reaches 1000 px from a pose the robot can take."""
    doc = small_world_doc()
    doc["goal"]["marker"].update(size=0.1)
    with pytest.raises(InputError, match=r"'goal.marker'.*never exceed"):
        parse_world(doc, "bad.yaml", ARIA)


def test_file_errors(tmp_path):
    with pytest.raises(InputError, match=r"nope\.yaml"):
        load_world(tmp_path / "nope.yaml")
    f = tmp_path / "broken.yaml"
    f.write_text("name: [unclosed\n")
    with pytest.raises(InputError, match=r"broken\.yaml: not valid YAML"):
        load_world(f)
    f.write_text(yaml.safe_dump(small_world_doc()))
    assert load_world(f).name == "small"


def test_maze_and_mirror_load():
    maze = load_world(world_path("maze.yaml"), PARAMS)
    assert [r.name for r in maze.rooms] == list("ABCDEF")
    assert maze.room_order == tuple("ABCDEF")
    assert len(maze.doorways) == 5
    xmin, ymin, xmax, ymax = maze.bounds  # a 27 x 18 m layout at the file's scale
    scale = read_yaml(world_path("maze.yaml"))["scale"]
    assert xmax - xmin == pytest.approx(27 * scale + 0.2) and ymax - ymin == pytest.approx(
        18 * scale + 0.2)
    for d in maze.doorways:  # "wide enough for the robot ... very refined movements"
        assert d.width > PARAMS.robot_width  # passable, but only just
        assert d.width < 2.0 * PARAMS.robot_radius + 0.6


def test_mirror_file_is_the_mirror_image():
    maze = load_world(world_path("maze.yaml"), PARAMS)
    mirror = load_world(world_path("mirror.yaml"), PARAMS)
    assert mirror == mirror_world(maze)
    assert mirror != maze
    # reflection in x = 9: the start and every doorway move across, y stays
    xmin, _, xmax, _ = maze.bounds
    assert mirror.start.x == pytest.approx(xmin + xmax - maze.start.x)
    assert mirror.start.y == maze.start.y
    assert math.cos(math.radians(mirror.start.yaw_deg)) == pytest.approx(
        -math.cos(math.radians(maze.start.yaw_deg)))
    for a, b in zip(maze.doorways, mirror.doorways, strict=True):
        assert b.at == pytest.approx((xmin + xmax - a.at[0], a.at[1]))
    # mirroring twice gives the maze back
    twice = mirror_world(mirror, name="maze")
    assert (twice.start.x, twice.start.y) == pytest.approx((maze.start.x, maze.start.y))
    assert twice.start.yaw_deg == pytest.approx(maze.start.yaw_deg, abs=1e-9)
    for got, want in zip(twice.walls, maze.walls, strict=True):
        assert np.allclose([got.start, got.end], [want.start, want.end])
    for got, want in zip(twice.doorways, maze.doorways, strict=True):
        assert np.allclose(got.marker.position, want.marker.position)
        assert got.marker.facing_deg == pytest.approx(want.marker.facing_deg, abs=1e-9)


def _check_route(world):
    route = plan_route(world, PARAMS)
    assert route is not None, f"{world.name} is not solvable"
    pts = np.array(route.points)
    steps = np.hypot(*np.diff(pts, axis=0).T)
    assert steps.max() <= PARAMS.plan_resolution * math.sqrt(2) + 1e-9
    legs = [0, *route.legs, len(pts)]
    # Independent check: every route point keeps the robot disc clear of everything solid,
    # with the doorways passed so far closed.
    for closed in range(len(world.doorways) + 1):
        seg = pts[legs[closed]:legs[closed + 1]]
        assert (clearance(world, seg[:, 0], seg[:, 1], closed) > PARAMS.robot_radius).all()
    # The doorways are passed in order: each leg ends in the doorway's target room.
    from idiotypic_robot.sim.geometry import point_in_polygon
    for i, door in enumerate(world.doorways):
        x, y = pts[route.legs[i]]
        assert point_in_polygon(x, y, world.room(door.to_room).polygon)
    # The finish pose sees the goal marker larger than finish_area.
    x, y = pts[-1]
    yaw = route.finish_yaw
    rays = build_ray_geometry(world, len(world.doorways))
    cam = (x + PARAMS.camera_x * math.cos(yaw), y + PARAMS.camera_x * math.sin(yaw), yaw)
    faces = blobfinder.face_segments([goal_face(world)])
    hit, dist = blobfinder.column_hits(cam, PARAMS, rays, faces)
    blobs = blobfinder.blobs_from_columns(hit, dist, [world.goal.marker.color_value], PARAMS)
    assert max(b.area for b, _ in blobs) > world.finish_area


def test_maze_and_mirror_are_solvable():
    maze = load_world(world_path("maze.yaml"), PARAMS)
    _check_route(maze)
    _check_route(load_world(world_path("mirror.yaml"), PARAMS))


def test_blocked_doorway_is_not_solvable():
    doc = copy.deepcopy(small_world_doc())
    doc["obstacles"].append({"type": "cylinder", "center": [5.6, 2.0], "radius": 0.3})
    world = parse_world(doc, "blocked.yaml", PARAMS)
    assert plan_route(world, PARAMS) is None
    assert plan_route(small_world(), PARAMS) is not None


def test_blocking_polygon_spans_the_gap():
    w = small_world()
    poly = blocking_polygon(w, 0)
    xs = sorted(p[0] for p in poly)
    ys = sorted(p[1] for p in poly)
    assert xs[0] == pytest.approx(4.975) and xs[-1] == pytest.approx(5.025)
    assert ys[0] == pytest.approx(1.5) and ys[-1] == pytest.approx(2.5)


# ---- load_world: the solvability proof, its cache, narrow doorways, limits -------------------

def _write(path, doc) -> str:
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def test_doorway_narrower_than_the_robot_is_refused():
    narrow = PARAMS.robot_width - 0.01
    bad(lambda d: d["doorways"][0].update(width=narrow), "'doorways[0].width'", "narrower",
        f"{PARAMS.robot_width}")
    bad(lambda d: d.update(doorway_width=narrow), "'doorway_width'", "narrower")


def test_load_world_refuses_an_unsolvable_world_naming_the_doorway(tmp_path, monkeypatch):
    monkeypatch.setenv("IDIOTYPIC_CACHE_DIR", str(tmp_path / "cache"))
    doc = small_world_doc()
    doc["obstacles"].append({"type": "cylinder", "center": [5.6, 2.0], "radius": 0.3})
    path = _write(tmp_path / "blocked.yaml", doc)
    with pytest.raises(InputError) as info:
        load_world(path, PARAMS)
    msg = str(info.value)
    assert msg.startswith(f"{path}: key 'doorways[0]'") and "cannot be solved" in msg, msg
    assert "A -> B" in msg and "\n" not in msg
    # A second load gives the same answer from the cache.
    with pytest.raises(InputError, match=r"doorways\[0\]"):
        load_world(path, PARAMS)


def test_the_proof_is_cached_per_file_content(tmp_path, monkeypatch):
    from idiotypic_robot.sim.world import files as wmod
    from idiotypic_robot.sim.world import planning, solvability

    monkeypatch.setenv("IDIOTYPIC_CACHE_DIR", str(tmp_path / "cache"))
    calls = []
    real = planning.unsolved_leg
    monkeypatch.setattr(planning, "unsolved_leg", lambda w, p: calls.append(w.name) or real(w, p))
    wmod._LOADED.clear()
    solvability.clear_memory()
    path = _write(tmp_path / "small.yaml", small_world_doc())
    assert load_world(path, PARAMS).name == "small"
    assert load_world(path, PARAMS).name == "small"
    assert calls == ["small"]  # proven once in this process
    wmod._LOADED.clear()
    solvability.clear_memory()  # as a new process would start: only the disk cache is left
    assert load_world(path, PARAMS).name == "small"
    assert calls == ["small"]
    assert len(list((tmp_path / "cache" / "solvability").glob("*.pickle"))) == 1
    # Other bytes (even a comment) or other simulator parameters: proven again.
    with open(path, "a") as fh:
        fh.write("# edited\n")
    load_world(path, PARAMS)
    load_world(path, SimParams.from_yaml(plan_resolution=0.1))
    assert calls == ["small"] * 3


def test_the_validated_world_is_cached_per_file_content(tmp_path, monkeypatch):
    """The goal's finish poses (the costly part of validation) are found once per content:
    a new process, or a copy of the file elsewhere, gets the stored World (with its own
    source); a damaged cache file is derived again; a bad file is never stored."""
    from idiotypic_robot.sim import derived
    from idiotypic_robot.sim.world import files as wmod

    monkeypatch.setenv("IDIOTYPIC_CACHE_DIR", str(tmp_path / "cache"))
    calls = []
    real = wmod.goal_finish_points
    monkeypatch.setattr(wmod, "goal_finish_points",
                        lambda w, p, **kw: calls.append(w.name) or real(w, p, **kw))

    def fresh_load(path):  # as a new process would: only the disk cache is left
        wmod._LOADED.clear()
        derived.clear_memory()
        return load_world(path, PARAMS)

    path = _write(tmp_path / "small.yaml", small_world_doc())
    first = fresh_load(path)
    assert calls == ["small"]
    copy = tmp_path / "copy.yaml"
    copy.write_bytes(Path(path).read_bytes())
    again = fresh_load(copy)
    assert calls == ["small"] and again == first and again.source == str(copy)
    assert first.source == path
    stored = list((tmp_path / "cache" / wmod.WORLD_KIND).glob("*.pickle"))
    assert len(stored) == 1
    stored[0].write_bytes(b"not a pickle")
    assert fresh_load(path) == first and calls == ["small"] * 2
    doc = small_world_doc()
    doc["start"]["x"] = -50.0
    bad_path = _write(tmp_path / "bad.yaml", doc)
    for _ in range(2):
        with pytest.raises(InputError, match=r"key 'start'"):
            fresh_load(bad_path)
    assert len(list((tmp_path / "cache" / wmod.WORLD_KIND).glob("*.pickle"))) == 1


def test_world_file_limits_and_duplicate_keys(tmp_path):
    from idiotypic_robot.core.files import limits

    big = tmp_path / "big.yaml"
    big.write_text("# padding\n" * (limits()["world_file_bytes"] // 10 + 1))
    with pytest.raises(InputError, match=r"world file of \d+ bytes is above the limit"):
        load_world(big, PARAMS)
    dup = tmp_path / "dup.yaml"
    dup.write_text(yaml.safe_dump(small_world_doc()) + "finish_area: 500\n")
    with pytest.raises(InputError, match=r"dup\.yaml: not valid YAML \(key 'finish_area' given "
                                         r"twice"):
        load_world(dup, PARAMS)
