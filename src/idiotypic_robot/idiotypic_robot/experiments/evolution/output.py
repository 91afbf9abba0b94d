"""What an evolution leaves in OUT/: generation checkpoints, per-generation stats, the plot and
the best matrix as a paratope CSV.

    generations/gen-NNNN.json  one per evaluated generation (population, fitness, each
                               individual's run scores, the generator state after breeding it)
    stats.csv, stats.json      best / mean / median / worst fitness per generation
    fitness.png                best, mean and best-so-far fitness per generation
    best.csv, best.json        the fittest matrix met so far (a paratope CSV `idiotypic run
                               --paratope` and protocols accept) and where it came from

Every file is written whole to a temporary name, fsynced and renamed over the old one, so a
kill leaves either the old file or the new one.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from idiotypic_robot.core.tables import write_matrix
from idiotypic_robot.errors import InputError
from idiotypic_robot.params.files import read_text

GENERATIONS_DIR = "generations"
STATS_FIELDS = ("generation", "best", "mean", "median", "worst", "failed", "best_so_far",
                "best_so_far_id")


def atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise InputError(f"{path}: cannot write ({exc.strerror})") from None


def generation_path(out: Path, generation: int) -> Path:
    return out / GENERATIONS_DIR / f"gen-{generation:04d}.json"


def write_generation(out: Path, record: dict[str, Any]) -> None:
    atomic_write(generation_path(out, record["generation"]),
                 json.dumps(record, indent=1, allow_nan=False))


def read_generations(out: Path) -> list[dict[str, Any]]:
    """The checkpoints gen-0000 ... in order (a gap or an unreadable file is an error)."""
    folder = out / GENERATIONS_DIR
    records = []
    while True:
        path = generation_path(out, len(records))
        if not path.is_file():
            break
        try:
            records.append(json.loads(read_text(path)))
        except ValueError as exc:
            raise InputError(f"{path}: unreadable checkpoint ({exc}); use another --out") \
                from None
    extra = sorted(p.name for p in folder.glob("gen-*.json")) if folder.is_dir() else []
    if len(extra) != len(records):
        raise InputError(f"{folder}: checkpoints {extra} are not gen-0000 ... in sequence")
    return records


def generation_stats(fitness: Sequence[float | None]) -> dict[str, Any]:
    values = [f for f in fitness if f is not None]
    if not values:
        return {"best": None, "mean": None, "median": None, "worst": None,
                "failed": len(fitness)}
    return {"best": min(values), "mean": float(np.mean(values)),
            "median": float(np.median(values)), "worst": max(values),
            "failed": len(fitness) - len(values)}


def best_so_far(records: Sequence[dict[str, Any]]) -> dict[str, Any] | None:
    """The fittest individual of all generations (ties: the earliest)."""
    best = None
    for rec in records:
        for index, value in enumerate(rec["fitness"]):
            if value is not None and (best is None or value < best["fitness"]):
                best = {"fitness": value, "generation": rec["generation"], "individual": index,
                        "id": rec["ids"][index], "matrix": rec["population"][index],
                        "runs": rec["evaluations"][index]["runs"]}
    return best


def stats_rows(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for k, rec in enumerate(records):
        best = best_so_far(records[: k + 1])
        rows.append({"generation": rec["generation"], **generation_stats(rec["fitness"]),
                     "best_so_far": best["fitness"] if best else None,
                     "best_so_far_id": best["id"] if best else None})
    return rows


def plot_fitness(path: Path, rows: Sequence[dict[str, Any]], title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def series(key: str) -> list[float]:
        return [float("nan") if r[key] is None else r[key] for r in rows]

    xs = [r["generation"] for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(xs, series("mean"), marker="o", label="population mean")
    ax.plot(xs, series("best"), marker="o", label="generation best")
    ax.plot(xs, series("best_so_far"), color="k", lw=1, ls="--", label="best so far")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness: mean S over the training runs (lower is better)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    os.replace(tmp, path)


def write_outputs(out: Path, plan: Any, records: Sequence[dict[str, Any]], command: str) -> None:
    """stats.csv/json, fitness.png, best.csv/json from the checkpoints so far."""
    rows = stats_rows(records)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=STATS_FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(out / "stats.csv", buffer.getvalue())
    atomic_write(out / "stats.json", json.dumps({"plan": plan.name, "plan_hash": plan.hash,
                                                 "generations": rows}, indent=1))
    plot_fitness(out / "fitness.png", rows,
                 f"{plan.name}: {plan.system}, worlds {', '.join(plan.worlds)}, "
                 f"seeds {', '.join(map(str, plan.seeds))}")
    best = best_so_far(records)
    if best is None:
        return
    header = (
        f"Evolved starting paratope: the fittest of `{command}` (plan {plan.hash}):\n"
        f"generation {best['generation']}, individual {best['individual']} (matrix "
        f"{best['id']}), fitness {best['fitness']:.4f} = mean S over {plan.system} runs in "
        f"{', '.join(plan.worlds)} with seeds {', '.join(map(str, plan.seeds))}.\n"
        "Rows antibodies 0-15, columns antigens 0-7."
    )
    tmp = out / ".best.csv.tmp"
    write_matrix(tmp, np.asarray(best["matrix"]), header)
    os.replace(tmp, out / "best.csv")
    atomic_write(out / "best.json", json.dumps(
        {**{k: v for k, v in best.items() if k != "matrix"}, "command": command,
         "plan": plan.name, "plan_hash": plan.hash, "source": plan.source,
         "system": plan.system, "worlds": plan.worlds, "seeds": plan.seeds,
         "matrix": best["matrix"]}, indent=1))
