"""How the robot base meets the world: the contact models, chosen by sim.yaml `contact_model`.

`make_contacts(world, params)` builds the model `params.contact_model` names (MODELS, one per
name of params.table.CONTACT_MODELS); the simulator builds its base only through it:

- `stage-2.0.1` (stage201_raster.RasterContacts, the default): Stage 2.0.1's position model on
  its occupancy raster (raster.py, with the C walks of raster_kernels.c through raster_native.py
  and their Python reference raster_reference.py); the laser and sonars read the same raster;
- `stage-2.0.1-exact` (stage201_exact.Stage201Contacts): the same position model against the
  exact polygons;
- `stage` (stage.StageContacts): a ramped substep that would overlap anything solid is refused;
- `physics` (physics.PhysicsContacts): pymunk's contact solver pushes back.

Every model is built as `Model(world, params)` and has `pose` (x, y, yaw unwrapped),
`velocity` (v, w achieved), `add_polygon(poly)` (a doorway's blocking line closing) and
`step(v, w, dv, dw) -> stalled` (one substep of commanded v, w; dv, dw the most the speeds may
change in it). Optional members the simulator reads where a model has them: `limits` (False:
commands run as given, unclamped and unramped, and `step` is called with v, w only; default
True), `refused` (the last tick's move was refused; default: the stall flag) and `raster` (the
occupancy raster the range sensors trace instead of the exact ray geometry).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from idiotypic_robot.sim.contacts.stage import StageContacts
from idiotypic_robot.sim.contacts.stage201_exact import Stage201Contacts
from idiotypic_robot.sim.contacts.stage201_raster import RasterContacts
from idiotypic_robot.sim.geometry import Point
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.world.model import World


class Contacts(Protocol):
    """What the simulator asks of a contact model (see the module's docstring)."""

    @property
    def pose(self) -> tuple[float, float, float]: ...

    @property
    def velocity(self) -> tuple[float, float]: ...

    def add_polygon(self, poly: Sequence[Point]) -> None: ...

    def step(self, v: float, w: float, dv: float, dw: float) -> bool: ...


# name: the model's class, or (module, class) for one imported only when used (pymunk's import
# costs every process that loads the simulator about 30 ms).
MODELS: dict[str, type | tuple[str, str]] = {
    "stage-2.0.1": RasterContacts, "stage-2.0.1-exact": Stage201Contacts,
    "stage": StageContacts, "physics": ("idiotypic_robot.sim.contacts.physics", "PhysicsContacts")}


def model_class(name: str) -> type:
    """The class of contact model `name` (imported now if it is one imported when used)."""
    model = MODELS[name]
    if isinstance(model, tuple):
        import importlib

        model = MODELS[name] = getattr(importlib.import_module(model[0]), model[1])
    return model


def make_contacts(world: World, params: SimParams) -> Contacts:
    """The contact model sim.yaml's `contact_model` (params.contact_model) names, for `world`."""
    return model_class(params.contact_model)(world, params)


def __getattr__(name: str) -> type:
    if name == "PhysicsContacts":
        return model_class("physics")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["MODELS", "Contacts", "PhysicsContacts", "RasterContacts", "Stage201Contacts",
           "StageContacts", "make_contacts"]
