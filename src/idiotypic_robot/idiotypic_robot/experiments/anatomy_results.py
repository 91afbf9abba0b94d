"""`idiotypic anatomy` on a results dir: where the runs of an experiment lose their time.

Runs stored with `idiotypic experiment --keep-trajectories` keep their trajectory and
selections, and each gets the whole anatomy (experiments/anatomy.py); the aggregate sums the
time per room, the stuck periods per antigen, antibody and room, the cycles per pattern and the
traps per kind (each finding listed with its run and explanation; its rows are in that run's
own anatomy, `idiotypic anatomy` on the run's summary).
Runs stored without them (the default, config/experiments/settings.yaml `drop_keys`) still say
whether they finished, how many doorways they passed (so the room they ended in) and which
antibodies won their stall periods; the report says which runs had what.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.anatomy import (
    AnatomySettings,
    Names,
    analyse_run,
    check_summary,
)
from idiotypic_robot.sim.world.model import World

NO_DETAIL = ("trajectory and selections not stored (the experiment ran without "
             "--keep-trajectories): rooms from doorways_passed only; no room times, stuck "
             "windows or cycles")
PLACE_KEYS = ("x", "y", "room", "periods", "t_start")  # of a stuck window, kept per run
TRAP_KEYS = ("kind", "room", "start_period", "periods", "t_start", "x", "y", "explanation")
TRAP_KINDS = (("wedged", "wedged"), ("loop", "loops"), ("wandering", "wandering"))


def load_world_file(path: str | Path, cache: dict[str, World] | None = None) -> World:
    from idiotypic_robot.sim.world.files import load_world

    key = str(Path(path).resolve())
    if cache is not None and key in cache:
        return cache[key]
    world = load_world(path)
    if cache is not None:
        cache[key] = world
    return world


def find_world(name: Any, source: str, file_hint: str | None = None,
               explicit: str | None = None) -> World:
    """The world a summary ran in: `explicit` (--world), else `file_hint` (a bag's world
    file) if it exists, else the file of worlds/ whose `name` is the summary's `world`."""
    from idiotypic_robot.core.tables import read_yaml
    from idiotypic_robot.paths import world_path

    if explicit:
        return load_world_file(explicit)
    if file_hint and Path(file_hint).is_file():
        return load_world_file(file_hint)
    if not isinstance(name, str) or not name:
        raise InputError(f"{source}: the summary names no world (key 'world'); give --world FILE")
    direct = Path(name)
    if direct.suffix in (".yaml", ".yml") and (direct.is_file() or world_path(name).is_file()):
        return load_world_file(direct if direct.is_file() else world_path(name))
    for path in sorted(world_path().glob("*.yaml")):
        doc = read_yaml(path)
        if isinstance(doc, dict) and doc.get("name") == name:
            return load_world_file(path)
    raise InputError(f"{source}: world {name!r}: no file in {world_path()} has that name; "
                     "give --world FILE")


def record_world(spec: dict[str, Any], cache: dict[str, World], explicit: str | None) -> World:
    from idiotypic_robot.experiments import generated_worlds
    from idiotypic_robot.experiments.protocol import resolve_world

    if explicit:
        return load_world_file(explicit, cache)
    gen = spec.get("world_generator")
    path = generated_worlds.world_file(gen) if gen else resolve_world(str(spec.get("world")))
    if not Path(path).is_file():
        raise InputError(f"run {spec.get('run_id')!r}: world file {str(path)!r} not found; "
                         "give --world FILE")
    return load_world_file(path, cache)


def _add(total: Counter, items: list[dict[str, Any]]) -> None:
    for c in items:
        total[c["id"]] += c["periods"]


def _named(counter: Counter, name: Any) -> list[dict[str, Any]]:
    return [{"id": k, "name": name(k), "periods": n} for k, n in counter.most_common()]


def analyse_results(folder: Path, settings: AnatomySettings, names: Names,
                    world_file: str | None = None) -> dict[str, Any]:
    from idiotypic_robot.experiments.store import read_meta, read_records

    meta = read_meta(folder)
    records = list(read_records(folder).values())
    worlds: dict[str, World] = {}
    runs, failed = [], 0
    room_time: Counter = Counter()
    room_runs: Counter = Counter()
    stuck_room: Counter = Counter()
    stuck_antigens: Counter = Counter()
    stuck_antibodies: Counter = Counter()
    stall_winners: Counter = Counter()
    stuck_pairs: Counter = Counter()
    cycles: dict[str, dict[str, Any]] = {}
    order: list[str] = []
    places: list[dict[str, Any]] = []
    files: Counter = Counter()
    found: list[dict[str, Any]] = []  # every trap of every detailed run, without its rows
    unrecorded = 0  # detailed runs whose trajectory has no refused column
    for rec in records:
        result = rec.get("result")
        if rec.get("status") != "ok" or not isinstance(result, dict):
            failed += 1
            continue
        spec = rec.get("spec") or {}
        world = record_world({**spec, "run_id": rec["run_id"]}, worlds, world_file)
        order += [r for r in world.room_order if r not in order]
        files[world.source] += 1
        for pair in result.get("stall_selections") or []:
            stall_winners[int(pair[1])] += 1
        row = {"run_id": rec["run_id"], "finished": bool(result.get("finished")),
               "t": result.get("t"), "doorways_passed": result.get("doorways_passed")}
        if result.get("trajectory") and isinstance(result.get("selections"), list):
            source = f"{folder}: run {rec['run_id']}"
            one = analyse_run(check_summary(result, source), world, settings, names)
            for r in one["rooms"]:
                room_time[r["room"]] += r["time_s"]
                room_runs[r["room"]] += r["visits"] > 0
            places += [{"run_id": rec["run_id"], "world_file": world.source,
                        **{k: w[k] for k in PLACE_KEYS}} for w in one["stuck"]]
            for w in one["stuck"]:
                stuck_room[w["room"]] += w["periods"]
                _add(stuck_antigens, w["antigens"])
                _add(stuck_antibodies, w["antibodies"])
                for pair in w["pairs"]:
                    stuck_pairs[(pair["antibody"], pair["antigen"])] += pair["periods"]
            for c in one["cycles"]:
                key = "/".join(str(k) for k in c["pattern"])
                entry = cycles.setdefault(key, {"pattern": c["pattern"], "names": c["names"],
                                                "runs": set(), "cycles": 0, "periods": 0,
                                                "nowhere_periods": 0, "longest": 0})
                entry["runs"].add(rec["run_id"])
                entry["cycles"] += 1
                entry["periods"] += c["periods"]
                entry["nowhere_periods"] += c["periods"] if c["goes_nowhere"] else 0
                entry["longest"] = max(entry["longest"], c["periods"])
            traps = one["traps"]
            unrecorded += not traps["refused_recorded"]
            found += [{"run_id": rec["run_id"], "world_file": world.source,
                       **{k: f[k] for k in TRAP_KEYS}}
                      for _, key in TRAP_KINDS for f in traps[key] or []]
            row.update(detail=True, end_room=one["end"]["room"], verdict=one["verdict"],
                       verdict_key=one["verdict_key"], stuck_periods=one["stuck_periods"],
                       periods=one["periods"])
        else:
            passed = result.get("doorways_passed")
            passed = passed if isinstance(passed, int) else 0
            end = world.room_order[min(max(passed, 0), len(world.room_order) - 1)]
            state = "finished" if row["finished"] else f"not finished in room {end}"
            row.update(detail=False, end_room=end, verdict_key=state,
                       verdict=f"{state} ({passed} of {len(world.doorways)} doorways passed)")
        runs.append(row)
    if not runs:
        raise InputError(f"{folder}: no successful runs to analyse ({failed} failed)")
    detailed = [r for r in runs if r["detail"]]
    cycle_rows = sorted(({**c, "runs": len(c["runs"])} for c in cycles.values()),
                        key=lambda c: -c["periods"])
    return {
        "results": str(folder), "protocol": meta.get("protocol"), "runs": len(runs),
        "failed": failed, "finished": sum(r["finished"] for r in runs),
        "detailed": len(detailed), "note": None if len(detailed) == len(runs) else NO_DETAIL,
        "settings": {k: getattr(settings, k) for k in settings.__slots__},
        "rooms": [{"room": r, "time_s": round(room_time[r], 3), "runs_entered": room_runs[r],
                   "ended_here": sum(x["end_room"] == r for x in runs),
                   "stuck_periods": stuck_room[r]} for r in order],
        "verdicts": [{"verdict": k, "runs": n} for k, n in
                     Counter(r["verdict_key"] for r in runs).most_common()],
        "stuck_antigens": _named(stuck_antigens, names.antigen),
        "stuck_antibodies": _named(stuck_antibodies, names.antibody),
        "stall_antibodies": _named(stall_winners, names.antibody),
        "stuck_pairs": [{"antibody": ab, "antibody_name": names.antibody(ab), "antigen": ag,
                         "antigen_name": names.antigen(ag), "periods": n}
                        for (ab, ag), n in stuck_pairs.most_common()],
        "cycles": cycle_rows, "stuck_places": places,
        "traps": {
            "kinds": [{"kind": kind, "runs": len({f["run_id"] for f in mine}),
                       "findings": len(mine), "periods": sum(f["periods"] for f in mine)}
                      for kind, _ in TRAP_KINDS
                      for mine in [[f for f in found if f["kind"] == kind]]],
            "wandering_rooms": [{"room": r, "runs": n} for r, n in Counter(
                f["room"] for f in found if f["kind"] == "wandering").most_common()],
            "refused_not_recorded": unrecorded,
            "findings": sorted(found, key=lambda f: -f["periods"]),
        },
        "trap_places": found,
        "world_files": [{"file": f, "runs": n} for f, n in files.most_common()],
        "run_list": runs,
    }
