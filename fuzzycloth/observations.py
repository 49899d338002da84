"""The registry of what a controller may observe of each node: names, scene units, which are
forces, and their numbers in the compiled step. Light (no numpy), so a scene's check reads it
without importing the plant; fuzzycloth.control.observations computes them.
"""
from __future__ import annotations

from dataclasses import dataclass

#: the observation a controller gets when it names none (the one-input contract)
DEFAULT_OBSERVATION = "effective_force"


@dataclass(frozen=True)
class Observation:
    name: str
    unit: str             # its scene unit
    force: bool           # a force (may be given in units of the scene's force scale)
    code: int             # its number in the compiled step (control.grid_step)
    description: str


OBSERVATIONS = {o.name: o for o in (
    Observation("effective_force", "N", True, 0, "the node's effective force (Eq. 9)"),
    Observation("neighbour_force", "N", True, 1, "the mean effective force of the node's structural neighbours"),
    Observation("force_laplacian", "N", True, 2,
                "the sum over the structural neighbours of (their effective force - the node's)"),
    Observation("velocity", "m/s", False, 3, "the node's velocity (the last step's dx/dt)"),
    Observation("strain", "1", False, 4,
                "the mean strain |x_j - x_i| / rest - 1 of the node's structural neighbours"),
)}
