"""Keep a running (or finished) calibration study in the checkout: a consistent copy of its
study.db (sqlite's online backup, safe while the study writes) and trials.md, every trial.

    .venv/bin/python scripts/calibration_snapshot.py results/calibration-s1-raster \
        docs/calibration/s1-raster

`idiotypic calibrate CALIBRATION --out DIR --resume` continues a study from such a copy put
back as DIR/study.db (with DIR/trials/ if the trials' run records are wanted too), as long as
the calibration file and its base config files are unchanged.
"""

from __future__ import annotations

import json
import sqlite3
import sys
from pathlib import Path

import optuna

COLUMNS = ("world_scale", "doorway_width", "realtime_standin", "zero_match")


def backup(source: Path, dest: Path) -> None:
    dest.parent.mkdir(parents=True, exist_ok=True)
    src = sqlite3.connect(f"file:{source}?mode=ro", uri=True)
    out = sqlite3.connect(dest)
    with out:
        src.backup(out)
    src.close()
    out.close()


def runs_of(trials_dir: Path, number: int) -> list[dict]:
    path = trials_dir / f"trial-{number:04d}" / "results.jsonl"
    if not path.is_file():
        return []
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return [r["result"] for r in rows if r.get("status") == "ok"]


def trials_table(db: Path, out_dir: Path, name: str) -> str:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.load_study(study_name=name, storage=f"sqlite:///{db}")
    head = ["trial", "state", "value", "runs", "finished", "progress", "D", *COLUMNS]
    lines = [f"# Calibration {name}: every trial", "",
             f"Made from `{db}` by scripts/calibration_snapshot.py from `{out_dir}`. value: the "
             "study's objective (D through the finishing gate, else 10 + 1 - mean progress; a "
             "pruned trial's value at its last rung); runs: runs recorded; finished: those that "
             "reached the goal; progress: mean route progress; D: distance to the target table.",
             "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for t in study.get_trials(deepcopy=False):
        runs = runs_of(out_dir / "trials", t.number)
        ua = t.user_attrs

        def num(v: object) -> str:
            return f"{v:.3f}" if isinstance(v, float) else ("-" if v is None else str(v))

        cells = [str(t.number), t.state.name.lower(), num(t.value), str(len(runs)),
                 str(sum(bool(r.get("finished")) for r in runs)), num(ua.get("progress")),
                 num(ua.get("distance")), *(num(t.params.get(c)) for c in COLUMNS)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: calibration_snapshot.py STUDY_DIR DEST_DIR", file=sys.stderr)
        return 2
    out_dir, dest = Path(argv[0]), Path(argv[1])
    source = out_dir / "study.db"
    if not source.is_file():
        print(f"{source}: no study there", file=sys.stderr)
        return 2
    backup(source, dest / "study.db")
    plan = out_dir / "calibration.yaml"
    name = "study"
    if plan.is_file():
        import yaml

        name = str(yaml.safe_load(plan.read_text())["name"])
        (dest / "calibration.yaml").write_text(plan.read_text())
    (dest / "trials.md").write_text(trials_table(dest / "study.db", out_dir, name))
    print(f"{dest}: study.db, calibration.yaml, trials.md")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
