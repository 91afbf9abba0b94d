"""`idiotypic calibrate`: the tiny real calibration, its resume, and every refusal.

The tiny calibration runs the real headless runner (S1, Maze World) with 5 s runs: 2 runs a
trial, allowed only through load_plan(min_runs=...) - the CLI refuses fewer than 20.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import yaml

from idiotypic_robot.cli.main import main as cli_main
from idiotypic_robot.core.antigens import Thresholds
from idiotypic_robot.core.learning import RewardParams
from idiotypic_robot.core.tables import read_antibodies
from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration.output import write_best
from idiotypic_robot.experiments.calibration.parameters import resolve
from idiotypic_robot.experiments.calibration.plan import load_plan
from idiotypic_robot.experiments.calibration.search import (
    calibrate,
    make_sampler,
    open_study,
    suggest,
    trial_store,
)
from idiotypic_robot.experiments.executor import DEFAULT_RUNNER, execute_run
from idiotypic_robot.paths import config_path

PAPER = config_path("calibration", "paper-s1.yaml")
SHORT_RUN_S = 5.0


def paper_doc() -> dict:
    return yaml.safe_load(PAPER.read_text())


def tiny_doc() -> dict:
    doc = paper_doc()
    doc.update(name="tiny", paratopes=["P1"], seeds=[100, 101], runs_per_trial=2,
               timeout=SHORT_RUN_S)
    doc["search"].update(trials=2, startup_trials=5)  # random phase
    doc["search"]["prune"] = {"pruner": "none", "after_runs": [1], "startup_trials": 0}
    return doc


def write(tmp_path: Path, doc: dict, name: str = "cal.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def trials_of(out: Path, plan) -> list:
    return open_study(plan, out, resume=True).get_trials()


def test_tiny_calibration_resumes_its_study(tmp_path: Path):
    plan = load_plan(str(write(tmp_path, tiny_doc())), min_runs=2)
    first = calibrate(plan, tmp_path / "a", trials=1, workers=2, progress=False)
    assert (first.finished, first.new, first.failed) == (1, 1, 0)
    [trial0] = trials_of(tmp_path / "a", plan)
    with pytest.raises(InputError, match="pass --resume"):
        calibrate(plan, tmp_path / "a", trials=2, workers=2, progress=False)
    second = calibrate(plan, tmp_path / "a", trials=2, workers=2, progress=False, resume=True)
    assert (second.finished, second.new) == (2, 1)
    resumed = trials_of(tmp_path / "a", plan)
    assert [t.state.name for t in resumed] == ["COMPLETE", "COMPLETE"]
    assert (resumed[0].params, resumed[0].value) == (trial0.params, trial0.value)
    assert resumed[0].params != resumed[1].params
    for t in resumed:  # every run of every trial is on disk, with the trial's config files
        lines = (tmp_path / "a" / "trials" / f"trial-{t.number:04d}" / "results.jsonl")
        records = [json.loads(x) for x in lines.read_text().splitlines()]
        assert [r["status"] for r in records] == ["ok", "ok"]
        files = records[0]["spec"]["config_files"]
        speed0 = files["antibodies.yaml"]["antibodies"][0]["speed"]
        assert speed0 == t.user_attrs["values"]["speed_0"]
        assert {r["result"]["t"] for r in records} == {SHORT_RUN_S}  # timeout: unfinished
        assert t.user_attrs["targets"]["finished"]["reached"] == 0.0
    # the same command without the interruption gives the same trials (seeded sampler)
    calibrate(plan, tmp_path / "b", trials=2, workers=1, progress=False)
    straight = trials_of(tmp_path / "b", plan)
    assert [(t.params, t.value) for t in straight] == [(t.params, t.value) for t in resumed]
    # a comment or search.trials may change; a bound may not (it would mix two searches)
    more = tiny_doc()
    more["search"]["trials"] = 5
    path = write(tmp_path, more)
    path.write_text("# a new comment\n" + path.read_text())
    done = calibrate(load_plan(str(path), min_runs=2), tmp_path / "a", trials=2, resume=True,
                     progress=False)
    assert done.new == 0
    edited = tiny_doc()
    edited["parameters"]["rear_distance"]["high"] = 0.7
    with pytest.raises(InputError, match="with other contents"):
        calibrate(load_plan(str(write(tmp_path, edited)), min_runs=2), tmp_path / "a",
                  trials=3, resume=True, progress=False)


def test_best_trial_written_as_config_files(tmp_path: Path):
    plan = load_plan(str(write(tmp_path, tiny_doc())), min_runs=2)
    out = tmp_path / "out"
    calibrate(plan, out, trials=2, workers=1, progress=False)
    study = open_study(plan, out, resume=True)
    table = write_best(plan, study, out, "idiotypic calibrate tiny")
    best = study.best_trial
    values = best.user_attrs["values"]
    folder = out / "best" / "config"
    rewards = RewardParams.from_yaml(folder / "params" / "learning.yaml")
    assert rewards.no_move_penalty == values["no_move_penalty"]
    assert rewards.slow_penalty_fraction == values["slow_penalty_fraction"] < 1.0
    assert rewards.sector_change_divisor == RewardParams.from_yaml().sector_change_divisor
    thresholds = Thresholds.from_yaml(folder / "params" / "antigens.yaml")
    assert thresholds.rear_distance == values["rear_distance"]
    table_ii = read_antibodies(folder / "antibodies.yaml")
    speeds = [a.speed for a in table_ii.antibodies]
    assert speeds[13] == values["speed_13"] < speeds[14] < 0  # reverse fast, faster
    assert [a.turn_deg for a in table_ii.antibodies][2] == -values["turn_1"]
    text = (folder / "params" / "learning.yaml").read_text()
    assert "# sensors and scoring. This scheme provides linear rewards for movement" in text  # kept
    assert f"trial-{best.number:04d}" in text.splitlines()[0]
    assert f"| t_mean | `t` | mean | 277 | {SHORT_RUN_S:g} |" in table
    data = json.loads((out / "best" / "targets.json").read_text())
    assert {r["name"] for r in data["targets"]} == set(paper_doc()["targets"])


def test_interrupted_trial_is_finished_first_with_its_parameters(tmp_path: Path):
    plan = load_plan(str(write(tmp_path, tiny_doc())), min_runs=2)
    out = tmp_path / "cut"
    study = open_study(plan, out, resume=False)
    study.sampler = make_sampler(plan, 0)
    asked = study.ask()
    values = resolve(plan.parameters, suggest(asked, plan.parameters))
    store, specs = trial_store(plan, out, asked.number, values)
    record = execute_run(specs[0].to_dict(), None, DEFAULT_RUNNER, ["trajectory", "selections"])
    store.append(record)  # one of its two runs was done, then the process was killed
    store.close()
    outcome = calibrate(plan, out, trials=2, workers=1, progress=False, resume=True)
    assert (outcome.finished, outcome.new) == (2, 2)
    lines = (out / "trials" / "trial-0000" / "results.jsonl").read_text().splitlines()
    assert [json.loads(x)["run_id"] for x in lines] == [s.run_id for s in specs]  # kept, + 1
    calibrate(plan, tmp_path / "whole", trials=2, workers=1, progress=False)
    cut, whole = trials_of(out, plan), trials_of(tmp_path / "whole", plan)
    assert [(t.params, t.value) for t in cut] == [(t.params, t.value) for t in whole]


def run_cli(args: list[str], capsys) -> tuple[int, str, str]:
    code = cli_main(["calibrate", *args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_cli_end_to_end_with_twenty_short_runs(tmp_path: Path, capsys):
    doc = tiny_doc()
    doc.update(paratopes=["P1", "P2", "P3", "P4", "P5"], seeds=[100, 101, 102, 103],
               runs_per_trial=20, timeout=1.0)
    path = write(tmp_path, doc)
    code, out, err = run_cli([str(path), "--out", str(tmp_path / "o"), "--trials", "1",
                              "--workers", "2", "--no-progress"], capsys)
    assert code == 0, err
    assert "| stalls_mean | `stalls` | mean | 45 |" in out
    assert "optuna-dashboard sqlite:///" in err
    assert (tmp_path / "o" / "best" / "config" / "antibodies.yaml").is_file()


def one_line_error(args: list[str], capsys) -> str:
    code, _, err = run_cli(args, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def test_s2_and_s3_are_refused(tmp_path: Path, capsys):
    doc = paper_doc()
    doc["system"] = "S3"
    line = one_line_error([str(write(tmp_path, doc)), "--out", str(tmp_path / "o")], capsys)
    assert "system 'S3'" in line and "S1 only" in line
    main = str(config_path("experiments", "main.yaml"))
    line = one_line_error([main, "--out", str(tmp_path / "o")], capsys)
    assert "main.yaml: groups[1].system 'S2'" in line
    line = one_line_error(["main", "--out", str(tmp_path / "o")], capsys)
    assert "groups[1].system 'S2'" in line
    doc = paper_doc()
    doc["parameters"]["system"] = {"file": "params/network.yaml", "node": "arbiter_node",
                                   "key": "system", "choices": ["S1", "S3"]}
    line = one_line_error([str(write(tmp_path, doc)), "--out", str(tmp_path / "o")], capsys)
    assert "parameters.system.file: 'params/network.yaml'" in line
    assert not (tmp_path / "o").exists()


def test_seeds_of_any_protocol_are_refused(tmp_path: Path, capsys):
    doc = paper_doc()
    doc["seeds"] = [12, 100, 101, 102]
    line = one_line_error([str(write(tmp_path, doc)), "--out", str(tmp_path / "o")], capsys)
    assert "seeds: used by protocol" in line and "'main'" in line and "[12]" in line


def test_fewer_than_twenty_runs_are_refused(tmp_path: Path, capsys):
    line = one_line_error([str(write(tmp_path, tiny_doc())), "--out", str(tmp_path / "o")],
                          capsys)
    assert "runs_per_trial 2 is fewer than 20" in line


def _param(doc: dict, name: str, **changes) -> dict:
    doc["parameters"][name] = {**doc["parameters"].get(name, {}), **changes}
    return doc


BAD = {
    "unknown file": (lambda d: _param(d, "x", file="params/lerning.yaml", node="arbiter_node",
                                      key="a", low=0, high=1),
                     "parameters.x.file: 'params/lerning.yaml': no such file under config/"),
    "unknown key": (lambda d: _param(d, "obstacle_gain", key="obstacle_gian"),
                    "parameters.obstacle_gain.key: 'obstacle_gian' is not a key of "
                    "params/learning.yaml (node arbiter_node)"),
    "unknown node": (lambda d: _param(d, "obstacle_gain", node="antigen_node"),
                     "node: 'antigen_node' is not a node section of params/learning.yaml"),
    "low >= high": (lambda d: _param(d, "rear_distance", low=0.5, high=0.5),
                    "parameters.rear_distance: low 0.5 >= high 0.5"),
    "bad type": (lambda d: _param(d, "rear_distance", low="near"),
                 "parameters.rear_distance.low: 'near' is not a finite number"),
    "bad kind": (lambda d: _param(d, "close_distance", type="str"),
                 "parameters.close_distance.type: 'str' must be one of float, int"),
    "row out of range": (lambda d: _param(d, "speed_0", row=16),
                         "parameters.speed_0.row: 16 is not a row of antibodies.yaml antibodies"),
    "no such field": (lambda d: _param(d, "turn_1", row=3),
                      "parameters.turn_1.field: 'turn_deg' is not a field of antibodies.yaml "
                      "antibodies[3]"),
    "reverse stays reverse": (lambda d: _param(d, "speed_14", high=0.1),
                              "parameters.speed_14: values -0.4..0.1 change the sign of "
                              "antibodies.yaml antibodies[14].speed (-"),
    "factor makes it forward": (lambda d: _param(d, "speed_13", low=-1.0),
                                "parameters.speed_13: values -1..0.4 change the sign"),
    "loader refuses": (lambda d: _param(d, "divisor", file="params/learning.yaml",
                                        node="arbiter_node", key="sector_change_divisor",
                                        low=0.0, high=8.0),
                       "parameters.divisor: low value 0.0 is refused: config/params/learning"
                       ".yaml: arbiter_node: parameter 'sector_change_divisor' = 0.0 is out of "
                       "range (0.0, inf)"),
    "of unknown": (lambda d: _param(d, "slow_penalty_fraction", of="fast_rewrd"),
                   "parameters.slow_penalty_fraction.of: 'fast_rewrd' is not an enabled "
                   "parameter"),
    "key not there": (lambda d: _param(d, "rear_sonars", key="rear_sonar_set"),
                      "parameters.rear_sonars.key: 'rear_sonar_set' is not a key of "
                      "params/antigens.yaml (node antigen_node)"),
    "missing target value": (lambda d: d["targets"]["t_mean"].pop("value") and d,
                             "targets.t_mean: missing key 'value'"),
    "no targets": (lambda d: d.pop("targets") and d, "missing key 'targets'"),
    "unknown target field": (lambda d: d["targets"]["t_mean"].update(field="time") or d,
                             "targets.t_mean.field: 'time' is not a numeric field"),
    "pooled per-run field": (lambda d: d["targets"]["t_mean"].update(stat="pooled_mean") or d,
                             "targets.t_mean.field: 't' is not a field of a long stall sequence"),
    "runs mismatch": (lambda d: d.update(runs_per_trial=25) or d,
                      "runs_per_trial 25 is not paratopes x seeds (5 x 4 = 20)"),
    "unknown top key": (lambda d: d.update(weak=True) or d, "unknown key 'weak'"),
    "missing search key": (lambda d: d["search"].pop("seed") and d,
                           "search: missing key 'seed'"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_naming_it(case: str, tmp_path: Path):
    change, expected = BAD[case]
    path = write(tmp_path, change(copy.deepcopy(paper_doc())))
    with pytest.raises(InputError) as info:
        load_plan(str(path))
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    assert expected in message, message


def test_paper_file_loads_with_every_target_of_the_issue():
    plan = load_plan(str(PAPER))
    assert plan.runs_per_trial >= 20 and plan.disabled == []
    values = {t.name: t.value for t in plan.targets}
    assert values == {"t_mean": 277, "t_min": 152, "t_max": 485, "stalls_mean": 45,
                      "stalls_max": 127, "long_stall_length": 8.53, "long_stall_change": 19,
                      "success_overall": 48, "success_stalls": 46, "change_overall": 66,
                      "change_stalls": 78, "finished": 1.0}
