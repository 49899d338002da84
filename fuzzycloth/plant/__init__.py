"""Mass-spring cloth plant (numpy / scipy / networkx only).

Warp style: :func:`build_cloth` gives a frozen :class:`ClothModel`;
:class:`ClothState` holds x, v, f_eff, t, step; steppers in :data:`STEPPERS`
are pure functions ``(model, state, dt) -> new state``.
"""

from .topology import KNOWN_FAMILIES, FamilySpec, as_family_spec, grid_edges, grid_graph, node_id
from .model import ClothModel, ClothState, Pin, SolveStats, build_cloth, check_dt, from_graph, initial_state
from .forces import (
    Drag,
    Gravity,
    Wind,
    spring_forces,
    spring_lengths,
    spring_jacobian,
    total_force,
    total_jacobian,
)
from .steppers import STEPPERS, StepperTraits, advance, forward_euler, implicit_euler, symplectic_euler
from .reference import ReferenceResult, reference_solution
from .diagnostics import (
    forward_euler_dt_limit,
    gravity_potential_energy,
    is_finite,
    kinetic_energy,
    max_strain,
    mechanical_energy,
    spring_potential_energy,
    stable_step_estimate,
    stiffness_at_rest,
    strain,
    symplectic_euler_dt_limit,
)

__all__ = [
    "KNOWN_FAMILIES", "FamilySpec", "as_family_spec", "grid_edges", "grid_graph", "node_id",
    "ClothModel", "ClothState", "Pin", "SolveStats", "build_cloth", "check_dt", "from_graph", "initial_state",
    "Drag", "Gravity", "Wind", "spring_forces", "spring_lengths", "spring_jacobian", "total_force", "total_jacobian",
    "STEPPERS", "StepperTraits", "advance", "forward_euler", "implicit_euler", "symplectic_euler",
    "ReferenceResult", "reference_solution",
    "forward_euler_dt_limit", "gravity_potential_energy", "is_finite", "kinetic_energy",
    "max_strain", "mechanical_energy", "spring_potential_energy", "stable_step_estimate",
    "stiffness_at_rest", "strain", "symplectic_euler_dt_limit",
]
