"""What a calibration leaves in OUT/best/: the best trial's config files and its target table.

OUT/best/config/ mirrors config/: each file a parameter lives in, as the base file with only the
calibrated values replaced in place (comments, order and layout kept) and a provenance header,
so `cp -r OUT/best/config/. config/` adopts them. targets.md / targets.json hold each target
beside what the best trial reached; trial.json the trial itself.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from idiotypic_robot.errors import InputError
from idiotypic_robot.experiments.calibration.parameters import Address, documents, resolve
from idiotypic_robot.experiments.calibration.plan import WORLD_FILE, CalibrationPlan, trial_id
from idiotypic_robot.experiments.protocol import resolve_world
from idiotypic_robot.paths import config_path

BEST_DIR = "best"


def _scalar_text(value: Any) -> str:
    """A value as YAML flow text on one line (floats in their shortest exact form)."""
    if isinstance(value, float):
        return repr(value)
    text = yaml.safe_dump(value, default_flow_style=True, width=10**9).strip()
    return text.removesuffix("\n...").strip()


def _value_node(root: yaml.Node, path: Sequence[str | int]) -> yaml.Node:
    node = root
    for part in path:
        if isinstance(part, int):
            assert isinstance(node, yaml.SequenceNode)
            node = node.value[part]
        else:
            assert isinstance(node, yaml.MappingNode)
            node = next(v for k, v in node.value if k.value == part)
    return node


def patch_text(text: str, edits: Sequence[tuple[Address, Any]]) -> str:
    """Replace values in YAML text in place; spaces after a value absorb a change of width."""
    root = yaml.compose(text)
    spans = []
    for address, value in edits:
        node = _value_node(root, address.path)
        spans.append((node.start_mark.index, node.end_mark.index, _scalar_text(value)))
    for start, end, new in sorted(spans, reverse=True):
        tail = re.match(r"(,?)( *)", text[end:])
        comma, spaces = (tail.group(1), tail.group(2)) if tail else ("", "")
        keep = len(spaces) - (len(new) - (end - start))
        gap = " " * max(1 if spaces else 0, keep)
        text = text[:start] + new + comma + gap + text[end + len(comma) + len(spaces):]
    return text


def best_files(plan: CalibrationPlan, trial: Any, header: str) -> dict[str, str]:
    """file under config/ -> its text with the trial's values (checked to load as run)."""
    values = resolve(plan.parameters, trial.params)
    docs = documents(plan.parameters, values, plan.bases)
    out = {}
    for file, expected in docs.items():
        edits = [(p.address, values[p.name]) for p in plan.parameters if p.address.file == file]
        source = base_path(plan, file)
        text = patch_text(source.read_text(), edits)
        if yaml.safe_load(text) != expected:
            raise InputError(f"{source}: changed since the study began (its values no "
                             "longer match the study's base file)")
        lines = "".join(f"# {line}\n" for line in header.splitlines())
        out[best_name(plan, file)] = lines + text
    return out


def base_path(plan: CalibrationPlan, file: str) -> Path:
    """The file a parameter's `file` names: under config/, or the calibration's world."""
    if file == WORLD_FILE:
        return resolve_world(plan.world)
    return config_path(*Path(file).parts)


def best_name(plan: CalibrationPlan, file: str) -> str:
    """Where the best trial's copy of `file` goes under OUT/best/ (config/..., worlds/...)."""
    if file == WORLD_FILE:
        return f"worlds/{resolve_world(plan.world).name}"
    return f"config/{file}"


def target_rows(trial: Any) -> list[dict[str, Any]]:
    """name, field, stat, value (the target), reached, error, weight of each target."""
    rows = trial.user_attrs.get("targets") or {}
    return [{"name": name, **row} for name, row in rows.items()]


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{value:.4g}"


def trial_distance(trial: Any) -> float | None:
    """The trial's distance D to the target table (None: no runs were scored): as the study
    recorded it, else from its target rows (a study from before the gate)."""
    if trial.user_attrs.get("distance") is not None:
        return float(trial.user_attrs["distance"])
    rows = target_rows(trial)
    total = sum(r["weight"] for r in rows)
    return sum(r["weight"] * r["error"] for r in rows) / total if rows and total > 0 else None


def gated(plan: CalibrationPlan, trial: Any) -> bool:
    """Whether the trial's value is the finishing gate's score, not its distance D."""
    fraction = trial.user_attrs.get("finished_fraction")
    if fraction is None and trial.user_attrs.get("runs"):
        fraction = trial.user_attrs.get("finished_runs", 0) / trial.user_attrs["runs"]
    return fraction is not None and fraction < plan.gate.finished


def value_summary(plan: CalibrationPlan, trial: Any) -> str:
    """What the trial's value is, in one paragraph: the distance D itself, or the finishing
    gate's score (gate_offset + 1 - progress) with D beside it."""
    d = trial_distance(trial)
    runs = trial.user_attrs.get("runs", plan.runs_per_trial)
    finished = trial.user_attrs.get("finished_runs", "-")
    meaning = f"weighted mean of |reached - target| / scale over the table below, {plan.source}"
    head = f"Best trial {trial.number}: value {trial.value:.4f}"
    if d is None:
        why = trial.user_attrs.get("error", "no run was scored")
        return f"{head}, no distance D ({why})."
    if not gated(plan, trial):
        return (f"{head} = its distance D ({meaning}); {finished} of its {runs} runs "
                f"finished (finish_gate {plan.gate.finished:g} passed).")
    progress = trial.user_attrs.get("progress")
    score = (f"gate_offset {plan.gate.offset:g} + 1 - mean progress" if progress is None else
             f"gate_offset {plan.gate.offset:g} + 1 - mean progress {float(progress):.4f}")
    needed = math.ceil(plan.gate.finished * runs - 1e-9)
    return (f"{head} is the finishing gate's score, not a distance: only {finished} of its "
            f"{runs} runs finished, fewer than the {needed} finish_gate "
            f"{plan.gate.finished:g} asks, so it scores {score}. Its distance D = {d:.4f} "
            f"({meaning}).")


def targets_markdown(plan: CalibrationPlan, trial: Any) -> str:
    lines = [
        f"# Calibration {plan.name}: best trial {trial.number}",
        "",
        value_summary(plan, trial),
        "",
        "| target | summary field | stat | target | best trial | error | weight |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in target_rows(trial):
        lines.append(f"| {row['name']} | `{row['field']}` | {row['stat']} | {_fmt(row['value'])} "
                     f"| {_fmt(row['reached'])} | {row['error']:.3f} | {row['weight']:g} |")
    return "\n".join(lines) + "\n"


def value_fields(plan: CalibrationPlan, trial: Any) -> dict[str, Any]:
    """The trial's value, what it is ("distance" or "finish_gate") and its distance D."""
    return {"value": trial.value, "value_is": "finish_gate" if gated(plan, trial) else
            "distance", "distance": trial_distance(trial)}


def write_best(plan: CalibrationPlan, study: Any, out: Path, command: str) -> str | None:
    """Write OUT/best/ from the study's best complete trial; its table (None: no such trial)."""
    try:
        trial = study.best_trial
    except ValueError:
        return None
    folder = out / BEST_DIR
    d = trial_distance(trial)
    kind = "the finishing gate's score" if gated(plan, trial) else "its distance D"
    header = (f"Calibrated by `{command}`: {trial_id(trial.number)} of study "
              f"{out / 'study.db'} (plan {plan.hash}), value {trial.value:.4f} ({kind}), "
              f"distance D {'-' if d is None else f'{d:.4f}'}.\n"
              "The base file follows with the calibrated values in place.")
    for file, text in best_files(plan, trial, header).items():
        path = folder / file
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    table = targets_markdown(plan, trial)
    (folder / "targets.md").write_text(table)
    (folder / "targets.json").write_text(json.dumps(
        {"trial": trial.number, **value_fields(plan, trial), "targets": target_rows(trial)},
        indent=2))
    (folder / "trial.json").write_text(json.dumps({
        "trial": trial.number, **value_fields(plan, trial), "command": command,
        "calibration_file": plan.source, "plan_hash": plan.hash, "study": str(out / "study.db"),
        "sampled": trial.params, "values": resolve(plan.parameters, trial.params),
        "finished_runs": trial.user_attrs.get("finished_runs"),
        "runs_per_trial": plan.runs_per_trial,
    }, indent=2))
    return table
