"""The calibration's parts: the distance formula, per-run config files, in-place YAML edits."""

from __future__ import annotations

import copy
import threading

import pytest
import yaml

from idiotypic_robot.core.learning import RewardParams
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration.objective import (
    distance,
    measure,
    parse_target,
    summary_fields,
)
from idiotypic_robot.experiments.calibration.output import patch_text
from idiotypic_robot.experiments.calibration.parameters import (
    Address,
    FreeParameter,
    base_sample,
    dependency_order,
    parse_parameter,
    resolve,
    value_range,
)
from idiotypic_robot.experiments.protocol import RunSpec, load_protocol
from idiotypic_robot.headless.runner import run_headless
from idiotypic_robot.paths import config_overlay, config_path, world_path


def run(t: float, stalls: int, finished: bool, stall_change: float | None, seqs: list) -> dict:
    return {"t": t, "stalls": stalls, "finished": finished,
            "rates": {"stalls": {"change": stall_change}}, "long_stall_sequences": seqs}


RUNS = [
    run(200.0, 40, True, 80.0, [{"length": 4, "change_rate": 50.0}]),
    run(400.0, 60, True, None, []),  # a run without stalls has no stall rates
    run(1200.0, 20, False, 60.0, [{"length": 10, "change_rate": 0.0},
                                  {"length": 7, "change_rate": None}]),
]


def target(name: str, field: str, stat: str, value: float, weight: float = 1.0, **more):
    return parse_target(f"f: targets.{name}", name,
                        {"field": field, "stat": stat, "value": value, "weight": weight, **more})


def test_measures_aggregate_runs_and_pool_sequences():
    assert measure(target("a", "t", "mean", 1), RUNS) == pytest.approx(600.0)  # timeout counts
    assert measure(target("a", "t", "min", 1), RUNS) == 200.0
    assert measure(target("a", "stalls", "max", 1), RUNS) == 60.0
    assert measure(target("a", "finished", "mean", 1, scale=1), RUNS) == pytest.approx(2 / 3)
    assert measure(target("a", "rates.stalls.change", "mean", 1), RUNS) == 70.0  # null skipped
    pooled = target("a", "long_stall_sequences.length", "pooled_mean", 1)
    assert measure(pooled, RUNS) == pytest.approx(7.0)  # (4 + 10 + 7) / 3, not per-run means
    rate = target("a", "long_stall_sequences.change_rate", "pooled_mean", 1)
    assert measure(rate, RUNS) == 25.0
    assert measure(rate, [run(5.0, 0, False, None, [])]) is None


def test_busy_pool_takes_the_runs_with_above_mean_stalls():
    # stalls 40, 60, 20: mean 40, so only the second run (60) is above it, and it has no
    # sequence; with the first at 41 it joins (41 > 40.33)
    busy = target("a", "long_stall_sequences.length", "pooled_mean_busy", 1)
    assert measure(busy, RUNS) is None
    more = [run(200.0, 41, True, 80.0, [{"length": 4, "change_rate": 50.0}]), *RUNS[1:]]
    assert measure(busy, more) == 4.0
    assert measure(target("a", "long_stall_sequences.length", "pooled_mean", 1), more) == 7.0


def test_distance_is_the_weighted_mean_relative_error():
    targets = [target("t", "t", "mean", 300.0, 2.0), target("n", "stalls", "mean", 50.0, 1.0),
               target("f", "finished", "mean", 1.0, 1.0, scale=1.0),
               target("q", "long_stall_sequences.length", "pooled_mean", 8.0, 4.0)]
    no_sequences = [{**r, "long_stall_sequences": []} for r in RUNS]
    value, rows = distance(targets, no_sequences, missing_error=1.5)
    expected = (2.0 * 300.0 / 300.0 + 1.0 * 10.0 / 50.0 + 1.0 * (1 / 3) + 4.0 * 1.5) / 8.0
    assert value == pytest.approx(expected)
    assert rows["q"]["reached"] is None and rows["q"]["error"] == 1.5
    assert rows["n"] == {"field": "stalls", "stat": "mean", "value": 50.0, "reached": 40.0,
                         "error": pytest.approx(0.2), "weight": 1.0}


def test_summary_fields_come_from_the_metrics():
    scalars, sequence = summary_fields()
    for field in ("t", "stalls", "finished", "rates.overall.reinforcement_success",
                  "rates.stalls.change", "long_stall_summary.mean_length", "doorways_passed"):
        assert field in scalars
    assert {"long_stall_sequences.length", "long_stall_sequences.change_rate"} <= sequence
    with pytest.raises(InputError, match="value is 0"):
        target("z", "stalls", "mean", 0.0)


BASES = {"params/learning.yaml": yaml.safe_load(config_path("params", "learning.yaml")
                                                .read_text()),
         "antibodies.yaml": yaml.safe_load(config_path("antibodies.yaml").read_text())}


def params(entries: dict) -> list:
    parsed = [parse_parameter(f"f: parameters.{n}", n, e, BASES) for n, e in entries.items()]
    return dependency_order("f: parameters", parsed)


def test_factors_ties_and_choices_resolve_in_order():
    ps = params({
        "slow": {"file": "params/learning.yaml", "node": "arbiter_node", "key": "straight_reward",
                 "of": "fast", "low": 0.1, "high": 0.5},
        "fast": {"file": "params/learning.yaml", "node": "arbiter_node", "key": "fast_reward",
                 "low": 0.01, "high": 0.3},
        "t1": {"file": "antibodies.yaml", "table": "antibodies", "row": 1, "field": "turn_deg",
               "low": -30, "high": -5},
        "t2": {"file": "antibodies.yaml", "table": "antibodies", "row": 2, "field": "turn_deg",
               "of": "t1", "factor": -1},
        "area": {"file": "params/learning.yaml", "node": "arbiter_node", "key": "close_distance",
                 "choices": {"small": 0.5, "big": 2.0}},
    })
    assert [p.name for p in ps].index("fast") < [p.name for p in ps].index("slow")
    values = resolve(ps, {"fast": 0.2, "slow": 0.25, "t1": -12.3456789, "area": "big"})
    assert values == {"fast": 0.2, "slow": 0.05, "t1": -12.3457, "t2": 12.3457, "area": 2.0}
    assert value_range(ps)["slow"] == (pytest.approx(0.001), pytest.approx(0.15))
    assert value_range(ps)["t2"] == (5.0, 30.0)
    loop = {"a": {"file": "params/learning.yaml", "node": "arbiter_node", "key": "fast_reward",
                  "of": "b", "low": 1, "high": 2},
            "b": {"file": "params/learning.yaml", "node": "arbiter_node", "key": "straight_reward",
                  "of": "a", "low": 1, "high": 2}}
    with pytest.raises(InputError, match="factors of each other"):
        params(loop)


def test_patch_text_keeps_comments_and_layout():
    text = config_path("antibodies.yaml").read_text()
    edits = [(Address("antibodies.yaml", ("antibodies", 13, "speed")), -0.612345),
             (Address("antibodies.yaml", ("antibodies", 1, "turn_deg")), -7.5),
             (Address("antibodies.yaml", ("track_turn_deg",)), 22.25),
             (Address("antibodies.yaml", ("obstacle_avoidance",)), [1, 2])]
    out = patch_text(text, edits)
    expected = copy.deepcopy(yaml.safe_load(text))
    expected["antibodies"][13]["speed"] = -0.612345
    expected["antibodies"][1]["turn_deg"] = -7.5
    expected["track_turn_deg"] = 22.25
    expected["obstacle_avoidance"] = [1, 2]
    assert yaml.safe_load(out) == expected
    old, new = text.splitlines(), out.splitlines()
    assert len(old) == len(new)
    changed = [i for i, (a, b) in enumerate(zip(old, new, strict=True)) if a != b]
    assert len(changed) == 4
    assert new[changed[0]].index("#") == old[changed[0]].index("#")  # comment column kept
    row14 = next(line for line in new if "id: 14," in line)
    assert row14 in old  # untouched rows stay byte for byte


def test_a_run_reads_its_own_config_files():
    learning = yaml.safe_load(config_path("params", "learning.yaml").read_text())
    changed = copy.deepcopy(learning)
    changed["arbiter_node"]["ros__parameters"]["no_move_penalty"] = 0.0123
    with config_overlay({"params/learning.yaml": changed}) as folder:
        assert folder is not None
        assert RewardParams.from_yaml().no_move_penalty == 0.0123
    assert RewardParams.from_yaml().no_move_penalty == (
        learning["arbiter_node"]["ros__parameters"]["no_move_penalty"])
    still = yaml.safe_load(config_path("antibodies.yaml").read_text())
    for row in still["antibodies"]:
        row["speed"] = 0.0
    base = {"world": str(world_path("maze.yaml")), "system": "S1",
            "paratope": str(config_path("paratope", "P1.csv")), "seed": 100, "timeout": 3.0}
    moving = run_headless(base)["trajectory"]
    parked = run_headless({**base, "config_files": {"antibodies.yaml": still}})["trajectory"]
    assert {tuple(p[1:3]) for p in parked} == {tuple(parked[0][1:3])}  # never left the start
    assert len({tuple(p[1:3]) for p in moving}) > 1


def test_protocol_hashes_do_not_see_the_new_field():
    spec = load_protocol("main").runs[0]
    assert "config_files" not in spec.to_dict()
    assert RunSpec(**spec.to_dict()) == spec


def test_unreadable_parameter_entries():
    with pytest.raises(InputError, match=r"f: parameters.x: give either key"):
        params({"x": {"file": "antibodies.yaml", "low": 0, "high": 1}})
    with pytest.raises(InputError, match=r"f: parameters.x.factor: needs `of`"):
        params({"x": {"file": "antibodies.yaml", "key": "track_turn_deg", "factor": 2}})
    with pytest.raises(InputError, match=r"f: parameters.x.low: 0.0 must be > 0 with log"):
        params({"x": {"file": "antibodies.yaml", "key": "track_turn_deg", "low": 0.0,
                      "high": 1, "log": True}})


def test_overlays_of_concurrent_threads_stay_apart():
    """Dask workers run tasks in threads: each run must read its own files."""
    learning = yaml.safe_load(config_path("params", "learning.yaml").read_text())
    barrier = threading.Barrier(2)
    seen: dict[int, float] = {}

    def read(value: float) -> None:
        doc = copy.deepcopy(learning)
        doc["arbiter_node"]["ros__parameters"]["move_gain"] = value
        with config_overlay({"params/learning.yaml": doc}):
            barrier.wait()  # both overlays are active now
            seen[int(value * 10)] = RewardParams.from_yaml().move_gain
            barrier.wait()

    threads = [threading.Thread(target=read, args=(v,)) for v in (0.1, 0.2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert seen == {1: 0.1, 2: 0.2}


def test_base_sample_gives_the_base_values_the_search_can_take():
    a = Address("f.yaml", ("x",))
    params = [
        FreeParameter("lo", a, 0.5, "float", low=0.1, high=1.0),
        FreeParameter("out", a, 2.5, "float", low=0.1, high=1.0),  # outside: sampled
        FreeParameter("n", a, 3, "int", low=1, high=3),
        FreeParameter("mode", a, [1, 2], "choice", choices={"a": [0], "b": [1, 2]}),
        FreeParameter("gone", a, "x", "choice", choices={"a": "y"}),  # not a choice: sampled
        FreeParameter("half", a, 0.2, "factor", low=0.2, high=0.9, of="lo"),
        FreeParameter("mirror", a, -0.5, "factor", of="lo", factor=-1.0),  # nothing sampled
    ]
    sample = base_sample(params)
    assert sample == {"lo": 0.5, "n": 3, "mode": "b", "half": pytest.approx(0.4)}
    values = resolve([p for p in params if p.name in sample], sample)
    assert values == {"lo": 0.5, "n": 3, "mode": [1, 2], "half": 0.2}
