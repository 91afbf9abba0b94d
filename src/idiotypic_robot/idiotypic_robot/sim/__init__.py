"""Pioneer P3DX simulator: Stage-like or pymunk contacts, numpy sensors, Maze/Mirror World (no ROS).

API (stable; see also worlds/README.md for the world-file format):

- ``load_world(path, params=None) -> World``: read and validate a world file (InputError naming
  file, key and value on any problem). ``mirror_world(world, name="mirror") -> World``;
  ``write_world(world, path, header='')``. ``World`` and its parts are frozen, hashable dataclasses.
- ``SimParams.from_yaml(path=None, **overrides)``: config/params/sim.yaml (``sim_node:
  ros__parameters:``; ranges in idiotypic_robot.params.table) and ``control_dt`` = 1 /
  control_rate of config/params/control.yaml, keyword overrides on top (e.g.
  ``laser_noise_std=0.0``).
- ``Simulator(world, params=None, seed=0)``:
  ``step(v, w)`` one control tick (params.control_dt) at commanded forward speed v (m/s) and yaw
  rate w (rad/s, CCW +), acceleration-limited, in params.substeps substeps; params.contact_model
  "stage" refuses a substep whose footprint would overlap anything solid (pose kept, stall set),
  "physics" lets pymunk's solver push back;
  ``sense() -> SensorFrame`` (core.sensing) for the current tick (cached per tick; noise keyed by
  (seed, tick)); ``time`` (s), ``tick``, ``pose`` (true x, y, yaw), ``velocity`` (achieved v, w),
  ``stalled``, ``room`` (current room name), ``doorways_passed``, ``finished``, ``goal_area()``
  (goal-marker blob area in px, 0 when out of reach), ``blobs()``, ``closed_lines``.
  Passing doorway i (robot fully inside its to-room, clear of the gap) closes its blocking line
  (contacts and sensors). Same world/params/seed/commands -> bit-identical results.

Not exported here (import them from their modules): ``sim.planning.plan_route(world, params)
-> Route | None``, the grid search proving a world solvable; ``sim.world_doc``, the numbers and
layout sketch of a world that worlds/README.md shows; ``sim.world_generator.generate_world(
options) -> str``, a random world file the loader proves (`idiotypic world generate`).
"""

from idiotypic_robot.sim.mirror import mirror_world
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.simulator import Simulator
from idiotypic_robot.sim.world import World
from idiotypic_robot.sim.world_file import load_world, write_world

__all__ = ["SimParams", "Simulator", "World", "load_world", "mirror_world", "write_world"]
