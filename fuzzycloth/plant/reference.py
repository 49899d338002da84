"""Reference solution of the exact cloth ODE with a tight-tolerance integrator.

``x' = v``, ``v' = F(x, v, t)/m`` with pinned nodes held (x' = v' = 0).
Integration is split at pin release times: a pin released at ``t_r`` holds
its node on ``[.., t_r)`` and frees it (with zero velocity) from ``t_r`` on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_ivp

from . import forces as _forces
from .model import ClothModel, ClothState

__all__ = ["ReferenceResult", "reference_solution", "ReferenceIntegrator", "ReferenceFailed"]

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


class ReferenceFailed(RuntimeError):
    """The integrator gave up (step size too small, ...) at time ``t``."""

    def __init__(self, t: float, message: str):
        super().__init__(f"reference integration failed at t = {t:.6g}: {message}")
        self.t = float(t)


_SOLVERS = {"DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA"}


class ReferenceIntegrator:
    """The exact ODE from ``state0`` integrated on demand: ``positions_at(t)`` for increasing t.

    It steps scipy's solver (``scipy.integrate.DOP853`` etc.) only as far as the latest time
    asked for, and answers from the solver's dense output, as ``solve_ivp(t_eval=...)`` does;
    so memory does not grow with the number of output times, and a caller that stops early
    (a diverged run) stops the integration there. Pin releases split the integration as in
    :func:`reference_solution`. ``on_time(t)`` is called after every solver step (progress).
    """

    def __init__(self, model: ClothModel, state0: ClothState, t_end: float, *, method: str = "DOP853",
                 rtol: float = 1e-10, atol: float = 1e-12, on_time=None):
        if method not in _SOLVERS:
            raise ValueError(f"unknown method {method!r}")
        import scipy.integrate as si
        self._cls = getattr(si, method)
        self.model, self.method, self.rtol, self.atol = model, method, float(rtol), float(atol)
        self.on_time = on_time
        n = model.n_nodes
        t0 = float(state0.t)
        self.t_end = float(t_end)
        cuts = [r for r in model.release_times if t0 < r < self.t_end]
        self._bounds = [t0] + cuts + [self.t_end]
        y = np.concatenate([np.asarray(state0.x, float).ravel(), np.asarray(state0.v, float).ravel()])
        y[3 * n:].reshape(n, 3)[model.pinned_mask(t0)] = 0.0
        self._seg = -1
        self._y = y
        self.nfev = 0
        self.njev = 0
        self.nlu = 0
        self.steps = 0
        self._last_t = -math.inf
        self._next_segment()

    def _next_segment(self) -> None:
        self._seg += 1
        a, b = self._bounds[self._seg], self._bounds[self._seg + 1]
        self._a, self._b = a, b
        self._dense = None
        self._counted = False
        if b > a:
            rhs, jac = _rhs_factory(self.model, self.model.pinned_mask(a))
            kw = {"jac": jac} if self.method in _NEEDS_JACOBIAN else {}
            self._solver = self._cls(rhs, a, self._y, b, rtol=self.rtol, atol=self.atol, **kw)
        else:
            self._solver = None

    def _count(self, s) -> None:
        if not self._counted:
            self.nfev += int(getattr(s, "nfev", 0))
            self.njev += int(getattr(s, "njev", 0))
            self.nlu += int(getattr(s, "nlu", 0))
            self._counted = True

    def _finish_segment(self) -> None:
        s = self._solver
        while s is not None and s.status == "running":
            self._step(s)
        if s is not None:
            self._y = np.array(s.y)
            self._count(s)
        self._solver = None

    def _step(self, s) -> None:
        msg = s.step()
        self.steps += 1
        self._dense = None
        if s.status == "failed":
            raise ReferenceFailed(s.t, str(msg))
        if self.on_time is not None:
            self.on_time(float(s.t))

    def state_at(self, t: float) -> np.ndarray:
        """(6N,) [x, v] at time t (t not before the last time asked for, not after t_end)."""
        t = float(t)
        if t < self._last_t:
            raise ValueError(f"times must not decrease ({t!r} after {self._last_t!r})")
        if t > self.t_end * (1 + 1e-12) + 1e-300:
            raise ValueError(f"time {t!r} is after the end {self.t_end!r}")
        self._last_t = t
        while t >= self._b and self._seg < len(self._bounds) - 2:
            self._finish_segment()
            self._next_segment()
        s = self._solver
        if s is None:
            return self._y.copy()
        while s.t < t and s.status == "running":
            self._step(s)
        if t >= s.t:
            return np.array(s.y)
        if self._dense is None:
            self._dense = s.dense_output()
        return self._dense(t)

    def positions_at(self, t: float) -> np.ndarray:
        n = self.model.n_nodes
        return self.state_at(t)[: 3 * n].reshape(n, 3)

    def evaluations(self) -> int:
        """Right-hand-side evaluations so far."""
        s = self._solver
        return self.nfev + (int(getattr(s, "nfev", 0)) if s is not None and not self._counted else 0)
