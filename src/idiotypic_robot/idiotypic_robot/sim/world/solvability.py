"""The solvability proof `load_world` runs, cached per world-file content (sim/derived.py).

The proof (`planning.unsolved_leg`, a grid search for the robot's turning disc through every
doorway in order to a pose that sees the goal marker) takes about a second on Maze World. Its
outcome depends only on the world file's bytes, the simulator parameters and the code, so it
is stored in the content-addressed cache of sim/derived.py (in this process and on disk under
`$IDIOTYPIC_CACHE_DIR`): a new process (a launch, each worker of a pool) does not prove the
same file again. Change `PROOF_VERSION` whenever the planner's result for a given input could
change without an edit to this package's source.
"""

from __future__ import annotations

from idiotypic_robot.sim import derived
from idiotypic_robot.sim.derived import CACHE_ENV, cache_dir
from idiotypic_robot.sim.params import SimParams

__all__ = ["CACHE_ENV", "KIND", "PROOF_VERSION", "cache_dir", "clear_memory", "proof_key",
           "unsolved_leg_cached"]

PROOF_VERSION = 2
KIND = "solvability"  # the cache's subfolder


def proof_key(data: bytes, params: SimParams) -> str:
    """Hash of the world file's bytes, every simulator parameter, the proof and code version."""
    return derived.content_key(KIND, PROOF_VERSION, data, params)


def unsolved_leg_cached(world: object, data: bytes, params: SimParams) -> int | None:
    """`planning.unsolved_leg(world, params)` for the world parsed from `data`, cached."""
    def prove() -> int | None:
        from idiotypic_robot.sim.world.planning import unsolved_leg

        return unsolved_leg(world, params)  # type: ignore[arg-type]

    return derived.derived(KIND, proof_key(data, params), prove)


def clear_memory() -> None:
    """Forget the in-process results (tests, benchmarks of the disk cache)."""
    derived.clear_memory()
