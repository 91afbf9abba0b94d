"""A recorded run turned into numbers and pictures, with no ROS node running.

Extraction (`extract_run`) decodes the bag with its own schemas (mcap_ros2) and returns plain
lists: the trajectory from /odom, one selection per /arbiter/state (the same dict layout as
the headless runner's `selections`, so `headless.metrics.summarise_selections` scores both
identically), concentrations over time, /stall intervals, the last /run/status and the world
markers. `write_report` adds the summary JSON and three PNGs.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any

from idiotypic_robot.bag.reader import BagReader
from idiotypic_robot.errors import InputError

ODOM = "/odom"
STATE = "/arbiter/state"
STALL = "/stall"
STATUS = "/run/status"
WORLD = "/world"


@dataclass
class RunData:
    """What a bag says about one run (times in seconds of the recording's clock)."""

    trajectory: list[list[float]] = field(default_factory=list)  # [t, x, y, yaw]
    selections: list[dict[str, Any]] = field(default_factory=list)
    concentration_t: list[float] = field(default_factory=list)
    concentrations: list[list[float]] = field(default_factory=list)  # one row per period
    stall_flag_intervals: list[list[float]] = field(default_factory=list)  # [[t0, t1], ...]
    status: dict[str, Any] | None = None
    system: str | None = None
    markers: list[dict[str, Any]] = field(default_factory=list)
    period_s: float = 1.0  # arbitration period, estimated from the states
    recovery: str = ""


def _stamp(header: Any) -> float:
    return float(header.stamp.sec) + float(header.stamp.nanosec) * 1e-9


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _marker(m: Any) -> dict[str, Any]:
    p = m.pose.position
    return {
        "type": int(m.type), "action": int(m.action), "ns": m.ns, "id": int(m.id),
        "x": float(p.x), "y": float(p.y), "yaw": _yaw(m.pose.orientation),
        "sx": float(m.scale.x), "sy": float(m.scale.y),
        "color": [float(m.color.r), float(m.color.g), float(m.color.b), float(m.color.a)],
        "points": [[float(q.x), float(q.y)] for q in m.points],
    }


def extract_run(path: str | Path) -> RunData:
    """Decode the run topics of a bag into plain lists (InputError if it has no run data)."""
    data = RunData()
    pending_reward: dict[int, int] = {}  # period -> index in selections
    stall_on: float | None = None
    last_t = 0.0
    topics = [ODOM, STATE, STALL, STATUS, WORLD]
    with BagReader(path) as reader:
        for raw, msg in reader.decoded(topics):
            if raw.topic == ODOM:
                t = _stamp(msg.header)
                p = msg.pose.pose
                data.trajectory.append([t, float(p.position.x), float(p.position.y),
                                        _yaw(p.orientation)])
                last_t = max(last_t, t)
            elif raw.topic == STATE:
                t = _stamp(msg.header)
                period = int(msg.period)
                # The reward on state p scores the action chosen at period p - 1.
                prev = pending_reward.get(period - 1)
                if prev is not None and period > 0:
                    data.selections[prev]["reward"] = float(msg.reward)
                data.selections.append({
                    "period": period, "t": round(t, 6), "dominant": int(msg.dominant),
                    "stage1_winner": int(msg.stage1_winner), "winner": int(msg.winner),
                    "reward": None,
                })
                pending_reward[period] = len(data.selections) - 1
                data.concentration_t.append(t)
                data.concentrations.append([float(c) for c in msg.concentrations])
                data.system = str(msg.system)
            elif raw.topic == STALL:
                t = raw.log_time_ns * 1e-9
                if msg.data and stall_on is None:
                    stall_on = t
                elif not msg.data and stall_on is not None:
                    data.stall_flag_intervals.append([stall_on, t])
                    stall_on = None
            elif raw.topic == STATUS:
                data.status = {
                    "finished": bool(msg.finished), "timed_out": bool(msg.timed_out),
                    "time": float(msg.time), "stalls": int(msg.stalls), "room": str(msg.room),
                    "doorways_passed": int(msg.doorways_passed),
                }
            elif raw.topic == WORLD:
                data.markers = [_marker(m) for m in msg.markers]
        present = {c.topic for c in reader.channels.values()}
        assert reader.recovery is not None
        data.recovery = reader.recovery.describe()
    if STATE not in present:
        raise InputError(f"bag {path}: no {STATE} topic, so no selections to report")
    if stall_on is not None:
        data.stall_flag_intervals.append([stall_on, max(stall_on, last_t)])
    if len(data.concentration_t) > 1:
        gaps = sorted(b - a for a, b in pairwise(data.concentration_t))
        data.period_s = gaps[len(gaps) // 2] or 1.0
    return data


def run_time(data: RunData) -> float:
    """t of the summary: the run status time if recorded, else the last state or pose."""
    if data.status is not None:
        return round(data.status["time"], 6)
    times = [s["t"] for s in data.selections[-1:]] + [p[0] for p in data.trajectory[-1:]]
    return round(max(times), 6) if times else 0.0


def summary(data: RunData) -> dict[str, Any]:
    """The same summary object as `idiotypic run` (lead's metrics), plus bag provenance."""
    from idiotypic_robot.headless.metrics import ScoreParams, summarise_selections

    finished = bool(data.status and data.status["finished"])
    out = summarise_selections(data.selections, t=run_time(data), finished=finished,
                               params=ScoreParams.from_yaml())
    out.update(system=data.system, selections=data.selections,
               trajectory=[[round(v, 4) for v in p] for p in data.trajectory],
               final_concentrations=data.concentrations[-1] if data.concentrations else None)
    if data.status is not None:
        out["doorways_passed"] = data.status["doorways_passed"]
    return out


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


def plot_trajectory(data: RunData, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 7))
    _draw_markers(ax, data.markers)
    if data.trajectory:
        xs = [p[1] for p in data.trajectory]
        ys = [p[2] for p in data.trajectory]
        ax.plot(xs, ys, color="tab:blue", lw=1.2, label="odometry")
        ax.plot(xs[:1], ys[:1], "go", label="start")
        ax.plot(xs[-1:], ys[-1:], "rx", label="end")
        ax.legend(loc="best")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, odom)")
    ax.set_ylabel("y (m, odom)")
    ax.set_title("Trajectory on the world map")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def _antibody_names() -> list[str]:
    try:
        import yaml

        from idiotypic_robot.paths import config_path

        data = yaml.safe_load(config_path("antibodies.yaml").read_text())
        items = data.get("antibodies", data) if isinstance(data, dict) else data
        names = [str(a.get("name", a.get("id"))) for a in items]
        return names if len(names) == 16 else [str(i) for i in range(16)]
    except Exception:  # labels only: fall back to numbers
        return [str(i) for i in range(16)]


def plot_timeline(data: RunData, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from idiotypic_robot.headless.metrics import is_stall

    fig, ax = plt.subplots(figsize=(10, 4))
    period = data.period_s
    first = True
    for s in data.selections:
        if is_stall(s):
            ax.axvspan(s["t"], s["t"] + period, color="tab:red", alpha=0.2, lw=0,
                       label="stall period" if first else None)
            first = False
    ts = [s["t"] for s in data.selections]
    ax.step(ts, [s["winner"] for s in data.selections], where="post", color="black", lw=1,
            label="selected antibody")
    diff = [s for s in data.selections if s["winner"] != s["stage1_winner"]]
    ax.plot([s["t"] for s in diff], [s["winner"] for s in diff], "o", color="tab:orange",
            ms=3, label="idiotypic difference")
    ax.set_yticks(range(16), _antibody_names(), fontsize=7)
    ax.set_xlabel("time (s)")
    ax.set_title("Antibody timeline")
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def plot_concentrations(data: RunData, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4))
    names = _antibody_names()
    for i in range(len(data.concentrations[0]) if data.concentrations else 0):
        ax.plot(data.concentration_t, [row[i] for row in data.concentrations], lw=0.8,
                label=names[i] if i < len(names) else str(i))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("concentration")
    ax.set_title("Antibody concentrations")
    if data.concentrations:
        ax.legend(ncol=4, fontsize=6, loc="upper right")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def write_report(bag: str | Path, out_dir: str | Path) -> dict[str, Path]:
    """summary.json plus trajectory.png, timeline.png, concentrations.png in `out_dir`."""
    data = extract_run(bag)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out {out}: cannot create ({exc.strerror})") from None
    files = {
        "summary": out / "summary.json",
        "trajectory": out / "trajectory.png",
        "timeline": out / "timeline.png",
        "concentrations": out / "concentrations.png",
    }
    files["summary"].write_text(json.dumps(summary(data), indent=2) + "\n")
    plot_trajectory(data, files["trajectory"])
    plot_timeline(data, files["timeline"])
    plot_concentrations(data, files["concentrations"])
    return files
