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

from dataclasses import dataclass, replace
from typing import Callable, Optional

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import forces as _forces
from . import kernels as _kernels
from .checks import check_state
from .model import ClothModel, ClothState, SolveStats, check_dt

__all__ = [
    "StepperTraits",
    "check_dt",
    "forward_euler",
    "symplectic_euler",
    "implicit_euler",
    "STEPPERS",
    "Stepper",
    "advance",
    "block_advance",
    "substepped",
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
    check_state(model, state)  # wrong type, shape, NaN/inf named, not stepped
    pinned = model._pinned(state.t)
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


def _explicit_fast(model, state, dt, symplectic: bool) -> ClothState:
    if model.stencil is not None and not _kernels.static_terms(model)[3]:
        # the stencil kernels treat pinned nodes' input velocity as 0 themselves (no copy of v)
        dt = check_dt(dt)
        check_state(model, state, scan=False)     # the kernel scans x, v and f_eff for NaN / inf
        pinned = model._pinned(state.t)
        x_new, v_new, f_eff = _kernels.explicit_step(model, state.x, state.v, state.t, dt, pinned, symplectic,
                                                     state.f_eff)
        return ClothState(x=x_new, v=v_new, f_eff=f_eff, t=state.t + dt, step=state.step + 1)
    dt, pinned, anyp, v = _begin(model, state, dt)
    if model.stencil is not None:
        x_new, v_new, f_eff = _kernels.explicit_step(model, state.x, v, state.t, dt, pinned, symplectic)
        return ClothState(x=x_new, v=v_new, f_eff=f_eff, t=state.t + dt, step=state.step + 1)
    x = np.ascontiguousarray(state.x, dtype=float)
    v = np.ascontiguousarray(v, dtype=float)
    x_new, v_new, f_eff = _kernels.explicit_step(model, x, v, state.t, dt, pinned, symplectic)
    return ClothState(x=x_new, v=v_new, f_eff=f_eff, t=state.t + dt, step=state.step + 1)


def forward_euler(model: ClothModel, state: ClothState, dt: float) -> ClothState:
    """a = F(x, v, t)/m;  x' = x + v dt (old v);  v' = v + a dt."""
    if _kernels.fast() and isinstance(model, ClothModel) and model.n_springs:
        return _explicit_fast(model, state, dt, False)
    return forward_euler_plain(model, state, dt)


def forward_euler_plain(model: ClothModel, state: ClothState, dt: float) -> ClothState:
    """forward_euler in plain numpy (the twin the kernels are tested against)."""
    dt, pinned, anyp, v = _begin(model, state, dt)
    a = _forces.total_force(model, state.x, v, state.t) * model.inv_mass[:, None]
    return _finish(model, state, dt, pinned, anyp, state.x + v * dt, v + a * dt)


def symplectic_euler(model: ClothModel, state: ClothState, dt: float) -> ClothState:
    """a = F(x, v, t)/m;  v' = v + a dt;  x' = x + v' dt (new v), Eq. 6-8."""
    if _kernels.fast() and isinstance(model, ClothModel) and model.n_springs:
        return _explicit_fast(model, state, dt, True)
    return symplectic_euler_plain(model, state, dt)


def symplectic_euler_plain(model: ClothModel, state: ClothState, dt: float) -> ClothState:
    """symplectic_euler in plain numpy (the twin the kernels are tested against)."""
    dt, pinned, anyp, v = _begin(model, state, dt)
    a = _forces.total_force(model, state.x, v, state.t) * model.inv_mass[:, None]
    v_new = v + a * dt
    if anyp:
        v_new[pinned] = 0.0
    return _finish(model, state, dt, pinned, anyp, state.x + v_new * dt, v_new)


def implicit_euler(model: ClothModel, state: ClothState, dt: float) -> ClothState:
    """Baraff & Witkin 1998, one linearised solve per step.

    ``(M - dt df/dv - dt^2 df/dx) dv = dt (f + dt df/dx v)`` on the free degrees
    of freedom only (dv = 0 on pinned nodes, which is exact, not a penalty).
    ``v' = v + dv``, ``x' = x + v' dt``.

    With the compiled kernels the system is assembled into a fixed block pattern
    and solved by block-Jacobi preconditioned CG (BiCGSTAB when springs are
    damped, which makes the matrix unsymmetric) to a relative residual of
    ``kernels.IMPLICIT_RTOL``, starting from the previous step's ``state.dv``;
    if it does not converge (or the matrix is not positive definite for CG)
    the step falls back to the sparse LU of :func:`implicit_euler_plain`.
    The new state carries ``dv`` (the next step's start) and ``solve``
    (:class:`SolveStats`: solver, iterations, residual).
    """
    if _kernels.fast() and isinstance(model, ClothModel) and model.n_springs and _kernels.known_terms_only(model):
        return _implicit_fast(model, state, dt)
    return implicit_euler_plain(model, state, dt)


def _implicit_fast(model: ClothModel, state: ClothState, dt: float) -> ClothState:
    dt, pinned, anyp, v = _begin(model, state, dt)
    x = np.ascontiguousarray(state.x, dtype=float)
    v = np.ascontiguousarray(v, dtype=float)
    rhs, D, G = _kernels.implicit_system(model, x, v, state.t, dt, pinned)
    start = state.dv if state.dv is not None and state.dv.shape == x.shape else None
    dv, iterations, residual, ok = _kernels.implicit_solve(model, rhs, D, G, pinned, start)
    if not ok:
        out = implicit_euler_plain(model, state, dt)
        solver = "cg" if not model.has_spring_damping else "bicgstab"
        return replace(out, solve=SolveStats(f"{solver}->splu", iterations, out.solve.residual))
    v_new = v + dv
    if anyp:
        v_new[pinned] = 0.0
    out = _finish(model, state, dt, pinned, anyp, x + v_new * dt, v_new)
    solver = "cg" if not model.has_spring_damping else "bicgstab"
    return replace(out, dv=dv, solve=SolveStats(solver, iterations, residual))


def implicit_euler_plain(model: ClothModel, state: ClothState, dt: float) -> ClothState:
    """implicit_euler with a sparse LU (scipy splu) of the free DOFs' matrix (the plain twin the kernels are tested against)."""
    dt, pinned, anyp, v = _begin(model, state, dt)
    x = state.x
    f = _forces.total_force(model, x, v, state.t).ravel()
    dfdx, dfdv = _forces.total_jacobian(model, x, v, state.t)
    vr = v.ravel()
    rhs = f if dfdx is None else f + dt * (dfdx @ vr)
    rhs = dt * rhs
    free = np.repeat(~pinned, 3)
    dv = np.zeros(model.n_dofs)
    solver, residual = "diagonal", 0.0
    if dfdx is None and dfdv is None:
        dv[free] = rhs[free] / model.mass_dofs[free]
    elif free.any():
        solver = "splu"
        a = sp.diags(model.mass_dofs, format="csr")
        if dfdv is not None:
            a = a - dt * dfdv
        if dfdx is not None:
            a = a - (dt * dt) * dfdx
        idx = np.flatnonzero(free)
        if anyp:
            a = a[idx][:, idx]
        b = rhs[idx]
        sol = spla.splu(a.tocsc(), permc_spec="MMD_AT_PLUS_A").solve(b)
        dv[idx] = sol
        bn = float(np.linalg.norm(b))
        residual = float(np.linalg.norm(b - a @ sol) / bn) if bn > 0 else 0.0
    v_new = (vr + dv).reshape(-1, 3)
    if anyp:
        v_new[pinned] = 0.0
    out = _finish(model, state, dt, pinned, anyp, x + v_new * dt, v_new)
    return replace(out, dv=dv.reshape(-1, 3), solve=SolveStats(solver, 0, residual))


# ---------------------------------------------------------------------------
# many steps per call
# ---------------------------------------------------------------------------


def _check_n(n) -> int:
    import numbers
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 0:
        raise ValueError(f"n must be a whole number of steps >= 0, got {n!r}")
    return int(n)


def advance(stepper: Stepper, model: ClothModel, state: ClothState, dt: float, n: int) -> ClothState:
    """The state after ``n`` steps of ``stepper`` from ``state``: its ``.advance(model, state, dt,
    n)`` when it has one (a block of steps per compiled call), else ``n`` calls. Pure, as the
    stepper. Equal (bit for bit on the compiled kernels) to ``n`` single steps, except that a
    block stops at the first step whose result is not finite and returns that state (its
    ``step`` says how many were taken; a further single step would refuse it)."""
    n = _check_n(n)
    adv = getattr(stepper, "advance", None)
    if adv is not None:
        return adv(model, state, dt, n)
    for _ in range(n):
        state = stepper(model, state, dt)
    return state


def block_advance(model: ClothModel, state: ClothState, dt: float, n: int, mode: int, single: Stepper,
                  gain: float = 0.0, curve=None) -> ClothState:
    """``n`` steps in compiled blocks (``kernels.STENCIL_*`` ``mode``) when the model is a stencil
    grid on the compiled kernels and has no force term the kernels do not know; otherwise ``n``
    calls of ``single``. A block never spans a pin release (the pinned set is fixed inside a
    compiled call) and reads the wind of each step's own time. ``single`` is also what runs the
    step a block refuses (a controller input it must refuse: the single step raises the
    controller's own error)."""
    n = _check_n(n)
    if n == 0:
        return state
    if not (_kernels.fast() and isinstance(model, ClothModel) and model.stencil is not None
            and not _kernels.static_terms(model)[3]):
        for _ in range(n):
            state = single(model, state, dt)
        return state
    dt = check_dt(dt)
    check_state(model, state, scan=False)     # the block's first step scans x, v and f_eff for NaN / inf
    ts = np.empty(n + 1)
    ts[0] = state.t
    ts[1:] = dt
    np.cumsum(ts, out=ts)            # sequential sums: the t of n single steps, bit for bit
    release = np.unique(model._pin_release[np.isfinite(model._pin_release)])
    seg = np.searchsorted(release, ts[:n], side="right") if release.size else np.zeros(n, dtype=np.int64)
    cuts = np.flatnonzero(np.diff(seg)) + 1
    bounds = [0, *cuts.tolist(), n]
    winds = _kernels.static_terms(model)[2]
    gusty = any(w.gust_amplitude != 0.0 for w in winds)
    x, v, f = state.x, state.v, state.f_eff
    for a, b in zip(bounds[:-1], bounds[1:]):
        t0 = float(ts[a])
        pinned = model._pinned(t0)
        wind = None
        if gusty:
            wind = np.zeros((b - a, 3))
            for w in winds:
                wind += np.array([w.force_vector(float(t)) for t in ts[a:b]])
        xo, vo, fo, done, bad, nf = _kernels.stencil_steps(model, mode, x, v, f, t0, dt, pinned, b - a, gain, curve,
                                                          winds=wind)
        if done < b - a or bad or nf:
            # stopped early: redo the steps before the one that stopped it (they land in fresh
            # arrays), then that step on its own (it raises a refusal, or gives the non-finite state)
            keep = done - 1
            if keep > 0:
                xo, vo, fo, _, _, _ = _kernels.stencil_steps(model, mode, x, v, f, t0, dt, pinned, keep, gain, curve,
                                                            winds=None if wind is None else wind[:keep])
            else:
                xo, vo, fo = x, v, f
            s = ClothState(x=xo, v=vo, f_eff=fo, t=float(ts[a + keep]), step=state.step + a + keep)
            return single(model, s, dt)
        x, v, f = xo, vo, fo
    return ClothState(x=x, v=v, f_eff=f, t=float(ts[n]), step=state.step + n)


def substepped(stepper: Stepper, k: int) -> Stepper:
    """``stepper`` taking ``k`` steps of ``dt / k`` for each step of ``dt`` (k = 1: ``stepper``
    itself). The state after one such step is, bit for bit, the state after ``k`` steps of
    ``stepper`` at ``dt / k`` (the same float), except ``step`` (one more, not k) and ``f_eff``
    (``mass * v / dt``, the contract's, for the step of dt). Its ``advance`` runs n steps as
    n * k substeps in one call of ``advance(stepper, ...)`` (compiled blocks where the stepper
    has them); stopped early at a non-finite substep, the state says how many steps of dt
    were begun."""
    k = _check_n(k)
    if k < 1:
        raise ValueError("substeps must be at least 1")
    if k == 1:
        return stepper

    def frames(state: ClothState, new: ClothState, dt: float) -> ClothState:
        done = -(-(new.step - state.step) // k)          # steps of dt begun
        return replace(new, step=state.step + done, f_eff=new.f_eff / k)

    def step(model: ClothModel, state: ClothState, dt: float) -> ClothState:
        dt = check_dt(dt)
        return frames(state, advance(stepper, model, state, dt / k, k), dt)

    def many(model: ClothModel, state: ClothState, dt: float, n: int) -> ClothState:
        dt = check_dt(dt)
        return frames(state, advance(stepper, model, state, dt / k, _check_n(n) * k), dt)

    step.advance = many
    step.substeps = k
    step.__name__ = f"{getattr(stepper, '__name__', 'stepper')}_x{k}"
    return step


forward_euler.advance = lambda model, state, dt, n: block_advance(model, state, dt, n, _kernels.STENCIL_FORWARD,
                                                                  forward_euler)
symplectic_euler.advance = lambda model, state, dt, n: block_advance(model, state, dt, n,
                                                                     _kernels.STENCIL_SYMPLECTIC, symplectic_euler)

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
