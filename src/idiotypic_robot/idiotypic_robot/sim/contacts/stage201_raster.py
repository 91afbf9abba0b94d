"""The robot base as Stage 2.0.1's position model moves it, on Stage's occupancy raster
(sim.yaml `contact_model: stage-2.0.1`, the default).

Stage 2.0.1 (src/model.c stg_model_update_pose, src/model_position.c): in velocity mode the
command is the velocity, unclamped and with no acceleration limit. Each update is one explicit
Euler step of the update interval, with the heading from before the step. The body is tested at
the new pose by tracing each edge of its outline through the world's raster
(sim/contacts/raster.py: a hit is any traced cell that holds an obstacle's outline). On a hit
the move is undone and redone in steps of a fifth of the interval until one collides (a
do-while with no step limit in Stage; here at most sim.yaml `creep_max_steps`); the last free
pose is kept, the velocity zeroed and the stall flag set. A free move clears the flag; with a
zero command nothing moves and the flag keeps its value. The same raster gives the laser and
the sonars their ranges (Simulator). `stage-2.0.1-exact` (stage201_exact.py) tests the exact
polygons instead.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from idiotypic_robot.sim.contacts.raster import Raster, shared_raster
from idiotypic_robot.sim.contacts.stage import PlanarBase
from idiotypic_robot.sim.geometry import Point
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.world.model import World, blocking_polygon


class RasterContacts(PlanarBase):
    """Pose, velocity and stall flag of Stage 2.0.1's position model on its raster."""

    limits = False  # commands run as given: the simulator neither clamps nor ramps them

    def __init__(self, world: World, params: SimParams) -> None:
        self.params = params
        self._world = world
        self._closed = 0  # doorways closed: the shared raster with them blocked is used
        self.raster: Raster = shared_raster(world)
        self._body = self.raster.body(params.footprint)
        self._start(world)
        # what the C update reads and writes: x, y, a, v, w, dt, max_creep, refused
        self._state = np.array([self._x, self._y, self._a, 0.0, 0.0, params.substep_dt,
                                params.creep_max_steps, 0.0])
        self._stall = False
        self.refused = False  # the last tick's move was refused (redone by creeping)

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, yaw) with yaw unwrapped."""
        x, y, a = self._state.tolist()[:3]
        return x, y, a

    def add_polygon(self, poly: Sequence[Point]) -> None:
        """Block a doorway (the next one's blocking line: the shared raster with it), or render
        anything else into a private copy."""
        if (self._closed < len(self._world.doorways)
                and tuple(poly) == tuple(blocking_polygon(self._world, self._closed))):
            self._closed += 1
            self.raster = shared_raster(self._world, self._closed)
            return
        if self.raster is shared_raster(self._world, self._closed):
            self.raster = self.raster.copy()
        self.raster.add_polygon(poly)

    def step(self, v: float, w: float, dv: float = 0.0, dw: float = 0.0) -> bool:
        """One control tick at velocity (v, w) (dv, dw unused: no ramp); the stall flag."""
        st, step, body = self._state, self.raster.step, self._body
        self.refused = False
        for _ in range(self.params.substeps):
            if v == 0.0 and w == 0.0:
                self._v = self._w = 0.0
                continue  # Stage moves nothing and leaves the stall flag as it was
            st[3] = v
            st[4] = w
            step(body, st)
            if st[7]:
                self._v = self._w = 0.0
                self._stall = self.refused = True
            else:
                self._v, self._w, self._stall = v, w, False
        return self._stall
