"""Reference solution of the exact cloth ODE with a tight-tolerance integrator.

``x' = v``, ``v' = F(x, v, t)/m`` with pinned nodes held (x' = v' = 0).
Integration is split at pin release times: a pin released at ``t_r`` holds
its node on ``[.., t_r)`` and frees it (with zero velocity) from ``t_r`` on.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_ivp

from . import forces as _forces
from .model import ClothModel, ClothState

__all__ = ["ReferenceResult", "reference_solution"]

_NEEDS_JACOBIAN = {"Radau", "BDF", "LSODA"}


@dataclass(frozen=True, eq=False)
class ReferenceResult:
    """t (T,), positions and velocities (T, N, 3), and how they were obtained."""

    t: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    method: str
    rtol: float
    atol: float
    nfev: int
    segments: tuple[tuple[float, float], ...] = field(default=())

    def describe(self) -> str:
        return (
            f"scipy solve_ivp {self.method}, rtol={self.rtol:g}, atol={self.atol:g}, "
            f"{self.nfev} function evaluations, {len(self.segments)} segment(s), "
            f"{self.t.size} output times"
        )


def _rhs_factory(model: ClothModel, pinned: np.ndarray):
    n = model.n_nodes
    free = ~pinned
    inv_m = model.inv_mass[:, None]

    def rhs(t, y):
        x = y[: 3 * n].reshape(n, 3)
        v = y[3 * n :].reshape(n, 3) * free[:, None]
        a = _forces.total_force(model, x, v, t) * inv_m
        a[pinned] = 0.0
        return np.concatenate([v.ravel(), a.ravel()])

    def jac(t, y):
        x = y[: 3 * n].reshape(n, 3)
        v = y[3 * n :].reshape(n, 3) * free[:, None]
        fd = np.repeat(free, 3).astype(float)
        pf = sp.diags(fd)
        minv = sp.diags(np.repeat(model.inv_mass, 3) * fd)
        dfdx, dfdv = _forces.total_jacobian(model, x, v, t)
        z = sp.csr_matrix((3 * n, 3 * n))
        jx = z if dfdx is None else minv @ dfdx
        jv = z if dfdv is None else minv @ dfdv @ pf
        return sp.bmat([[None, pf], [jx, jv]], format="csr") if n else z

    return rhs, jac


def reference_solution(
    model: ClothModel,
    state0: ClothState,
    t_eval,
    *,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> ReferenceResult:
    """Integrate the exact ODE from ``state0`` and sample it at ``t_eval``.

    ``t_eval`` must be sorted and ``>= state0.t``.  For implicit methods
    (Radau, BDF, LSODA) the analytic sparse Jacobian is supplied.
    """
    te = np.asarray(t_eval, dtype=float).reshape(-1)
    if te.size == 0:
        raise ValueError("t_eval is empty")
    if not np.all(np.isfinite(te)):
        raise ValueError("t_eval must be finite")
    if np.any(np.diff(te) < 0):
        raise ValueError("t_eval must be sorted")
    t0 = float(state0.t)
    if te[0] < t0:
        raise ValueError(f"t_eval starts at {te[0]!r}, before the state's time {t0!r}")
    if not (rtol > 0 and atol > 0):
        raise ValueError("rtol and atol must be > 0")

    n = model.n_nodes
    t_end = float(te[-1])
    cuts = [r for r in model.release_times if t0 < r < t_end]
    bounds = [t0] + cuts + [t_end]
    y = np.concatenate([np.asarray(state0.x, float).ravel(), np.asarray(state0.v, float).ravel()])
    pinned0 = model.pinned_mask(t0)
    y[3 * n :].reshape(n, 3)[pinned0] = 0.0

    pos = np.empty((te.size, n, 3))
    vel = np.empty((te.size, n, 3))
    nfev = 0
    segments = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        pinned = model.pinned_mask(a)
        # outputs in [a, b) belong to this segment; the last one also takes b
        last = b == t_end
        sel = (te >= a) & ((te <= b) if last else (te < b))
        if b > a:
            rhs, jac = _rhs_factory(model, pinned)
            kw = {"jac": jac} if method in _NEEDS_JACOBIAN else {}
            pts = te[sel]
            sol = solve_ivp(
                rhs, (a, b), y, method=method, rtol=rtol, atol=atol,
                t_eval=np.unique(np.concatenate([pts, [b]])), **kw,
            )
            if not sol.success:
                raise RuntimeError(f"reference integration failed on [{a}, {b}]: {sol.message}")
            nfev += int(sol.nfev)
            segments.append((a, b))
            ys = sol.y.T  # rows at unique(pts + [b])
            where = np.searchsorted(sol.t, pts)
            out = ys[where]
            y = ys[-1].copy()
        else:
            out = np.repeat(y[None, :], int(sel.sum()), axis=0)
        pos[sel] = out[:, : 3 * n].reshape(-1, n, 3)
        vel[sel] = out[:, 3 * n :].reshape(-1, n, 3)
    return ReferenceResult(
        t=te, positions=pos, velocities=vel, method=method, rtol=float(rtol),
        atol=float(atol), nfev=nfev, segments=tuple(segments),
    )
