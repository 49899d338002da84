"""Forces of the mass-spring cloth and their Jacobians (paper Eq. 2-5, 11, 12).

A force term is a small frozen dataclass with

* ``force(model, x, v, t) -> (N, 3)``
* optionally ``jacobian(model, x, v, t) -> (dfdx, dfdv)``, each a scipy.sparse
  (3N x 3N) matrix or ``None`` (meaning zero).  A term without a ``jacobian``
  method is treated as having a zero Jacobian.

Degrees of freedom are ordered node-major: dof ``3*n + a`` is component ``a``
of node ``n``.  Everything is vectorised over springs and nodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np
import scipy.sparse as sp

from . import kernels as _kernels

__all__ = [
    "Gravity",
    "Drag",
    "Wind",
    "spring_forces",
    "spring_jacobian",
    "spring_lengths",
    "total_force",
    "total_jacobian",
]

SparseOrNone = Optional[sp.spmatrix]

#: below this length a spring has no defined direction; its unit vector is
#: taken as zero (a degenerate configuration, reported by diagnostics.strain).
_TINY_LENGTH = 1e-300


def _vec3(value, what: str) -> tuple[float, float, float]:
    a = np.asarray(value, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"{what} must be a 3-vector, got {value!r}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be finite, got {value!r}")
    return tuple(float(c) for c in a)


def _real(value, what: str, *, minimum: Optional[float] = None) -> float:
    try:
        r = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number, got {value!r}") from None
    if isinstance(value, bool) or not math.isfinite(r):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    if minimum is not None and r < minimum:
        raise ValueError(f"{what} must be >= {minimum}, got {value!r}")
    return r


# ---------------------------------------------------------------------------
# springs
# ---------------------------------------------------------------------------


def _spring_geometry(model, x):
    d = x[model.spring_j] - x[model.spring_i]  # (S, 3)
    length = np.sqrt(np.einsum("sa,sa->s", d, d))
    safe = np.where(length > _TINY_LENGTH, length, 1.0)
    u = d / safe[:, None]
    u[length <= _TINY_LENGTH] = 0.0
    return d, length, safe, u


def _scatter(model, f_on_i: np.ndarray) -> np.ndarray:
    """Per-node sum: +f on each spring's i end, -f on its j end."""
    n = model.n_nodes
    idx = model._spring_scatter_index
    out = np.empty((n, 3))
    w = np.concatenate([f_on_i, -f_on_i])
    for a in range(3):  # three components, not a loop over springs
        out[:, a] = np.bincount(idx, weights=w[:, a], minlength=n)
    return out


def spring_forces(model, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Spring forces on every node, (N, 3) (Eq. 2 / 11).

    Per spring, with ``d = x_j - x_i``, ``u = d/|d|``:
    ``f_i = k (|d| - L0) u + c ((v_j - v_i) . u) u`` and ``f_j = -f_i``.
    The damping part is only computed if some spring has ``c != 0``.
    """
    if model.n_springs == 0:
        return np.zeros((model.n_nodes, 3))
    if _kernels.fast():
        return _kernels.spring_forces(model, x, v)
    return spring_forces_plain(model, x, v)


def spring_forces_plain(model, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The plain numpy :func:`spring_forces` (the reference the kernels are tested against)."""
    if model.n_springs == 0:
        return np.zeros((model.n_nodes, 3))
    _, length, _, u = _spring_geometry(model, x)
    mag = model.stiffness * (length - model.rest_length)
    if model.has_spring_damping:
        w = v[model.spring_j] - v[model.spring_i]
        mag = mag + model.spring_damping * np.einsum("sa,sa->s", w, u)
    return _scatter(model, mag[:, None] * u)


def spring_lengths(model, x: np.ndarray) -> np.ndarray:
    """(S,) length of every spring at positions x, in the model's spring order. On the compiled
    kernels one pass with no (S, 3) temporaries (a monitor that needs the strain every step
    costs the (S,) result only)."""
    if _kernels.fast() and model.n_springs:
        return _kernels.spring_lengths(model, x)
    return spring_lengths_plain(model, x)


def spring_lengths_plain(model, x: np.ndarray) -> np.ndarray:
    """The plain numpy :func:`spring_lengths`."""
    if model.n_springs == 0:
        return np.zeros(0)
    d = x[model.spring_j] - x[model.spring_i]
    return np.sqrt(np.einsum("sa,sa->s", d, d))


def _assemble(model, block: np.ndarray) -> sp.csr_matrix:
    """(3N x 3N) CSR matrix from per-spring 3x3 blocks ``B = df_i/dd``.

    The four node blocks of a spring are (i,i): -B, (i,j): +B, (j,i): +B,
    (j,j): -B.  Assembly uses a sparsity pattern cached on the model, so each
    call is one bincount over the 36 S block entries.
    """
    inverse, indices, indptr, nnz = model._jacobian_pattern
    vals = np.stack([-block, block, block, -block], axis=1)  # (S, 4, 3, 3)
    data = np.bincount(inverse, weights=vals.ravel(), minlength=nnz)
    n = model.n_dofs
    return sp.csr_matrix((data, indices, indptr), shape=(n, n))


def spring_jacobian(model, x: np.ndarray, v: np.ndarray) -> Tuple[sp.csr_matrix, sp.csr_matrix]:
    """Exact Jacobian ``(df/dx, df/dv)`` of :func:`spring_forces`, sparse CSR 3N x 3N.

    Per spring, ``B = df_i/dd``:
    ``k [(1 - L0/l) I + (L0/l) u u^T] + (c/l) [u (P w)^T + (w.u) P]`` with
    ``P = I - u u^T``, ``w = v_j - v_i``; and ``df_i/dw = c u u^T``.
    ``df/dv`` is an empty (all-zero) CSR matrix when no spring is damped.
    """
    s = model.n_springs
    n = model.n_dofs
    if s == 0:
        z = sp.csr_matrix((n, n))
        return z, z.copy()
    _, length, safe, u = _spring_geometry(model, x)
    eye = np.eye(3)
    uu = u[:, :, None] * u[:, None, :]  # (S, 3, 3)
    ratio = model.rest_length / safe
    k = model.stiffness
    bx = (k * (1.0 - ratio))[:, None, None] * eye + (k * ratio)[:, None, None] * uu
    if model.has_spring_damping:
        c = model.spring_damping
        w = v[model.spring_j] - v[model.spring_i]
        wu = np.einsum("sa,sa->s", w, u)
        proj = eye - uu
        pw = w - wu[:, None] * u
        bx = bx + (c / safe)[:, None, None] * (u[:, :, None] * pw[:, None, :] + wu[:, None, None] * proj)
        return _assemble(model, bx), _assemble(model, c[:, None, None] * uu)
    return _assemble(model, bx), sp.csr_matrix((n, n))


# ---------------------------------------------------------------------------
# external / extra force terms
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Gravity:
    """F = m g (Eq. 3)."""

    g: tuple[float, float, float] = (0.0, -9.81, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "g", _vec3(self.g, "gravity g"))

    def force(self, model, x, v, t) -> np.ndarray:
        return model.mass[:, None] * np.asarray(self.g)

    def jacobian(self, model, x, v, t):
        return None, None

    def potential_energy(self, model, x) -> float:
        return float(-np.sum(model.mass * (x @ np.asarray(self.g))))


@dataclass(frozen=True)
class Drag:
    """F = -c v on every node (the paper's damping, Eq. 4)."""

    c: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "c", _real(self.c, "drag coefficient c", minimum=0.0))

    def force(self, model, x, v, t) -> np.ndarray:
        return -self.c * v

    def jacobian(self, model, x, v, t):
        n = model.n_dofs
        return None, sp.diags(np.full(n, -self.c), format="csr")


@dataclass(frozen=True)
class Wind:
    """Constant force per node, ``vector * (1 + a sin(2 pi f t))``.

    The gust factor is only evaluated when a gust is declared (a != 0).
    """

    vector: tuple[float, float, float]
    gust_amplitude: float = 0.0
    gust_frequency: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "vector", _vec3(self.vector, "wind vector"))
        object.__setattr__(self, "gust_amplitude", _real(self.gust_amplitude, "wind gust_amplitude"))
        object.__setattr__(
            self, "gust_frequency", _real(self.gust_frequency, "wind gust_frequency", minimum=0.0)
        )

    def magnitude_factor(self, t: float) -> float:
        if self.gust_amplitude == 0.0:
            return 1.0
        return 1.0 + self.gust_amplitude * math.sin(2.0 * math.pi * self.gust_frequency * t)

    def force_vector(self, t: float) -> np.ndarray:
        """(3,) the force on every node at time t (the compiled kernels read this)."""
        return np.asarray(self.vector) * self.magnitude_factor(t)

    def force(self, model, x, v, t) -> np.ndarray:
        return np.broadcast_to(self.force_vector(t), (model.n_nodes, 3)).copy()

    def jacobian(self, model, x, v, t):
        return None, None


# the terms the compiled kernels reduce to numbers (kernels.terms.KNOWN_TERMS)
_kernels.know(Gravity, "gravity")
_kernels.know(Drag, "drag")
_kernels.know(Wind, "wind")


# ---------------------------------------------------------------------------
# totals
# ---------------------------------------------------------------------------


def total_force(model, x: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
    """Springs (if any) plus every declared force term (Eq. 5 / 12), (N, 3).

    Pinned nodes' force is returned too; the steppers zero their motion.
    """
    if _kernels.fast() and model.n_springs:
        return _kernels.total_force(model, x, v, t)
    return total_force_plain(model, x, v, t)


def total_force_plain(model, x: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
    """The plain numpy :func:`total_force`."""
    if model.n_springs:
        f = spring_forces_plain(model, x, v)
    else:
        f = np.zeros((model.n_nodes, 3))
    for term in model.forces:
        f += term.force(model, x, v, t)
    return f


def _add(a: SparseOrNone, b: SparseOrNone) -> SparseOrNone:
    if a is None:
        return b
    if b is None:
        return a
    return a + b


def total_jacobian(model, x: np.ndarray, v: np.ndarray, t: float) -> Tuple[SparseOrNone, SparseOrNone]:
    """``(df/dx, df/dv)`` of :func:`total_force`; ``None`` stands for zero."""
    dfdx: SparseOrNone = None
    dfdv: SparseOrNone = None
    if model.n_springs:
        dfdx, sv = spring_jacobian(model, x, v)
        if model.has_spring_damping:
            dfdv = sv
    for term in model.forces:
        jac = getattr(term, "jacobian", None)
        if jac is None:
            continue
        jx, jv = jac(model, x, v, t)
        dfdx, dfdv = _add(dfdx, jx), _add(dfdv, jv)
    return dfdx, dfdv
