"""The simulated Pioneer P3DX in a world: its base, numpy sensors, the task's bookkeeping.

One `step(v, w)` is one control tick (params.control_dt) of `params.substeps` substeps. How the
base meets the world is sim.yaml's `contact_model`, built by sim/contacts (`make_contacts`):
"stage-2.0.1" (Stage 2.0.1's position model on its occupancy raster, which the laser and sonars
trace too), "stage-2.0.1-exact" (the same against the exact polygons), "stage" (a colliding
substep is refused) or "physics" (pymunk's contact solver, the robot slides along walls).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from idiotypic_robot.core.sensing import Blob, SensorFrame
from idiotypic_robot.sim.contacts import make_contacts
from idiotypic_robot.sim.geometry import point_in_polygon
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.sensors import blobfinder as stage_blobs
from idiotypic_robot.sim.sensors.camera import (
    max_finish_distance,
    occluded_area_bound,
    project_marker,
    project_markers,
)
from idiotypic_robot.sim.world import model as wmod
from idiotypic_robot.sim.world.files import load_world
from idiotypic_robot.sim.world.model import World

MOTION_NOISE_BATCH = 1024  # actuation-noise draws made at a time
LAG_BATCH = 1024  # sensor-lag draws made at a time
NS = 1_000_000_000


class Simulator:
    """A deterministic simulation: same world, params, seed and commands -> identical results."""

    def __init__(self, world: World, params: SimParams | None = None, seed: int = 0) -> None:
        self.world = world
        self.params = p = params if params is not None else SimParams.from_yaml()
        self.seed = int(seed)
        if self.seed < 0:
            raise ValueError("seed must be >= 0")
        self._base = make_contacts(world, p)
        self._rays = wmod.build_ray_geometry(world, 0)
        # The laser and sonars: Stage's raster where the contacts use it, else exact rays (the
        # blob finder's rays are exact either way).
        self._ranges = getattr(self._base, "raster", self._rays)
        # Actuation noise: one draw per tick from a stream of the seed (step runs once a tick).
        self._motion_rng = np.random.Generator(np.random.Philox(key=seed, counter=[0, 1, 0, 0]))
        self._motion_noise = np.empty((0, 2))
        # Command jitter (realtime_standin jitter): a stream of its own; one draw per new command.
        self._jitter_rng = np.random.Generator(np.random.Philox(key=seed, counter=[0, 2, 0, 0]))
        self._applied = (0.0, 0.0)  # the command the wheels run now
        self._pending: tuple[float, float] | None = None
        self._delay = 0
        self._last_command = (0.0, 0.0)
        # Sensor lag (realtime_standin timing): tick k's readings are those of tick k - lag_k,
        # lag_k uniform in 0..sensor_lag_ticks from a counter-based stream of the seed (one
        # block of draws per LAG_BATCH ticks), so it depends only on (seed, k).
        self._lag_max = p.sensor_lag_ticks if p.realtime_standin == "timing" else 0
        self._lags = np.zeros(LAG_BATCH, dtype=np.int64)
        self._lag_block = -1
        self._history: list[tuple[float, float, float, bool]] = []  # (x, y, yaw, stall)
        self._limits = getattr(self._base, "limits", True)
        self._robot_radius = p.robot_radius
        self._stage_camera = p.camera_model == "stage"
        # Sensor noise: one Philox keyed by the seed whose counter is set to the tick per sense
        # (the state a fresh Philox(key=seed, counter=tick) starts in: same draws, no rebuild).
        self._sense_bits = np.random.Philox(key=self.seed, counter=0)
        self._sense_state = self._sense_bits.state
        self._sense_rng = np.random.Generator(self._sense_bits)
        # Without sensor noise the draws are never used: none is made (the same frames).
        self._noisy = p.laser_noise_std > 0.0 or p.sonar_noise_std > 0.0
        self._tick = 0
        self._dt_ns = round(p.control_dt * NS)  # stamps as the ROS clock counts them
        self._passed = 0
        self._stalled = False
        self._refused = False
        self._finished = False
        order = world.room_order
        self._room = order[0]
        self._last_room = order[-1]
        self._rooms = {r.name: r.polygon for r in world.rooms}
        self._finish_reach = max_finish_distance(world.goal.marker, p, world.finish_area)
        self._frame: SensorFrame | None = None
        self._markers = (*(d.marker for d in world.doorways), world.goal.marker)
        # camera_model stage: the coloured faces (doorway markers, then the whole goal line).
        faces = (*(d.marker for d in world.doorways), wmod.goal_face(world))
        self._faces = stage_blobs.face_segments(faces)
        self._faces_key = -1  # doorways passed when _faces_now was made
        self._faces_now = self._faces
        self._face_colors = tuple(f.color_value for f in faces)
        self._goal_face = len(faces) - 1
        self._stage_reach = stage_blobs.max_finish_range(p, world.finish_area)
        self._blob_key: tuple[tuple[float, float, float], int] | None = None
        self._blob_cache: list[tuple[Blob, frozenset[int]]] = []
        half = math.radians(p.laser_fov_deg) / 2.0
        self._laser_rel = np.linspace(-half, half, p.laser_beams)
        self._laser_step = 2.0 * half / (p.laser_beams - 1) if p.laser_beams > 1 else 0.0
        k = p.sonar_rays
        cone = math.radians(p.sonar_cone_deg)
        spread = np.linspace(-cone / 2.0, cone / 2.0, k) if k > 1 else np.zeros(1)
        self._sonar_x = np.repeat(np.array(p.sonar_x), k)
        self._sonar_y = np.repeat(np.array(p.sonar_y), k)
        self._sonar_rel = (np.repeat(np.radians(np.array(p.sonar_heading_deg)), k)
                           + np.tile(spread, len(p.sonar_x)))
        self._n_sonar = len(p.sonar_x)
        self._sonar_limit = np.full(len(self._sonar_rel), p.sonar_range_max)

    @classmethod
    def from_files(cls, world_file: str | Path, params_file: str | Path | None = None,
                   seed: int = 0) -> Simulator:
        params = SimParams.from_yaml(params_file)
        return cls(load_world(world_file, params), params, seed)

    # ---- state --------------------------------------------------------------------------
    @property
    def tick(self) -> int:
        """Control ticks done so far."""
        return self._tick

    @property
    def time(self) -> float:
        """Simulated seconds (tick x control_dt)."""
        return self._tick * self.params.control_dt

    @property
    def pose(self) -> tuple[float, float, float]:
        """True pose (x, y, yaw), yaw in (-pi, pi]."""
        x, y, yaw = self._base.pose
        return (x, y, _wrap(yaw))

    @property
    def velocity(self) -> tuple[float, float]:
        """Achieved (forward speed m/s, yaw rate rad/s) in the robot frame."""
        return self._base.velocity

    @property
    def stalled(self) -> bool:
        """Player/Stage stall: the last tick's commanded motion was blocked (stage: a step was
        refused; physics: contact, and under stall_fraction of the commanded motion achieved)."""
        return self._stalled

    @property
    def refused(self) -> bool:
        """Whether the contact model refused (part of) the last tick's move: a colliding step
        was redone by creeping or not taken. Unlike `stalled`, a zero command clears it."""
        return self._refused

    @property
    def room(self) -> str:
        """Room the robot centre is in (the previous one while it is on a room boundary)."""
        return self._room

    @property
    def doorways_passed(self) -> int:
        return self._passed

    @property
    def finished(self) -> bool:
        """The goal marker's blob has exceeded the world's finish_area (stays True)."""
        return self._finished

    # ---- stepping -----------------------------------------------------------------------
    def step(self, v: float, w: float) -> None:
        """Advance one control tick at commanded forward speed v (m/s) and yaw rate w (rad/s)."""
        p = self.params
        if p.realtime_standin in ("jitter", "timing"):
            v, w = self._jittered(float(v), float(w))
        elif p.realtime_standin == "actuation" and (p.motion_noise_std > 0.0
                                                    or p.turn_noise_std > 0.0):
            k = self._tick % MOTION_NOISE_BATCH
            if k == 0:  # drawn every batch whatever the commands: the stream stays aligned
                self._motion_noise = self._motion_rng.normal(0.0, 1.0, (MOTION_NOISE_BATCH, 2))
            if v != 0.0 or w != 0.0:  # wheels told to stand still do stand still
                v = float(v) * (1.0 + p.motion_noise_std * self._motion_noise[k, 0])
                w = float(w) + p.turn_noise_std * self._motion_noise[k, 1]
        if not self._limits:  # Stage 2.0.1: velocity commands run as given
            self._stalled = self._base.step(float(v), float(w))
        else:
            v = min(max(float(v), -p.max_linear_speed), p.max_linear_speed)
            w = min(max(float(w), -p.max_angular_speed), p.max_angular_speed)
            dt = p.substep_dt
            if v == 0.0 and w == 0.0:  # a commanded stop brakes at the stop deceleration
                dv, dw = p.stop_linear_decel * dt, p.stop_angular_decel * dt
            else:
                dv, dw = p.max_linear_accel * dt, p.max_angular_accel * dt
            self._stalled = self._base.step(v, w, dv, dw)
        self._refused = bool(getattr(self._base, "refused", self._stalled))
        if self._lag_max:
            if len(self._history) > self._lag_max:
                del self._history[0]
            self._history.append((*self.pose, self._stalled))
        self._tick += 1
        self._frame = None
        self._update_task()

    def _jittered(self, v: float, w: float) -> tuple[float, float]:
        """The command the wheels run this tick: a new command waits 0..command_jitter_ticks
        ticks (uniform, drawn when it arrives) while the previous one goes on."""
        if (v, w) != self._last_command:
            self._last_command = (v, w)
            self._pending = (v, w)
            self._delay = int(self._jitter_rng.integers(0, self.params.command_jitter_ticks + 1))
        if self._pending is not None:
            if self._delay <= 0:
                self._applied, self._pending = self._pending, None
            else:
                self._delay -= 1
        return self._applied

    def _update_task(self) -> None:
        x, y, _ = self._base.pose
        if not point_in_polygon(x, y, self._rooms[self._room]):
            for name, poly in self._rooms.items():
                if point_in_polygon(x, y, poly):
                    self._room = name
                    break
        world = self.world
        if (self._passed < len(world.doorways)
                and wmod.fully_passed(world, self._passed, x, y, self._robot_radius)):
            poly = wmod.blocking_polygon(world, self._passed)
            self._base.add_polygon(poly)
            self._rays.add_polygon(poly)
            if self._ranges is not self._rays:  # the raster with this doorway closed
                self._ranges = self._base.raster
            self._passed += 1
        if (not self._finished and self._passed == len(world.doorways)
                and self._room == self._last_room):
            self._finished = self._goal_exceeds(world.finish_area)

    # ---- sensing ------------------------------------------------------------------------
    def _read_state(self) -> tuple[float, float, float, bool]:
        """Pose and stall flag the sensors read at this tick: now, or with realtime_standin
        timing those of tick - lag (the lag drawn for this tick; the first ticks read the
        oldest state kept)."""
        if not self._lag_max:
            return (*self.pose, self._stalled)
        block, k = divmod(self._tick, LAG_BATCH)
        if block != self._lag_block:
            rng = np.random.Generator(np.random.Philox(key=self.seed, counter=[block, 3, 0, 0]))
            self._lags = rng.integers(0, self._lag_max + 1, LAG_BATCH)
            self._lag_block = block
        lag = int(self._lags[k])
        if lag == 0 or not self._history:
            return (*self.pose, self._stalled)
        return self._history[max(len(self._history) - 1 - lag, 0)]

    def _camera_pose(self, sensed: bool = False) -> tuple[float, float, float]:
        """The camera's pose now, or (`sensed`) at the pose the sensors read this tick."""
        x, y, yaw = self._read_state()[:3] if sensed else self.pose
        cx = self.params.camera_x
        return x + cx * math.cos(yaw), y + cx * math.sin(yaw), yaw

    def _stage_blobs(self, sensed: bool = False) -> list[tuple[Blob, frozenset[int]]]:
        """The blob finder's image now (or, `sensed`, at the pose the sensors read), computed
        once per (camera pose, doorways passed): the finish test after a step and the next
        tick's sense see the same pose."""
        cam = self._camera_pose(sensed)
        key = (cam, self._passed)
        if self._blob_key == key:
            return self._blob_cache
        if self._faces_key != self._passed:
            faces = self._faces.copy()
            faces[:self._passed] = np.nan  # passed doorways' markers are behind their lines
            self._faces_now, self._faces_key = faces, self._passed
        face, dist = stage_blobs.column_hits(cam, self.params, self._rays,
                                             self._faces_now)
        self._blob_cache = stage_blobs.blobs_from_columns(face, dist, self._face_colors,
                                                          self.params)
        self._blob_key = key
        return self._blob_cache

    def _stage_goal_area(self) -> int:
        # The blob's rows come from the centre column's range, never nearer than the line.
        cx, cy, _ = self._camera_pose()
        (ax, ay), (bx, by) = self.world.goal.line
        if float(wmod.geo.point_segment_distance(cx, cy, (ax, ay), (bx, by))) > self._stage_reach:
            return 0
        areas = [b.area for b, faces in self._stage_blobs() if self._goal_face in faces]
        return max(areas, default=0)

    def goal_area(self) -> int:
        """Current blob area (px) of the goal marker, 0 when unseen or out of finishing reach."""
        if self._stage_camera:
            return self._stage_goal_area()
        x, y, _ = self.pose
        m = self.world.goal.marker
        if math.hypot(m.position[0] - x, m.position[1] - y) > self._finish_reach:
            return 0
        blob = project_marker(m, *self._camera_pose(), self.params, self._rays)
        return blob.area if blob is not None else 0

    def _goal_exceeds(self, area: float) -> bool:
        """goal_area() > area; the occlusion rays are cast only once the unoccluded blob could
        exceed `area` (occlusion only shrinks a blob, so the answer is the same)."""
        if self._stage_camera:
            return self._stage_goal_area() > area
        x, y, _ = self.pose
        m = self.world.goal.marker
        if math.hypot(m.position[0] - x, m.position[1] - y) > self._finish_reach:
            return False
        cam = self._camera_pose()
        bound = occluded_area_bound(m, cam, self.params)
        if bound is None or bound <= area:
            return False
        blob = project_marker(m, *cam, self.params, self._rays)
        return blob is not None and blob.area > area

    def blobs(self) -> tuple[Blob, ...]:
        """Blobs of the markers seen now, largest first (doorways not yet passed, and the goal)."""
        if self._stage_camera:
            return _sorted_blobs([b for b, _ in self._stage_blobs()])
        found, _ = project_markers(self._markers[self._passed:], self._camera_pose(),
                                   self.params, self._rays)
        return _sorted_blobs(found)

    def sense(self) -> SensorFrame:
        """All sensors at the current tick; noise depends only on (seed, tick)."""
        if self._frame is not None:
            return self._frame
        p = self.params
        x, y, yaw, stalled = self._read_state()
        c, s = math.cos(yaw), math.sin(yaw)
        noisy = self._noisy
        if noisy:
            # Counter-based generator keyed by the seed at counter = tick: the noise of a tick
            # never depends on how often (or whether) earlier ticks were sensed.
            self._sense_state["state"]["counter"][0] = self._tick
            self._sense_bits.state = self._sense_state
        rng = self._sense_rng
        lx, ly = x + p.laser_x * c, y + p.laser_x * s
        if p.laser_fov_deg <= 180.0:
            ranges = self._ranges.scan(lx, ly, yaw + self._laser_rel[0], self._laser_step,
                                     p.laser_beams, p.laser_range_max)
        else:
            ranges = self._ranges.cast_fan(lx, ly, yaw + self._laser_rel, p.laser_range_max)
        if noisy:
            noise = rng.normal(0.0, 1.0, ranges.shape)  # always drawn: later draws stay aligned
        if p.laser_noise_std > 0.0:
            finite = np.isfinite(ranges)
            ranges[finite] = np.clip(ranges[finite] + p.laser_noise_std * noise[finite],
                                     p.laser_range_min, p.laser_range_max)
        else:
            ranges = np.maximum(ranges, p.laser_range_min)
        ox = x + c * self._sonar_x - s * self._sonar_y
        oy = y + s * self._sonar_x + c * self._sonar_y
        if self._stage_camera:
            found = [b for b, _ in self._stage_blobs(sensed=True)]
            # each ray's limit is sonar_range_max: farther echoes are inf already
            echo = self._ranges.cast_rays(ox, oy, yaw + self._sonar_rel, self._sonar_limit)
        else:  # sonar rays and the camera's occlusion rays go to the ray caster in one batch
            found, echo = project_markers(
                self._markers[self._passed:], self._camera_pose(sensed=True), p, self._rays,
                (ox, oy, yaw + self._sonar_rel, self._sonar_limit))
            echo[echo > p.sonar_range_max] = np.inf
        rear = _min_rows(echo.reshape(self._n_sonar, -1), axis=1)  # = .min(axis=1)
        if p.sonar_noise_std > 0.0:
            snoise = rng.normal(0.0, 1.0, rear.shape)
            finite = np.isfinite(rear)
            rear[finite] = np.clip(rear[finite] + p.sonar_noise_std * snoise[finite], 0.0,
                                   p.sonar_range_max)
        # Drivers report float32 (LaserScan.ranges, Range.range): the headless loop sees the
        # very values the ROS messages carry.
        ranges = ranges.astype(np.float32)
        rear = rear.astype(np.float32)
        ranges.flags.writeable = False
        rear.flags.writeable = False
        self._frame = SensorFrame(
            ranges=ranges, range_max=p.laser_range_max, rear=rear, stalled=stalled,
            blobs=_sorted_blobs(found), image_width=p.camera_width, image_height=p.camera_height_px,
            pose=(x, y, yaw), sonar_max=p.sonar_range_max, time_ns=self._tick * self._dt_ns)
        return self._frame

    @property
    def closed_lines(self) -> tuple[tuple[tuple[float, float], tuple[float, float]], ...]:
        """Gaps of the doorways closed so far (for drawing)."""
        return tuple(g.gap for g in wmod.doorway_geometry(self.world)[:self._passed])


_min_rows = np.minimum.reduce


def _sorted_blobs(found: list[Blob | None]) -> tuple[Blob, ...]:
    return tuple(sorted((b for b in found if b is not None), key=lambda b: (-b.area, b.x)))


def _wrap(a: float) -> float:
    a = math.fmod(a, 2.0 * math.pi)
    if a <= -math.pi:
        a += 2.0 * math.pi
    elif a > math.pi:
        a -= 2.0 * math.pi
    return a
