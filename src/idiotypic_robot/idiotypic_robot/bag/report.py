"""A recorded run turned into numbers and pictures, with no ROS node running (no rclpy).

Extraction (`extract_run`) decodes the bag with its own schemas (mcap_ros2) and feeds
/arbiter/state, /odom and /run/status to `topics.run.RunTopics`, the very code that
turns the live topics into `idiotypic launch`'s summary, so a recorded run's report equals the
summary printed when it ran (`headless.metrics.run_summary`). World name and seed come from the
bag's `idiotypic_run` metadata (written by `idiotypic launch --record`). `write_report` adds
three PNGs: trajectory on the world map, antibody timeline, concentrations.

A report says what it read: `summary.json` carries `complete` (the file was finalised and read
whole, the run's end is in it, nothing went wrong during the run and the bag holds every
message the sim said it published) with the reasons when it is false, and `recording` (bytes
and time span read, gaps skipped). An incomplete report, like any unfinished run, gives no
good/bad verdict.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any

from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.bag.writer import RUN_METADATA
from idiotypic_robot.errors import InputError
from idiotypic_robot.outputs import write_output
from idiotypic_robot.topics.clock import PHASE_ARBITRATE, to_ns
from idiotypic_robot.topics.names import ARBITER_STATE as STATE
from idiotypic_robot.topics.names import ODOM, STALL, WORLD
from idiotypic_robot.topics.names import RUN_STATUS as STATUS
from idiotypic_robot.topics.quaternion import yaw_of
from idiotypic_robot.topics.run import RunTopics


@dataclass
class RunData:
    """What a bag says about one run (times in seconds of the recording's clock)."""

    run: RunTopics  # fed with the bag's messages
    metadata: dict[str, str] = field(default_factory=dict)  # the `idiotypic_run` record
    concentration_t: list[float] = field(default_factory=list)
    concentrations: list[list[float]] = field(default_factory=list)  # one row per period
    stall_flag_intervals: list[list[float]] = field(default_factory=list)  # [[t0, t1], ...]
    markers: list[dict[str, Any]] = field(default_factory=list)
    recovery: Any = None  # bag.reader_types.Recovery: what the scan of the file read
    counts: dict[str, int] = field(default_factory=dict)  # messages in the bag per topic

    @property
    def selections(self) -> list[dict[str, Any]]:
        return self.run.selections()

    @property
    def trajectory(self) -> list[list[float]]:
        """[t, x, y, yaw, winner] after each step (as `idiotypic run` records it)."""
        return self.run.trajectory()

    @property
    def status(self) -> Any:
        return self.run.status

    @property
    def period_s(self) -> float:
        return self.run.every / self.run.clock_rate()

    @property
    def sensor_rate(self) -> str:
        """sim_node's sensor_rate when the run was recorded (bags without it: every tick)."""
        from idiotypic_robot.params.table import SENSOR_EVERY_TICK

        return self.metadata.get("sensor_rate") or SENSOR_EVERY_TICK

    def notes(self) -> list[str]:
        """What a reader of the report should know about how the run was recorded."""
        from idiotypic_robot.params.table import SENSOR_AT_DECISIONS

        if self.sensor_rate == SENSOR_AT_DECISIONS:
            return ["sensor topics recorded at arbitration and learning ticks only (sensor_rate "
                    "decision); /clock and /odom at every tick"]
        return []


def _marker(m: Any) -> dict[str, Any]:
    p = m.pose.position
    return {
        "type": int(m.type), "action": int(m.action), "ns": m.ns, "id": int(m.id),
        "x": float(p.x), "y": float(p.y), "yaw": yaw_of(m.pose.orientation),
        "sx": float(m.scale.x), "sy": float(m.scale.y),
        "color": [float(m.color.r), float(m.color.g), float(m.color.b), float(m.color.a)],
        "points": [[float(q.x), float(q.y)] for q in m.points],
    }


def extract_run(path: str | Path) -> RunData:
    """Decode the run topics of a bag (InputError if it has no arbiter states)."""
    data = RunData(RunTopics())
    run = data.run
    stall_on: float | None = None
    last_t = 0.0
    with BagReader(path) as reader:
        for raw, msg in reader.decoded([ODOM, STATE, STALL, STATUS, WORLD]):
            if raw.topic == ODOM:
                run.on_odom(msg)
                last_t = max(last_t, run.clock.sim_seconds(to_ns(msg.header.stamp)))
            elif raw.topic == STATE:
                run.on_state(msg)
                if msg.phase == PHASE_ARBITRATE:
                    data.concentration_t.append(
                        run.clock.sim_seconds(to_ns(msg.header.stamp)))
                    data.concentrations.append([float(c) for c in msg.concentrations])
            elif raw.topic == STALL:
                t = run.clock.sim_seconds(raw.log_time_ns)
                if msg.data and stall_on is None:
                    stall_on = t
                elif not msg.data and stall_on is not None:
                    data.stall_flag_intervals.append([stall_on, t])
                    stall_on = None
            elif raw.topic == STATUS:
                run.on_status(msg)
            elif raw.topic == WORLD:
                data.markers = [_marker(m) for m in msg.markers]
        present = {c.topic for c in reader.channels.values()}
        data.metadata = dict(reader.metadata.get(RUN_METADATA, {}))
        info = reader.info()
        data.counts = {t: i.count for t, i in info.topics.items()}
        data.recovery = info.recovery
    if STATE not in present or run.last_state is None:
        raise InputError(f"bag {path}: no {STATE} messages, so no selections to report")
    if stall_on is not None:
        data.stall_flag_intervals.append([stall_on, max(stall_on, last_t)])
    return data


def summary(data: RunData) -> dict[str, Any]:
    """The summary object `idiotypic run --json` / `idiotypic launch --json` print.

    A bag cut short (no /run/status) uses the last arbitration time as t, unfinished; a bag
    without run metadata has world and seed null.
    """
    from types import SimpleNamespace

    run = data.run
    if run.status is None:
        last = data.selections[-1]["t"] if run.arbitrations else 0.0
        run.status = SimpleNamespace(time=last, finished=False, doorways_passed=0,
                                     synthetic=True)
    meta = data.metadata
    seed = meta.get("seed", "")
    out = run.summary(meta.get("world", ""), int(seed) if seed.lstrip("-").isdigit() else 0)
    if "world" not in meta:
        out["world"] = None
    if not seed.lstrip("-").isdigit():
        out["seed"] = None
    reasons = incomplete_reasons(data)
    out["complete"] = not reasons
    out["incomplete"] = reasons
    if data.recovery is not None:
        out["recording"] = data.recovery.to_json()
    if reasons:
        out["good"] = out["bad"] = None
    return out


def incomplete_reasons(data: RunData) -> list[str]:
    """Why the bag does not hold the whole run ([] = it does)."""
    reasons = []
    rec = data.recovery
    if rec is not None and not rec.complete:
        reasons.append(f"the file was not read whole: {rec.describe()}")
    status = data.run.status
    if getattr(status, "synthetic", False):
        reasons.append("the bag has no /run/status")
    elif status is None or not (status.finished or getattr(status, "timed_out", False)):
        t = f" (last status at t = {status.time:.1f} s)" if status is not None else ""
        reasons.append(f"the end of the run is not in the bag{t}")
    error = getattr(status, "error", "") if status is not None else ""
    if error:
        reasons.append(f"the run ended with an error: {error}")
    topics = list(getattr(status, "published_topics", []) or [])
    sent = list(getattr(status, "published_counts", []) or [])
    for topic, n in zip(topics, sent, strict=False):
        got = data.counts.get(topic, 0)
        if got != n:
            reasons.append(f"the bag holds {got} of the {n} {topic} messages the sim published")
    return reasons


# -- plots --------------------------------------------------------------------------------------

def _draw_markers(ax: Any, markers: list[dict[str, Any]]) -> None:
    from matplotlib.patches import Circle, Rectangle
    from matplotlib.transforms import Affine2D

    for m in markers:
        colour = tuple(m["color"][:3]) if m["color"][3] > 0 else (0.2, 0.2, 0.2)
        kind = m["type"]
        if kind in (4, 5) and m["points"]:  # LINE_STRIP, LINE_LIST
            pts = m["points"]
            pairs = list(zip(pts[::2], pts[1::2], strict=False)) if kind == 5 else \
                list(pairwise(pts))
            for a, b in pairs:
                ax.plot([a[0], b[0]], [a[1], b[1]], color=colour, lw=1.5)
        elif kind == 1:  # CUBE: a rotated rectangle centred on the pose
            rect = Rectangle((-m["sx"] / 2, -m["sy"] / 2), m["sx"], m["sy"], color=colour,
                             alpha=0.8)
            rect.set_transform(Affine2D().rotate(m["yaw"]).translate(m["x"], m["y"])
                               + ax.transData)
            ax.add_patch(rect)
        elif kind in (2, 3):  # SPHERE, CYLINDER
            ax.add_patch(Circle((m["x"], m["y"]), max(m["sx"], 0.05) / 2, color=colour))
        elif kind == 9:  # TEXT_VIEW_FACING: skip labels
            continue
        else:
            ax.plot([m["x"]], [m["y"]], "s", color=colour, ms=3)


def _world_of(data: RunData) -> Any:
    """The world the bag's run metadata names (its file), or None if it cannot be loaded."""
    from idiotypic_robot.sim import load_world

    path = data.metadata.get("world_file")
    if not path or not Path(path).is_file():
        return None
    try:
        return load_world(path)
    except InputError:
        return None


def plot_trajectory(data: RunData, out: Path) -> None:
    """The run on the world map, as `idiotypic render` draws it: the world from the world
    file of the run metadata (else the /world markers the bag holds)."""
    from idiotypic_robot import pictures

    world = _world_of(data)
    if world is not None:
        fig, ax = pictures.map_figure(world.bounds)
        pictures.draw_world(ax, world)
        title = world.name
    else:
        fig, ax = pictures.pyplot().subplots(figsize=(7, 7))
        _draw_markers(ax, data.markers)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m, odom)")
        ax.set_ylabel("y (m, odom)")
        title = "Trajectory on the /world markers"
    stalls = pictures.draw_run(ax, data.trajectory, data.selections, _antibody_names())
    ax.set_title(f"{title} - t = {data.trajectory[-1][0] if data.trajectory else 0.0:.1f} s, "
                 f"stalls = {stalls}")
    pictures.map_legend(ax)
    pictures.save(fig, out)


def _antibody_names() -> list[str]:
    from idiotypic_robot.core.tables import read_antibodies

    return list(read_antibodies().names)


def plot_timeline(data: RunData, out: Path) -> None:
    from idiotypic_robot import pictures

    pictures.plot_timeline(out, data.selections, data.period_s, _antibody_names())


def plot_concentrations(data: RunData, out: Path) -> None:
    from idiotypic_robot import pictures

    last = data.run.last_state
    pictures.plot_concentrations(out, data.concentration_t, data.concentrations,
                                 _antibody_names(), [s["winner"] for s in data.selections],
                                 None if last is None else str(last.system))


def write_report(bag: str | Path, out_dir: str | Path, data: RunData | None = None
                 ) -> tuple[dict[str, Path], Any]:
    """summary.json plus trajectory.png, timeline.png, concentrations.png in `out_dir`; the
    files and what the scan of the bag read (bag.reader_types.Recovery). `data`: the bag's
    extract_run, if already made."""
    from idiotypic_robot.core.files import output_dir

    data = data if data is not None else extract_run(bag)
    out = output_dir(out_dir)
    files = {
        "summary": out / "summary.json",
        "trajectory": out / "trajectory.png",
        "timeline": out / "timeline.png",
        "concentrations": out / "concentrations.png",
    }
    write_output(files["summary"], json.dumps(summary(data), indent=2) + "\n", "summary")
    plot_trajectory(data, files["trajectory"])
    plot_timeline(data, files["timeline"])
    plot_concentrations(data, files["concentrations"])
    return files, data.recovery
