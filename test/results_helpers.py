"""A results dir as `idiotypic experiment` leaves it (meta.json, results.jsonl) for reports."""

from __future__ import annotations

import json
from pathlib import Path


def write_results(folder: Path, protocol: str, report: list[str], records: list[dict],
                  phi: float) -> Path:
    """`records`: results.jsonl lines (run_id, status, spec, result, ...), written in order,
    which is also the protocol's planned order (meta run_ids, as `idiotypic experiment`)."""
    folder.mkdir(parents=True)
    meta = {"format": 1, "protocol": protocol, "protocol_hash": "x", "report": report,
            "phi": phi, "n_runs": len(records), "run_ids": [r["run_id"] for r in records]}
    (folder / "meta.json").write_text(json.dumps(meta))
    (folder / "results.jsonl").write_text("\n".join(json.dumps(r) for r in records) + "\n")
    return folder
