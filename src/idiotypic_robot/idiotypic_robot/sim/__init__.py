"""Pioneer P3DX simulator: Stage-like or pymunk contacts, numpy sensors, Maze/Mirror World (no ROS).

Parts, each importing only those listed after it (the `sim` contract of .importlinter):

- simulator.py: `Simulator`, the robot in a world: its base, sensors and the task's bookkeeping;
- contacts/: how the base meets the world, one model per sim.yaml `contact_model` behind
  `contacts.make_contacts` (Stage 2.0.1's occupancy raster and its C walks, Stage 2.0.1's
  position model on exact polygons, Stage-like refusal, pymunk physics);
- world/: the world model, world files (load, validate, write, scale, mirror), the solvability
  proof, generated worlds, the numbers the docs show;
- sensors/: ray casting and its kernel sets (C, numba, numpy), the pinhole camera and Stage's
  blob finder;
- params.py (`SimParams`), derived.py (the content-addressed cache of what is derived from a
  world file) and geometry.py (plane geometry): what every part shares.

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
  rate w (rad/s, CCW +), in params.substeps substeps; params.contact_model picks how the base
  meets the world (sim/contacts: "stage-2.0.1" on Stage's occupancy raster, "stage-2.0.1-exact"
  on the exact polygons, both unclamped as Stage runs commands; "stage" refuses an
  acceleration-limited substep whose footprint would overlap anything solid, "physics" lets
  pymunk's solver push back);
  ``sense() -> SensorFrame`` (core.sensing) for the current tick (cached per tick; noise keyed by
  (seed, tick)); ``time`` (s), ``tick``, ``pose`` (true x, y, yaw), ``velocity`` (achieved v, w),
  ``stalled``, ``room`` (current room name), ``doorways_passed``, ``finished``, ``goal_area()``
  (goal-marker blob area in px, 0 when out of reach), ``blobs()``, ``closed_lines``.
  Passing doorway i (robot fully inside its to-room, clear of the gap) closes its blocking line
  (contacts and sensors). Same world/params/seed/commands -> bit-identical results.

Not exported here (import them from their modules): ``sim.world.planning.plan_route(world,
params) -> Route | None``, the grid search proving a world solvable; ``sim.world.doc``, the
numbers and layout sketch of a world that worlds/README.md shows;
``sim.world.generator.generate_world(options) -> str``, a random world file the loader proves
(`idiotypic world generate`); ``sim.sensors.kernel_loading.prepare(ticks)``, the ray kernels a
simulation about to run uses.
"""

from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.simulator import Simulator
from idiotypic_robot.sim.world.files import load_world, write_world
from idiotypic_robot.sim.world.mirror import mirror_world
from idiotypic_robot.sim.world.model import World

__all__ = ["SimParams", "Simulator", "World", "load_world", "mirror_world", "write_world"]
