"""Regenerate test/data/pinned_runs.json: whole-run fingerprints the suite holds the code to.

Each pinned run is a headless run (`HeadlessRun`) reduced to
- its summary exactly as `idiotypic run --json` prints it, without the trajectory list;
- sha256 of every tick's true pose and velocity at full float64 precision (struct-packed);
- sha256 of every SensorFrame the loop sensed (laser and sonar bytes, blobs, stall flag).
Each pinned trace is a `Simulator` driven by seeded random commands that senses every tick
(as the node graph does) and records the goal blob area: it covers the sensor noise stream and
the goal test on ticks the headless loop never senses.

test/test_sim_pinned.py asserts today's code reproduces this file exactly. Regenerate it only
when a change of results is intended (e.g. a new contact model), say so in the commit, and
never to make a speed change pass:

    .venv/bin/python scripts/pin_runs.py            # rewrite the file
    .venv/bin/python scripts/pin_runs.py --check    # compare only (exit 1 on a difference)
"""

from __future__ import annotations

import hashlib
import json
import struct
import sys
from pathlib import Path
from typing import Any

import numpy as np

from idiotypic_robot.argparsing import Parser
from idiotypic_robot.core.sensing import SensorFrame
from idiotypic_robot.headless.runner import HeadlessRun, RunConfig
from idiotypic_robot.paths import config_path, world_path
from idiotypic_robot.sim import SimParams, Simulator, load_world

ROOT = Path(__file__).resolve().parents[1]
PIN_FILE = ROOT / "test" / "data" / "pinned_runs.json"

# (world, system, paratope, seed, timeout s); the first finishes (goal test, blocked doorways).
RUNS: tuple[tuple[str, str, str, int, float | None], ...] = (
    ("maze.yaml", "S1", "P2", 150, None),  # test/graph_helpers.FINISHING_RUN
    ("maze.yaml", "S1", "P1", 1, 200.0),
    ("maze.yaml", "S3", "P3", 2, 200.0),
    ("maze.yaml", "S2", "P4", 3, 150.0),
    ("mirror.yaml", "S1", "P5", 4, 150.0),
    ("mirror.yaml", "S3", "P1", 5, 150.0),
)
# (world, seed, ticks): random driving, sensing every tick.
TRACES: tuple[tuple[str, int, int], ...] = (("maze.yaml", 7, 1500), ("mirror.yaml", 8, 1000))
TRACE_COMMAND_EVERY = 10  # ticks a random command is held
TRACE_SPEED = ((-0.3, 1.0), (-1.2, 1.2))  # uniform ranges of v (m/s) and w (rad/s)


def frame_bytes(frame: SensorFrame) -> bytes:
    blobs = [(b.color, b.area, b.x, b.y, b.left, b.right, b.top, b.bottom, b.range)
             for b in frame.blobs]
    return (frame.ranges.tobytes() + frame.rear.tobytes() + bytes([frame.stalled])
            + repr(blobs).encode() + struct.pack("<3d", *frame.pose))


def pin_run(world: str, system: str, paratope: str, seed: int,
            timeout: float | None) -> dict[str, Any]:
    config = RunConfig(world=str(world_path(world)), system=system,
                       paratope=str(config_path("paratope", f"{paratope}.csv")), seed=seed,
                       timeout=timeout)
    run = HeadlessRun(config)
    sim = run.sim
    poses, frames = hashlib.sha256(), hashlib.sha256()
    sense = sim.sense
    n_frames = 0

    def hashed_sense() -> SensorFrame:
        nonlocal n_frames
        frame = sense()
        frames.update(frame_bytes(frame))
        n_frames += 1
        return frame

    sim.sense = hashed_sense  # type: ignore[method-assign]
    while not sim.finished and sim.time < run.timeout - 1e-9:
        run.tick()
        poses.update(struct.pack("<5d", *sim.pose, *sim.velocity))
    summary = run.summary()
    summary.pop("trajectory")
    return {
        "run": {"world": world, "system": system, "paratope": paratope, "seed": seed,
                "timeout": timeout},
        "summary": json.loads(json.dumps(summary)),
        "ticks": sim.tick,
        "pose_sha256": poses.hexdigest(),
        "frames_sensed": n_frames,
        "frame_sha256": frames.hexdigest(),
    }


def pin_trace(world: str, seed: int, ticks: int) -> dict[str, Any]:
    params = SimParams.from_yaml()
    sim = Simulator(load_world(world_path(world), params), params, seed)
    rng = np.random.default_rng(seed)
    frames = hashlib.sha256()
    areas = []
    v = w = 0.0
    for k in range(ticks):
        if k % TRACE_COMMAND_EVERY == 0:
            v, w = rng.uniform(*TRACE_SPEED[0]), rng.uniform(*TRACE_SPEED[1])
        frames.update(frame_bytes(sim.sense()))
        areas.append(sim.goal_area())
        sim.step(v, w)
    return {
        "trace": {"world": world, "seed": seed, "ticks": ticks},
        "frame_sha256": frames.hexdigest(),
        "goal_area_sha256": hashlib.sha256(repr(areas).encode()).hexdigest(),
        "final_pose": list(sim.pose),
        "doorways_passed": sim.doorways_passed,
    }


def compute() -> dict[str, Any]:
    return {
        "about": "whole-run fingerprints; regenerate with scripts/pin_runs.py (see its doc)",
        "runs": [pin_run(*r) for r in RUNS],
        "traces": [pin_trace(*t) for t in TRACES],
    }


def dump(data: dict[str, Any]) -> str:
    """JSON with one pinned run or trace per line (diffs show which one changed)."""
    parts = []
    for key in sorted(data):
        value = data[key]
        if isinstance(value, list):
            rows = ",\n".join(f"  {json.dumps(item, sort_keys=True)}" for item in value)
            parts.append(f"{json.dumps(key)}: [\n{rows}\n ]")
        else:
            parts.append(f"{json.dumps(key)}: {json.dumps(value)}")
    return "{\n " + ",\n ".join(parts) + "\n}\n"


def main(argv: list[str] | None = None) -> int:
    parser = Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the file only")
    args = parser.parse_args(argv)
    data = compute()
    text = dump(data)
    if args.check:
        same = PIN_FILE.read_text() == text
        print("pinned runs reproduced" if same else "pinned runs DIFFER")
        return 0 if same else 1
    PIN_FILE.parent.mkdir(parents=True, exist_ok=True)
    PIN_FILE.write_text(text)
    print(f"wrote {PIN_FILE} ({len(data['runs'])} runs, {len(data['traces'])} traces)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
