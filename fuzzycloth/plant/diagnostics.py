"""Energies, strain, finiteness and a stable-step estimate."""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import forces as _forces
from .model import ClothModel, ClothState

__all__ = [
    "kinetic_energy",
    "spring_potential_energy",
    "gravity_potential_energy",
    "mechanical_energy",
    "strain",
    "max_strain",
    "is_finite",
    "stiffness_at_rest",
    "forward_euler_dt_limit",
    "symplectic_euler_dt_limit",
    "stable_step_estimate",
    "step_work",
    "omega_max",
]


def kinetic_energy(model: ClothModel, state: ClothState) -> float:
    """sum 1/2 m |v|^2."""
    v = state.v
    return float(0.5 * np.sum(model.mass * np.einsum("na,na->n", v, v)))


def spring_potential_energy(model: ClothModel, x: np.ndarray) -> float:
    """sum 1/2 k (|d| - L0)^2."""
    if model.n_springs == 0:
        return 0.0
    d = x[model.spring_j] - x[model.spring_i]
    ext = np.linalg.norm(d, axis=1) - model.rest_length
    return float(0.5 * np.sum(model.stiffness * ext * ext))


def gravity_potential_energy(model: ClothModel, x: np.ndarray) -> float:
    """-sum m g.x over the declared Gravity terms (0 if none)."""
    return float(sum(term.potential_energy(model, x) for term in model.force_terms(_forces.Gravity)))


def mechanical_energy(model: ClothModel, state: ClothState) -> float:
    """Kinetic + spring + gravity potential energy."""
    return (
        kinetic_energy(model, state)
        + spring_potential_energy(model, state.x)
        + gravity_potential_energy(model, state.x)
    )


def strain(model: ClothModel, x: np.ndarray) -> np.ndarray:
    """(S,) engineering strain (|d| - L0) / L0."""
    if model.n_springs == 0:
        return np.zeros(0)
    d = x[model.spring_j] - x[model.spring_i]
    return (np.linalg.norm(d, axis=1) - model.rest_length) / model.rest_length


def max_strain(model: ClothModel, x: np.ndarray) -> float:
    """max |strain| over springs (0 with no springs; nan propagates)."""
    s = strain(model, x)
    return float(np.max(np.abs(s))) if s.size else 0.0


def is_finite(state: ClothState) -> bool:
    return bool(
        np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.v)) and np.all(np.isfinite(state.f_eff))
        and math.isfinite(state.t)
    )


def stiffness_at_rest(model: ClothModel) -> sp.csr_matrix:
    """K = -df_spring/dx at the rest positions (3N x 3N, symmetric PSD)."""
    x = np.asarray(model.rest_positions)
    dfdx, _ = _forces.spring_jacobian(model, x, np.zeros_like(x))
    return (-dfdx).tocsr()


def forward_euler_dt_limit(omega: float, zeta: float) -> float:
    """Largest dt with |1 + dt mu| <= 1 for both roots mu of mu^2 + 2 zeta omega mu + omega^2.

    zeta < 1: dt <= 2 zeta / omega (0 when undamped); zeta >= 1:
    dt <= 2 / (omega (zeta + sqrt(zeta^2 - 1))).
    """
    if omega <= 0:
        return math.inf
    if zeta < 1:
        return 2.0 * zeta / omega
    return 2.0 / (omega * (zeta + math.sqrt(zeta * zeta - 1.0)))


def symplectic_euler_dt_limit(omega: float, zeta: float) -> float:
    """dt <= 2 (sqrt(1 + zeta^2) - zeta) / omega (2/omega when undamped)."""
    if omega <= 0:
        return math.inf
    return 2.0 * (math.sqrt(1.0 + zeta * zeta) - zeta) / omega


def stable_step_estimate(model: ClothModel, damping_ratio: float = 0.0) -> dict:
    """Stable step limits at rest for the explicit steppers.

    omega_max^2 is the largest eigenvalue of M^-1 K on the free DOFs (pinned at
    t = 0), computed on the symmetric form M^-1/2 K M^-1/2 with
    ``scipy.sparse.linalg.eigsh`` (dense ``eigvalsh`` for tiny systems).  The
    Gershgorin row-sum bound gives a cheap, safe (smaller) omega bound.
    ``damping_ratio`` is the zeta used for the limits; in addition, if the mass
    is uniform and Drag terms are declared, the zeta that the drag gives the
    fastest mode, c / (2 m omega_max), and the limits with it are reported.
    K stiffens as springs stretch, so limits computed at rest are optimistic.
    """
    zeta = float(damping_ratio)
    if not math.isfinite(zeta) or zeta < 0:
        raise ValueError(f"damping_ratio must be >= 0, got {damping_ratio!r}")
    free = np.repeat(~model.pinned_mask(0.0), 3)
    idx = np.flatnonzero(free)
    out = {"n_free_dofs": int(idx.size), "damping_ratio": zeta}
    if model.n_springs == 0 or idx.size == 0:
        omega2, gersh = 0.0, 0.0
        out["eig_method"] = "none"
    else:
        k = stiffness_at_rest(model)[idx][:, idx]
        s = sp.diags(1.0 / np.sqrt(model.mass_dofs[idx]))
        a = (s @ k @ s).tocsr()
        gersh = float(np.max(np.asarray(abs(a).sum(axis=1)).ravel()))
        if idx.size <= 64:
            omega2 = float(np.linalg.eigvalsh(a.toarray())[-1])
            out["eig_method"] = "numpy.linalg.eigvalsh"
        else:
            omega2 = float(spla.eigsh(a, k=1, which="LA", return_eigenvectors=False, tol=1e-10)[0])
            out["eig_method"] = "scipy.sparse.linalg.eigsh"
    omega = math.sqrt(max(omega2, 0.0))
    omega_g = math.sqrt(max(gersh, 0.0))
    out.update(
        omega_max=omega,
        omega_max_gershgorin=omega_g,
        forward_euler_dt_max=forward_euler_dt_limit(omega, zeta),
        symplectic_euler_dt_max=symplectic_euler_dt_limit(omega, zeta),
        forward_euler_dt_max_gershgorin=forward_euler_dt_limit(omega_g, zeta),
        symplectic_euler_dt_max_gershgorin=symplectic_euler_dt_limit(omega_g, zeta),
        implicit_euler_dt_max=math.inf,
    )
    drags = model.force_terms(_forces.Drag)
    m = np.asarray(model.mass)
    if drags and omega > 0 and np.all(m == m[0]):
        c = sum(d.c for d in drags)
        z = c / (2.0 * float(m[0]) * omega)
        out.update(
            drag_damping_ratio_at_omega_max=z,
            forward_euler_dt_max_with_drag=forward_euler_dt_limit(omega, z),
            symplectic_euler_dt_max_with_drag=symplectic_euler_dt_limit(omega, z),
        )
    return out


def step_work(model: ClothModel, x: np.ndarray, v: np.ndarray, t: float, dx: np.ndarray) -> dict:
    """Work done in one step by the non-conservative forces, evaluated at the step's start
    (x, v, t) on the step's displacement dx: {"wind", "drag", "spring_damping"}.

    Gravity and the springs' elastic force are potentials (their energies are
    :func:`gravity_potential_energy` and :func:`spring_potential_energy`), so the balance
    ``E(t) - E(0) - sum of these works`` measures how far a stepper conserves energy: it is
    O(dt) for a first-order stepper. Only declared terms are evaluated.
    """
    out = {"wind": 0.0, "drag": 0.0, "spring_damping": 0.0}
    winds = model.force_terms(_forces.Wind)
    if winds:
        total = dx.sum(axis=0)
        out["wind"] = float(sum(np.dot(np.asarray(w.vector) * w.magnitude_factor(t), total) for w in winds))
    drags = model.force_terms(_forces.Drag)
    if drags:
        vdx = float(np.einsum("na,na->", v, dx))
        out["drag"] = float(sum(-d.c * vdx for d in drags))
    if model.n_springs and model.has_spring_damping:
        _, _, _, u = _forces._spring_geometry(model, x)
        i, j = model.spring_i, model.spring_j
        wu = np.einsum("sa,sa->s", v[j] - v[i], u)
        out["spring_damping"] = float(np.sum(model.spring_damping * wu * np.einsum("sa,sa->s", u, dx[i] - dx[j])))
    return out


def omega_max(model: ClothModel, x: np.ndarray | None = None, t: float = 0.0) -> float:
    """Largest sqrt(eigenvalue) of M^-1 K on the free DOFs (pinned at t), K = -df_spring/dx at
    positions x (the rest positions if None). At a stretched state K includes the geometric
    stiffness, so this is the step-limiting frequency of the state the run reached."""
    free = np.repeat(~model.pinned_mask(t), 3)
    idx = np.flatnonzero(free)
    if model.n_springs == 0 or idx.size == 0:
        return 0.0
    xx = np.asarray(model.rest_positions if x is None else x, dtype=float)
    dfdx, _ = _forces.spring_jacobian(model, xx, np.zeros_like(xx))
    k = (-dfdx).tocsr()[idx][:, idx]
    s = sp.diags(1.0 / np.sqrt(model.mass_dofs[idx]))
    a = (s @ k @ s).tocsr()
    a = 0.5 * (a + a.T)
    if idx.size <= 64:
        w = float(np.linalg.eigvalsh(a.toarray())[-1])
    else:
        w = float(spla.eigsh(a, k=1, which="LA", return_eigenvectors=False, tol=1e-8)[0])
    return math.sqrt(max(w, 0.0))
