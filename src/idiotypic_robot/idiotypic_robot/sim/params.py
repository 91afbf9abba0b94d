"""Simulator parameters, read from config/params/sim.yaml (`sim_node: ros__parameters:`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from idiotypic_robot.errors import InputError
from idiotypic_robot.params import table
from idiotypic_robot.params.checks import check_fields
from idiotypic_robot.paths import config_path

NODE = "sim_node"
# How the robot meets the world (sim.yaml `contact_model`, choices in params.table): "stage"
# refuses a motion step whose footprint would overlap anything solid, as Stage's position
# model does (the pose stays, the stall flag is set, no sliding); "physics" lets pymunk's
# contact solver push back (sliding).
CONTACT_MODELS = table.CONTACT_MODELS


@dataclass(frozen=True, slots=True)
class SimParams:
    """Every tunable of the simulator. Values live only in config/params/sim.yaml (ranges in
    params.table); `control_dt` is 1 / control_rate of config/params/control.yaml.

    Build it with `SimParams.from_yaml()`, so the files, not this class, are the source.
    """

    control_dt: float
    substeps: int
    contact_model: str
    creep_max_steps: int
    robot_length: float
    robot_width: float
    footprint_x: tuple[float, ...]
    footprint_y: tuple[float, ...]
    robot_mass: float
    max_linear_speed: float
    max_angular_speed: float
    max_linear_accel: float
    max_angular_accel: float
    wall_friction: float
    stall_fraction: float
    stall_min_speed: float
    stall_min_rate: float
    laser_beams: int
    laser_fov_deg: float
    laser_range_max: float
    laser_range_min: float
    laser_noise_std: float
    laser_x: float
    sonar_x: tuple[float, ...]
    sonar_y: tuple[float, ...]
    sonar_heading_deg: tuple[float, ...]
    sonar_range_max: float
    sonar_cone_deg: float
    sonar_rays: int
    sonar_noise_std: float
    stop_linear_decel: float
    stop_angular_decel: float
    motion_noise_std: float
    turn_noise_std: float
    camera_fov_deg: float
    camera_width: int
    camera_height_px: int
    camera_x: float
    camera_z: float
    camera_range_max: float
    blob_min_area: int
    camera_model: str
    blob_object_height: float
    realtime_standin: str
    command_jitter_ticks: int
    sensor_lag_ticks: int
    marker_samples: int
    plan_resolution: float
    colors: tuple[tuple[str, int], ...]

    def __post_init__(self) -> None:
        check_fields(self, table.SIM, tuple(n for n in table.SIM.names if n != "colors"))

    # ---- derived values -------------------------------------------------------------
    @property
    def substep_dt(self) -> float:
        return self.control_dt / self.substeps

    @property
    def footprint(self) -> tuple[tuple[float, float], ...]:
        """The body polygon about the rotation centre (x forward, y left)."""
        return tuple(zip(self.footprint_x, self.footprint_y, strict=True))

    @property
    def robot_radius(self) -> float:
        """Circumscribed radius of the footprint about the rotation centre (a disc this big
        can turn anywhere)."""
        return max(math.hypot(x, y) for x, y in self.footprint)

    @property
    def focal_px(self) -> float:
        return 0.5 * self.camera_width / math.tan(math.radians(self.camera_fov_deg) / 2.0)

    def color_value(self, name: str) -> int | None:
        for key, value in self.colors:
            if key == name:
                return value
        return None

    # ---- loading ----------------------------------------------------------------------
    @classmethod
    def profile(cls, name: str, **overrides: Any) -> SimParams:
        """A robot profile of config/profiles/ (NAME.yaml, a partial sim_node file) laid over
        config/params/sim.yaml (whose own profile is stage-2.0.1)."""
        path = config_path("profiles", f"{name}.yaml")
        if not path.is_file():
            raise InputError(f"{path}: no robot profile {name!r}")
        return cls.from_yaml(path, partial=True, **overrides)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None, *, partial: bool = False,
                  **overrides: Any) -> SimParams:
        """Load `path` (default config/params/sim.yaml; a file must give every value unless
        `partial`, where sim.yaml gives the rest), then apply keyword overrides (e.g.
        ``laser_noise_std=0.0``, ``control_dt=0.05``)."""
        control_dt = overrides.pop("control_dt", None)
        if control_dt is None:
            control_dt = 1.0 / table.CONTROL.load()["control_rate"]
        values = table.SIM.load(path, partial=partial, **overrides)
        where = str(path if path is not None else table.SIM.path)
        colors = tuple((name, _color(name, code, where)) for name, code in values["colors"].items())
        values.update(colors=colors, control_dt=control_dt, **{
            key: tuple(values[key]) for key in ("sonar_x", "sonar_y", "sonar_heading_deg",
                                            "footprint_x", "footprint_y")})
        params = cls(**values)
        params._check(where)
        return params

    def _check(self, where: str) -> None:
        if not self.control_dt > 0:
            raise InputError(f"{where}: control_dt must be > 0, got {self.control_dt!r}")
        n = len(self.sonar_x)
        if n == 0 or len(self.sonar_y) != n or len(self.sonar_heading_deg) != n:
            raise InputError(f"{where}: keys sonar_x, sonar_y, sonar_heading_deg must be "
                             f"non-empty lists of one length, got {n}, {len(self.sonar_y)}, "
                             f"{len(self.sonar_heading_deg)}")
        if len(self.footprint_x) != len(self.footprint_y) or len(self.footprint_x) < 3:
            raise InputError(f"{where}: keys footprint_x, footprint_y must be lists of one "
                             f"length, at least 3 points, got {len(self.footprint_x)}, "
                             f"{len(self.footprint_y)}")


def _color(name: str, code: str, where: str) -> int:
    """A world colour '#RRGGBB' as an integer 0xRRGGBB."""
    if len(code) == 7 and code[0] == "#":
        try:
            return int(code[1:], 16)
        except ValueError:
            pass
    raise InputError(f"{where}: {NODE}: parameter 'colors.{name}' must be '#RRGGBB', "
                     f"got {code!r}")
