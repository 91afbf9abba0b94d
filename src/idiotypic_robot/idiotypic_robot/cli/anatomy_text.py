"""The text tables of `idiotypic anatomy` (one run, or a results dir)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from idiotypic_robot.experiments.anatomy import AnatomySettings


def _num(v: Any, fmt: str = ".1f") -> str:
    return "-" if v is None else format(v, fmt)


def _shares(items: Sequence[dict[str, Any]], k: int = 3) -> str:
    """'1 62%, 2 38%' (ids with their share of the span's periods)."""
    return ", ".join(f"{c['id']} {100 * c['share']:.0f}%" if c["share"] >= 0.01
                     else f"{c['id']} <1%" for c in items[:k])


def table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    """Columns as wide as their widest cell; the first left-aligned, the rest right."""
    cells = [[str(h) for h in headers]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    return ["  ".join(c.ljust(w) if i == 0 else c.rjust(w)
                      for i, (c, w) in enumerate(zip(r, widths, strict=True))).rstrip()
            for r in cells]


def _limited(title: str, rows: list, limit: int) -> str:
    return title + (f" (the {limit} longest of {len(rows)}; --json has all)"
                    if len(rows) > limit else "")


def run_table(doc: dict[str, Any], settings: AnatomySettings) -> str:
    src = doc.get("source", {})
    who = " ".join(str(v) for v in (src.get("system"), f"seed {src.get('seed')}")
                   if v is not None)
    out = [f"{doc['world']} ({who}): {doc['verdict']}", ""]
    out += table(["room", "time (s)", "share", "visits", "first in (s)", "last out (s)"],
                 [[r["room"], _num(r["time_s"]),
                   f"{100 * r['time_s'] / doc['t']:.0f}%" if doc["t"] else "-", r["visits"],
                   _num(r["first_in"]), _num(r["last_out"])] for r in doc["rooms"]])
    out += ["", "doorways (first entry into the to-room): " + "; ".join(
        f"{d['doorway']} {d['from']}->{d['to']} {_num(d['entered_at'])} s"
        if d["entered_at"] is not None else f"{d['doorway']} {d['from']}->{d['to']} not passed"
        for d in doc["doorways"]) + f" (the run counted {doc['doorways_passed']})", ""]
    limit = settings.table_rows
    stuck = sorted(doc["stuck"], key=lambda s: -s["periods"])
    out.append(_limited(
        f"stuck windows (never {settings.stuck_distance:g} m from where a window of "
        f"{settings.stuck_periods} periods began): {len(stuck)}, {doc['stuck_periods']} of "
        f"{doc['periods']} periods", stuck, limit))
    if stuck:
        out += table(["periods", "t (s)", "dur (s)", "room", "x", "y", "disp (m)", "stalls",
                      "antigens", "antibodies"],
                     [[f"{s['start_period']}-{s['end_period']}",
                       f"{s['t_start']:.0f}-{s['t_end']:.0f}", _num(s["duration_s"]), s["room"],
                       _num(s["x"], ".2f"), _num(s["y"], ".2f"), _num(s["displacement_m"], ".2f"),
                       s["stall_periods"], _shares(s["antigens"]), _shares(s["antibodies"])]
                      for s in stuck[:limit]])
    out += ["", _limited(f"antibody cycles (patterns of 1-{settings.cycle_max_period} winners "
                         f"repeated >= {settings.cycle_min_repeats} times; nowhere: net "
                         f"displacement < {settings.stuck_distance:g} m per "
                         f"{settings.stuck_periods} periods): {len(doc['cycles'])}",
                         doc["cycles"], limit)]
    if doc["cycles"]:
        out += table(["pattern", "antibodies", "repeats", "periods", "t (s)", "room",
                      "disp (m)", "path (m)", "nowhere", "antigens", "mean reward"],
                     [["/".join(map(str, c["pattern"])), "/".join(c["names"]), c["repeats"],
                       c["periods"], f"{c['t_start']:.0f}-{c['t_end']:.0f}", c["room"],
                       _num(c["displacement_m"], ".2f"), _num(c["path_m"], ".2f"),
                       "yes" if c["goes_nowhere"] else "no", _shares(c["antigens"]),
                       _num(c["mean_reward"], "+.4f")]
                      for c in doc["cycles"][:limit]])
    out += ["", *trap_lines(doc["traps"], settings)]
    rewards = doc["rewards"]
    out += ["", _limited(f"rewards per (antibody, dominant antigen): {len(rewards)} pairs",
                         rewards, limit).replace("longest", "most selected")]
    out += table(["antibody", "antigen", "count", "scored", "mean", "min", "max", "> 0"],
                 [[f"{r['antibody']} {r['antibody_name']}", f"{r['antigen']} {r['antigen_name']}",
                   r["count"], r["scored"], _num(r["mean"], "+.4f"), _num(r["min"], "+.4f"),
                   _num(r["max"], "+.4f"),
                   "-" if r["positive"] is None else f"{100 * r['positive']:.0f}%"]
                  for r in rewards[:limit]])
    return "\n".join(out)


def _evidence(rows: Sequence[dict[str, Any]], limit: int) -> list[str]:
    """A finding's rows, period by period (the first `limit`; --json has every row and the
    per-tick refused flags)."""
    out = table(["period", "t (s)", "x", "y", "yaw (deg)", "room", "antibody", "antigen",
                 "refused", "reward", "route left (m)"],
                [[r["period"], _num(r["t"]), _num(r["x"], ".2f"), _num(r["y"], ".2f"),
                  _num(r["yaw_deg"], ".0f"), r["room"], f"{r['winner']} {r['winner_name']}",
                  f"{r['dominant']} {r['dominant_name']}",
                  "-" if r["refused_ticks"] is None else f"{r['refused_ticks']}/{r['ticks']}",
                  _num(r["reward"], "+.4f"), _num(r["route_left_m"], ".2f")]
                 for r in rows[:limit]])
    more = [f"(the first {limit} of {len(rows)} rows; --json has all)"] if len(rows) > limit \
        else []
    return ["    " + line for line in out + more]


def _findings(title: str, found: list[dict[str, Any]] | None, limit: int) -> list[str]:
    if found is None:
        return [f"{title}: not available"]
    out = [_limited(f"{title}: {len(found)}", found, limit)]
    for i, f in enumerate(sorted(found, key=lambda f: -f["periods"])[:limit]):
        out += [f"  {i + 1}. {f['explanation']}", *_evidence(f["rows"], limit)]
    return out


def trap_lines(traps: dict[str, Any], settings: AnatomySettings) -> list[str]:
    """The three kinds of trap, each finding explained and its rows listed."""
    s = settings
    out = ["traps (each explained from the rows of its periods; refused ticks "
           f"{'recorded' if traps['refused_recorded'] else 'not recorded'})"]
    if traps["note"]:
        out.append(f"note: {traps['note']}")
    out += _findings(f"wedged windows (>= {s.wedged_periods} periods in a row, every tick's move "
                     "refused)", traps["wedged"], s.table_rows)
    out += _findings(f"loops (>= {s.loop_periods} periods cycling between "
                     f"{s.loop_min_antibodies}-{s.loop_max_antibodies} antibodies, each winning "
                     f">= {s.loop_min_turns} separate stretches, mean reward > 0, route_left "
                     f"down by <= {s.loop_progress_tolerance:g} m)", traps["loops"], s.table_rows)
    median = traps["median_room_time_s"]
    out += _findings(f"wandering rooms (time > {s.wander_factor:g} x the median room time, "
                     f"{_num(median)} s over the {traps['rooms_entered']} rooms entered)",
                     traps["wandering"], s.table_rows)
    return out


def results_traps(traps: dict[str, Any], detailed: int, limit: int) -> list[str]:
    """The traps of a results dir: per kind, the wandering rooms, the longest findings."""
    out = ["traps (over the runs with detail; each finding's rows: the run's own anatomy):",
           *table(["kind", "runs", "findings", "periods"],
                  [[k["kind"], k["runs"], k["findings"], k["periods"]] for k in traps["kinds"]])]
    if traps["refused_not_recorded"]:
        out.append(f"wedged: not available for {traps['refused_not_recorded']} of {detailed} "
                   "runs (their trajectories have no refused column)")
    if traps["wandering_rooms"]:
        out.append("wandering rooms (runs): " + ", ".join(
            f"{r['room']} {r['runs']}" for r in traps["wandering_rooms"]))
    found = traps["findings"]
    if found:
        out += [_limited("findings:", found, limit)] + [
            f"  {f['run_id']} {f['kind']}: {f['explanation']}" for f in found[:limit]]
    return out


def results_table(doc: dict[str, Any], settings: AnatomySettings) -> str:
    limit = settings.table_rows
    out = [f"{doc['results']} ({doc['protocol']}): {doc['runs']} runs, {doc['finished']} "
           f"finished, {doc['failed']} failed; {doc['detailed']} with trajectory and selections"]
    if doc["note"]:
        out.append(f"note: {doc['note']}")
    out += ["", "verdicts:"] + [f"  {v['runs']:>4}  {v['verdict']}" for v in doc["verdicts"]]
    rows = [[r["room"], _num(r["time_s"]), r["runs_entered"], r["ended_here"],
             r["stuck_periods"]] if doc["detailed"] else [r["room"], "-", "-", r["ended_here"], "-"]
            for r in doc["rooms"]]
    out += ["", *table(["room", "time (s, all runs)", "runs entered", "ended here",
                        "stuck periods"], rows)]

    def counts(title: str, items: list[dict[str, Any]]) -> list[str]:
        if not items:
            return []
        return ["", title, *table(["id", "name", "periods"],
                                  [[c["id"], c["name"], c["periods"]] for c in items[:limit]])]

    if doc["detailed"]:
        out += counts("dominant antigens of the stuck periods:", doc["stuck_antigens"])
        out += counts("antibodies of the stuck periods:", doc["stuck_antibodies"])
        if doc["stuck_pairs"]:
            out += ["", "(antibody, dominant antigen) of the stuck periods:", *table(
                ["antibody", "antigen", "periods"],
                [[f"{r['antibody']} {r['antibody_name']}", f"{r['antigen']} {r['antigen_name']}",
                  r["periods"]] for r in doc["stuck_pairs"][:limit]])]
        if doc["cycles"]:
            out += ["", "antibody cycles (over all runs):", *table(
                ["pattern", "antibodies", "runs", "cycles", "periods", "going nowhere",
                 "longest"],
                [["/".join(map(str, c["pattern"])), "/".join(c["names"]), c["runs"],
                  c["cycles"], c["periods"], c["nowhere_periods"], c["longest"]]
                 for c in doc["cycles"][:limit]])]
        out += ["", *results_traps(doc["traps"], doc["detailed"], limit)]
    out += counts("antibodies of the stall periods (the n_s of the runs):",
                  doc["stall_antibodies"])
    unfinished = [r for r in doc["run_list"] if not r["finished"]]
    if unfinished:
        out += ["", _limited("runs that did not finish:", unfinished, limit).replace(
            "longest", "first")] + [f"  {r['run_id']}: {r['verdict']}" for r in unfinished[:limit]]
    return "\n".join(out)
