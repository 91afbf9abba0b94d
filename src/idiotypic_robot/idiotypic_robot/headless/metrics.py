"""Run measures of SPEC section 7 computed from the list of selections of one run.

A selection is a dict with at least: period, dominant, stage1_winner, winner, reward
(reward None if the run ended before the action was scored). The same function serves the
headless run, the node graph and bag reports, so their numbers agree by construction.
The trajectory's rows (TRAJECTORY_COLUMNS) are described, checked and read here too.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

from idiotypic_robot.core.antigens import STALL_ANTIGENS
from idiotypic_robot.core.idiotope import VARIABLE as VARIABLE_IDIOTOPE
from idiotypic_robot.core.tables import read_yaml
from idiotypic_robot.errors import InputError
from idiotypic_robot.paths import config_path

TRAJECTORY_DECIMALS = 4  # [t, x, y, yaw] of a trajectory point are rounded to this
# A trajectory row per control tick: the pose after the tick's step, the antibody in control
# and 1 if the contact model refused (part of) the step (Simulator.refused), else 0. Rows of a
# graph run or a bag's rebuilt summary (the topics carry no refused flag), and of runs made
# before the column, have the first five only: whether their moves were refused is unknown.
TRAJECTORY_COLUMNS = ("t", "x", "y", "yaw", "antibody", "refused")
REFUSED_COLUMN = TRAJECTORY_COLUMNS.index("refused")
TRAJECTORY_WIDTHS = (REFUSED_COLUMN, len(TRAJECTORY_COLUMNS))  # without, with the refused flag


@dataclass(frozen=True, slots=True)
class ScoreParams:
    phi: float
    good_score: float
    bad_score: float

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> "ScoreParams":
        path = Path(path) if path is not None else config_path("score.yaml")
        data = read_yaml(path) or {}
        values = {}
        for key in ("phi", "good_score", "bad_score"):
            value = data.get(key)
            if isinstance(value, bool) or not isinstance(value, int | float) or value <= 0:
                raise InputError(f"{path}: {key}: {value!r} must be a number > 0")
            values[key] = float(value)
        if not values["good_score"] < values["bad_score"]:
            raise InputError(f"{path}: good_score {values['good_score']} must be < bad_score")
        return cls(**values)


def score(t: float, stalls: int, phi: float) -> float:
    """S = (phi n_s + t) / 2 (eq. 16)."""
    return (phi * stalls + t) / 2.0


def percent(part: int, whole: int) -> float | None:
    return 100.0 * part / whole if whole else None


def is_stall(selection: dict) -> bool:
    return selection["dominant"] in STALL_ANTIGENS


def rates(selections: Sequence[dict], previous: dict[int, int | None]) -> dict[str, float | None]:
    """Success, change, idiotypic difference and success-when-different rates (percent)."""
    scored = [s for s in selections if s.get("reward") is not None]
    changes = [previous[s["period"]] for s in selections if previous[s["period"]] is not None]
    changed = sum(
        1
        for s in selections
        if previous[s["period"]] is not None and s["winner"] != previous[s["period"]]
    )
    different = [s for s in scored if s["winner"] != s["stage1_winner"]]
    return {
        "reinforcement_success": percent(sum(s["reward"] > 0 for s in scored), len(scored)),
        "change": percent(changed, len(changes)),
        "idiotypic_difference": percent(
            sum(s["winner"] != s["stage1_winner"] for s in selections), len(selections)
        ),
        "difference_success": percent(sum(s["reward"] > 0 for s in different), len(different)),
    }


def stall_sequences(selections: Sequence[dict]) -> list[list[dict]]:
    """Maximal runs of consecutive stall periods."""
    runs: list[list[dict]] = []
    current: list[dict] = []
    last_period = None
    for s in selections:
        if is_stall(s) and current and last_period is not None and s["period"] == last_period + 1:
            current.append(s)
        elif is_stall(s):
            if current:
                runs.append(current)
            current = [s]
        else:
            if current:
                runs.append(current)
            current = []
        last_period = s["period"]
    if current:
        runs.append(current)
    return runs


def long_sequence(run: list[dict]) -> dict[str, Any]:
    """One stall sequence of more than one period, as the paper analyses them."""
    winners = [s["winner"] for s in run]
    transitions = len(winners) - 1
    last = run[-1]
    ended_by_difference = last["winner"] != last["stage1_winner"]
    untried = last["winner"] not in winners[:-1]
    return {
        "start_period": run[0]["period"],
        "length": len(run),
        "antibodies": winners,
        "repeats": len(winners) - len(set(winners)),
        "change_rate": percent(sum(a != b for a, b in pairwise(winners)), transitions),
        "ended_by_difference": ended_by_difference,
        "untried_success": bool(
            ended_by_difference and untried and (last.get("reward") or 0.0) > 0.0
        ),
    }


def _row_number(v: Any, finite: bool) -> bool:
    return (isinstance(v, int | float) and not isinstance(v, bool)
            and (not finite or math.isfinite(v)))


def check_trajectory(traj: Any, source: str, *, finite: bool = True) -> list[list[float]]:
    """A summary's `trajectory`, checked: rows of the five or six TRAJECTORY_COLUMNS, all of
    one width, numbers (finite ones if `finite`), the refused flag 0 or 1 (one-line InputError).
    """
    if not isinstance(traj, list):
        raise InputError(f"{source}: key 'trajectory' missing or not a list")
    shape = " or ".join("[" + ", ".join(TRAJECTORY_COLUMNS[:n]) + "]" for n in TRAJECTORY_WIDTHS)
    for i, row in enumerate(traj):
        if (not isinstance(row, list) or len(row) not in TRAJECTORY_WIDTHS
                or not all(_row_number(v, finite) for v in row)):
            raise InputError(f"{source}: key 'trajectory[{i}]' must be {shape}, got {row!r}")
        if len(row) != len(traj[0]):
            raise InputError(f"{source}: key 'trajectory[{i}]' has {len(row)} columns, "
                             f"'trajectory[0]' {len(traj[0])}: one width throughout")
        if len(row) > REFUSED_COLUMN and row[REFUSED_COLUMN] not in (0, 1):
            raise InputError(f"{source}: key 'trajectory[{i}]' refused flag must be 0 or 1, "
                             f"got {row[REFUSED_COLUMN]!r}")
    return traj


def refused_flags(traj: Sequence[Sequence[float]]) -> list[int] | None:
    """The refused flag (0/1) of every row, or None if the rows have no refused column (an
    empty trajectory has none either: nothing says a flag was recorded)."""
    if not traj or len(traj[0]) <= REFUSED_COLUMN:
        return None
    return [int(row[REFUSED_COLUMN]) for row in traj]


def mean(values: Sequence[float]) -> float | None:
    return sum(values) / len(values) if values else None


def summarise_selections(
    selections: Sequence[dict],
    *,
    t: float,
    finished: bool,
    params: ScoreParams,
) -> dict[str, Any]:
    """The summary measures of one run (what `idiotypic run --json` prints besides its lists)."""
    previous: dict[int, int | None] = {}
    last = None
    for s in selections:
        previous[s["period"]] = last
        last = s["winner"]
    stall_list = [s for s in selections if is_stall(s)]
    stalls = len(stall_list)
    sequences = [long_sequence(run) for run in stall_sequences(selections) if len(run) > 1]
    ended = [q for q in sequences if q["ended_by_difference"]]
    s_value = score(t, stalls, params.phi)
    return {
        "finished": finished,
        "t": t,
        "stalls": stalls,
        "score": s_value,
        "phi": params.phi,
        # A verdict only for a run that reached the goal: the score of an unfinished run
        # (timed out, or a recording cut short) measures how far it got, not how well.
        "good": s_value < params.good_score if finished else None,
        "bad": s_value > params.bad_score if finished else None,
        "periods": len(selections),
        "rates": {
            "overall": rates(selections, previous),
            "stalls": rates(stall_list, previous),
        },
        "stall_selections": [[s["period"], s["winner"]] for s in stall_list],
        "long_stall_sequences": sequences,
        "long_stall_summary": {
            "count": len(sequences),
            "mean_length": mean([q["length"] for q in sequences]),
            "mean_repeats": mean([q["repeats"] for q in sequences]),
            "mean_change_rate": mean(
                [q["change_rate"] for q in sequences if q["change_rate"] is not None]
            ),
            "ended_by_difference": percent(len(ended), len(sequences)),
            "untried_success": percent(sum(q["untried_success"] for q in ended), len(ended)),
        },
    }


def run_summary(
    selections: list[dict[str, Any]],
    *,
    t: float,
    finished: bool,
    world: str,
    system: str,
    seed: int,
    weak: bool,
    k1: float,
    b: float,
    k2: float,
    doorways_passed: int,
    trajectory: list[list[float]],
    final_paratope: np.ndarray,
    final_concentrations: np.ndarray,
    phi: float | None = None,
    final_idiotope: np.ndarray | None = None,
    final_pose: tuple[float, float, float] | None = None,
) -> dict[str, Any]:
    """The summary object of `idiotypic run --json` (and of `idiotypic launch --json`).

    `final_idiotope`: given for a variable idiotope only; the summary then also says
    `idiotope: variable` (a fixed-idiotope summary has neither key).
    """
    params = ScoreParams.from_yaml()
    if phi is not None:
        params = replace(params, phi=float(phi))
    out = summarise_selections(selections, t=round(float(t), 6), finished=bool(finished),
                               params=params)
    out.update(
        world=world,
        system=system,
        seed=int(seed),
        weak=bool(weak),
        k1=float(k1),
        b=float(b),
        k2=float(k2),
        doorways_passed=int(doorways_passed),
        selections=selections,
        trajectory=trajectory,
        final_paratope=np.asarray(final_paratope, dtype=float).round(6).tolist(),
        final_concentrations=np.asarray(final_concentrations, dtype=float).round(6).tolist(),
        final_pose=(None if final_pose is None
                    else [round(float(v), TRAJECTORY_DECIMALS) for v in final_pose]),
    )
    if final_idiotope is not None:
        out.update(idiotope=VARIABLE_IDIOTOPE,
                   final_idiotope=np.asarray(final_idiotope, dtype=float).round(6).tolist())
    return out
