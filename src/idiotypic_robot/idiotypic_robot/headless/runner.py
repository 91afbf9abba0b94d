"""One whole run of the paper's task in-process: simulator + antigens + arbiter, no ROS.

The control loop of SPEC section 7: 10 Hz ticks; at every `arbitration_every`-th tick the
sensors are classified and an antibody selected; `learning_offset` ticks later its action is
scored. The node graph in lockstep mode reproduces exactly this sequence.
"""

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from idiotypic_robot.core.antigens import Classifier, Thresholds
from idiotypic_robot.core.arbiter import Arbiter
from idiotypic_robot.core.config import network_params
from idiotypic_robot.core.idiotope import VARIABLE, initial_idiotope
from idiotypic_robot.core.learning import RewardParams
from idiotypic_robot.core.tables import (
    N_ANTIBODIES,
    N_ANTIGENS,
    read_antibodies,
    read_paratope,
)
from idiotypic_robot.errors import InputError
from idiotypic_robot.headless.metrics import TRAJECTORY_DECIMALS, run_summary
from idiotypic_robot.params import table
from idiotypic_robot.params.checks import check_fields, check_timing
from idiotypic_robot.paths import config_overlay
from idiotypic_robot.sim import SimParams, Simulator, World, load_world
from idiotypic_robot.sim.sensors import kernel_loading


@dataclass(frozen=True, slots=True)
class LoopTiming:
    """The loop's timing; values in config/params/control.yaml, ranges in params.table."""

    control_rate: float
    arbitration_every: int
    learning_offset: int
    timeout: float

    def __post_init__(self) -> None:
        check_fields(self, table.CONTROL)
        check_timing(self)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> "LoopTiming":
        """config/params/control.yaml (or `path`, which must give every value)."""
        return cls(**table.CONTROL.load(path))


@dataclass(slots=True)
class RunConfig:
    """What `idiotypic run` takes; also the run spec experiments schedule (as a dict)."""

    world: str
    system: str | None = None
    paratope: str | None = None
    paratope_matrix: list[list[float]] | None = None
    seed: int = 0
    weak: bool = False
    k1: float | None = None
    b: float | None = None
    k2: float | None = None
    timeout: float | None = None
    phi: float | None = None
    idiotope: str | None = None  # idiotope CSV (None: config/idiotope.csv, or random if variable)
    idiotope_mode: str | None = None  # fixed | variable (None: config/params/network.yaml)
    keep_trajectory: bool = True
    # config files replaced for this run: path under config/ -> YAML document (calibration)
    config_files: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> "RunConfig":
        names = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - names)
        config = cls(**{k: v for k, v in data.items() if k in names})
        if unknown:
            config = replace(config, extra={k: data[k] for k in unknown})
        return config


def initial_paratope(config: RunConfig) -> np.ndarray:
    if config.paratope_matrix is not None:
        matrix = np.asarray(config.paratope_matrix, dtype=float)
        if matrix.shape != (N_ANTIBODIES, N_ANTIGENS) or not np.isfinite(matrix).all():
            raise InputError("paratope_matrix: must be 16 x 8 finite numbers")
        return matrix
    if config.paratope is None:
        raise InputError("--paratope: a paratope file is required")
    return read_paratope(config.paratope)


class HeadlessRun:
    """The loop, step by step (the lockstep graph test compares against `selections`)."""

    def __init__(self, config: RunConfig, world: World | None = None) -> None:
        """`world`: config.world already loaded (checks that build many runs load it once)."""
        self.config = config
        self.timing = LoopTiming.from_yaml()
        if config.timeout is not None:
            self.timing = replace(self.timing, timeout=config.timeout)  # checked again
        self.timeout = self.timing.timeout
        kernel_loading.prepare(round(self.timeout * self.timing.control_rate))
        self.world = world if world is not None else load_world(config.world)
        self.sim = Simulator(self.world, SimParams.from_yaml(), int(config.seed))
        params = network_params(
            system=config.system, k1=config.k1, b=config.b, k2=config.k2, weak=config.weak,
            idiotope=config.idiotope_mode,
        )
        self.arbiter = Arbiter(
            initial_paratope(config),
            initial_idiotope(params.idiotope, config.idiotope, int(config.seed)),
            params,
            RewardParams.from_yaml(),
            read_antibodies(),
            seed=int(config.seed),
        )
        self.classifier = Classifier(Thresholds.from_yaml())
        self.selections: list[dict[str, Any]] = []
        self.trajectory: list[list[float]] = []
        self.command = (0.0, 0.0)
        self.winner = -1

    def tick(self) -> None:
        """Sense/decide if this tick is an arbitration or learning point, then move."""
        sim = self.sim
        k = sim.tick
        phase = k % self.timing.arbitration_every
        if phase == 0:
            summary = self.classifier.summarise(self.sim.sense())
            flags, dominant = self.classifier.classify(summary)
            decision = self.arbiter.arbitrate(summary, flags, dominant)
            s = decision.selection
            self.selections.append(
                {
                    "period": k // self.timing.arbitration_every,
                    "t": round(self.sim.time, 6),
                    "dominant": s.dominant,
                    "presenting": list(s.presenting),
                    "stage1_winner": s.stage1_winner,
                    "winner": s.winner,
                    "reward": None,
                }
            )
            self.command = (decision.linear, decision.angular)
            self.winner = s.winner
        elif phase == self.timing.learning_offset and self.arbiter.pending is not None:
            reward = self.arbiter.learn(self.classifier.summarise(self.sim.sense()))
            self.selections[-1]["reward"] = reward
        sim.step(*self.command)
        if self.config.keep_trajectory:
            x, y, yaw = sim.pose
            d = TRAJECTORY_DECIMALS
            self.trajectory.append([round(sim.time, d), round(x, d), round(y, d),
                                    round(yaw, d), self.winner, int(sim.refused)])

    def run(self, progress: Callable[[float], None] | None = None) -> dict[str, Any]:
        sim, tick, end = self.sim, self.tick, self.timeout - 1e-9
        while not sim.finished and sim.time < end:
            tick()
            if progress is not None and sim.tick % 100 == 0:
                progress(sim.time)
        return self.summary()

    def summary(self) -> dict[str, Any]:
        params = self.arbiter.params
        return run_summary(
            self.selections,
            t=float(self.sim.time),
            finished=bool(self.sim.finished),
            world=self.world.name,
            system=params.system,
            seed=int(self.config.seed),
            weak=params.weak,
            k1=params.k1,
            b=params.b,
            k2=params.k2,
            doorways_passed=int(self.sim.doorways_passed),
            trajectory=self.trajectory,
            final_paratope=self.arbiter.paratope,
            final_concentrations=self.arbiter.concentrations,
            phi=self.config.phi,
            final_idiotope=self.arbiter.idiotope if params.idiotope == VARIABLE else None,
            final_pose=self.sim.pose,
        )


def run_headless(config: Mapping[str, Any] | RunConfig) -> dict[str, Any]:
    """Run one configuration to the finish or the timeout; the summary dict.

    `config_files` (if any) replace config files for the whole run, loading and summary alike.
    """
    if not isinstance(config, RunConfig):
        config = RunConfig.from_mapping(config)
    with config_overlay(config.config_files):
        return HeadlessRun(config).run()
