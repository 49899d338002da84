"""Time steppers: pure functions ``(model, state, dt) -> new ClothState``.

No stepper keeps state of its own.  Contract shared by all of them:

* ``dt`` must be a finite number > 0 (ValueError otherwise);
* nodes pinned at ``state.t`` (``model.pinned_mask(state.t)``) keep their
  position bit for bit and get ``v = 0``; their input velocity is treated as 0;
* the new state has ``t + dt`` and ``step + 1``;
* ``f_eff`` of the new state is ``mass * v_new / dt``.  For forward and
  symplectic Euler this is exactly the paper's running force sum (Eq. 9,
  ``f_eff' = f_eff + F``) as long as dt is constant and the node is free, and
  for symplectic Euler ``x_new - x = f_eff' dt^2 / m`` (Eq. 10) exactly.

Only :func:`implicit_euler` assembles a Jacobian.

Each stepper carries ``.traits`` (:class:`StepperTraits`) that the test suite
reads to know which convergence properties to check.  :data:`STEPPERS` is the
registry; a stepper added to it is picked up by the physics tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import forces as _forces
from .model import ClothModel, ClothState, check_dt, check_state

__all__ = [
    "StepperTraits",
    "check_dt",
    "forward_euler",
    "symplectic_euler",
    "implicit_euler",
    "STEPPERS",
    "Stepper",
]

Stepper = Callable[[ClothModel, ClothState, float], ClothState]


@dataclass(frozen=True)
class StepperTraits:
    """What a stepper promises, for documentation and for the test suite.

    global_order:     order p of the position error at a fixed time, |e| ~ dt^p.
    frequency_order:  order of the error of the oscillation frequency of a
                      linear spring (all three Euler variants: 2).
    free_fall_coeff:  x_n - (x0 + g t^2 / 2) = free_fall_coeff * g * dt * t exactly
                      for a force that is constant (no springs, no drag).
    uses_jacobian:    whether it assembles df/dx, df/dv.
    """

    global_order: Optional[float] = None
    frequency_order: Optional[float] = None
    free_fall_coeff: Optional[float] = None
    uses_jacobian: bool = False


def _begin(model: ClothModel, state: ClothState, dt):
    dt = check_dt(dt)
    check_state(model, state)  # harden (issue 9): wrong type, shape, NaN/inf named, not stepped
    pinned = model.pinned_mask(state.t)
    any_pinned = bool(pinned.any())
    v = state.v
    if any_pinned:
        v = v.copy()
        v[pinned] = 0.0
    return dt, pinned, any_pinned, v


def _finish(model, state, dt, pinned, any_pinned, x_new, v_new) -> ClothState:
    if any_pinned:
        x_new[pinned] = state.x[pinned]
        v_new[pinned] = 0.0
    f_eff = model.mass[:, None] * v_new / dt
    return ClothState(x=x_new, v=v_new, f_eff=f_eff, t=state.t + dt, step=state.step + 1)


def forward_euler(model: ClothModel, state: ClothState, dt: float) -> ClothState:
    """a = F(x, v, t)/m;  x' = x + v dt (old v);  v' = v + a dt."""
    dt, pinned, anyp, v = _begin(model, state, dt)
    a = _forces.total_force(model, state.x, v, state.t) * model.inv_mass[:, None]
    return _finish(model, state, dt, pinned, anyp, state.x + v * dt, v + a * dt)


def symplectic_euler(model: ClothModel, state: ClothState, dt: float) -> ClothState:
    """a = F(x, v, t)/m;  v' = v + a dt;  x' = x + v' dt (new v), Eq. 6-8."""
    dt, pinned, anyp, v = _begin(model, state, dt)
    a = _forces.total_force(model, state.x, v, state.t) * model.inv_mass[:, None]
    v_new = v + a * dt
    if anyp:
        v_new[pinned] = 0.0
    return _finish(model, state, dt, pinned, anyp, state.x + v_new * dt, v_new)


def implicit_euler(model: ClothModel, state: ClothState, dt: float) -> ClothState:
    """Baraff & Witkin 1998, one linearised solve per step.

    ``(M - dt df/dv - dt^2 df/dx) dv = dt (f + dt df/dx v)``, solved with a
    sparse LU on the free degrees of freedom only (dv = 0 on pinned nodes,
    which is exact, not a penalty).  ``v' = v + dv``, ``x' = x + v' dt``.
    With no springs and no velocity-dependent force the matrix is M and no
    solve is done.
    """
    dt, pinned, anyp, v = _begin(model, state, dt)
    x = state.x
    f = _forces.total_force(model, x, v, state.t).ravel()
    dfdx, dfdv = _forces.total_jacobian(model, x, v, state.t)
    vr = v.ravel()
    rhs = f if dfdx is None else f + dt * (dfdx @ vr)
    rhs = dt * rhs
    free = np.repeat(~pinned, 3)
    dv = np.zeros(model.n_dofs)
    if dfdx is None and dfdv is None:
        dv[free] = rhs[free] / model.mass_dofs[free]
    elif free.any():
        a = sp.diags(model.mass_dofs, format="csr")
        if dfdv is not None:
            a = a - dt * dfdv
        if dfdx is not None:
            a = a - (dt * dt) * dfdx
        if anyp:
            idx = np.flatnonzero(free)
            a = a[idx][:, idx]
            dv[idx] = spla.splu(a.tocsc(), permc_spec="MMD_AT_PLUS_A").solve(rhs[idx])
        else:
            dv = spla.splu(a.tocsc(), permc_spec="MMD_AT_PLUS_A").solve(rhs)
    v_new = (vr + dv).reshape(-1, 3)
    if anyp:
        v_new[pinned] = 0.0
    return _finish(model, state, dt, pinned, anyp, x + v_new * dt, v_new)


forward_euler.traits = StepperTraits(
    global_order=1, frequency_order=2, free_fall_coeff=-0.5, uses_jacobian=False
)
symplectic_euler.traits = StepperTraits(
    global_order=1, frequency_order=2, free_fall_coeff=+0.5, uses_jacobian=False
)
implicit_euler.traits = StepperTraits(
    global_order=1, frequency_order=2, free_fall_coeff=+0.5, uses_jacobian=True
)

#: Registry of steppers by name.  Tests parametrise over it at collection time.
STEPPERS: dict[str, Stepper] = {
    "forward_euler": forward_euler,
    "symplectic_euler": symplectic_euler,
    "implicit_euler": implicit_euler,
}
