"""Energies, strain and the stable-step estimate, checked against closed forms
and against the actual stability of the steppers."""

import math

import numpy as np
import pytest

import fuzzycloth.plant as P
from fuzzycloth.plant import FamilySpec, Gravity, build_cloth, initial_state
from fuzzycloth.plant import diagnostics as D
from plant_helpers import SPRING_M, SPRING_OMEGA, displaced_spring_state, single_spring


def test_energies_and_strain_of_a_single_spring():
    model = build_cloth(2, 1, 1.0, 0.3, {"structural": FamilySpec(50.0)}, forces=[Gravity((0, -10.0, 0))])
    x = np.array([[0.0, 0.0, 0.0], [0.0, -1.2, 0.0]])
    v = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0]])
    s = initial_state(model, x=x, v=v)
    assert D.kinetic_energy(model, s) == pytest.approx(0.5 * 0.3 * 25.0)
    assert D.spring_potential_energy(model, x) == pytest.approx(0.5 * 50.0 * 0.04)
    assert D.gravity_potential_energy(model, x) == pytest.approx(0.3 * 10.0 * -1.2)
    np.testing.assert_allclose(D.strain(model, x), [0.2])
    assert D.max_strain(model, x) == pytest.approx(0.2)
    assert D.is_finite(s)
    bad = initial_state(model)
    bad.x[1, 0] = np.nan
    assert not D.is_finite(bad)
    assert D.gravity_potential_energy(single_spring(), x) == 0.0  # no gravity declared


def test_omega_max_single_spring():
    est = D.stable_step_estimate(single_spring())
    assert est["omega_max"] == pytest.approx(SPRING_OMEGA, rel=1e-12)
    assert est["omega_max_gershgorin"] >= est["omega_max"] * (1 - 1e-12)
    assert est["forward_euler_dt_max"] == 0.0  # undamped forward Euler: never stable
    assert est["symplectic_euler_dt_max"] == pytest.approx(2.0 / SPRING_OMEGA)


def test_omega_max_fixed_free_chain_eigsh():
    # fixed-free chain of n masses: omega_j = 2 sqrt(k/m) sin((2j-1) pi / (2 (2n+1)))
    n, k, m = 30, 180.0, 0.3
    model = build_cloth(n + 1, 1, 0.1, m, {"structural": FamilySpec(k)}, pins=[0])
    est = D.stable_step_estimate(model)
    assert est["eig_method"] == "scipy.sparse.linalg.eigsh"
    exact = 2 * math.sqrt(k / m) * math.sin((2 * n - 1) * math.pi / (2 * (2 * n + 1)))
    assert est["omega_max"] == pytest.approx(exact, rel=1e-8)
    assert exact <= est["omega_max_gershgorin"] <= 2 * math.sqrt(k / m) * (1 + 1e-12)


def _envelope_growth(stepper, model, dt, n_steps=3000, window=500):
    """max |u| over the last `window` steps / max |u| over the first `window`,
    or inf as soon as |u| exceeds 100x its start (the linear regime ends at
    |u| = L0 = 100 A, where the spring passes through zero length).

    ~1 for a bounded orbit (near the symplectic limit the orbit is a very
    eccentric ellipse, so |u| itself is no stability measure), < 1 decaying."""
    s = displaced_spring_state(model)
    u0 = abs(s.x[1, 1] + 1.0)
    u = np.empty(n_steps)
    for q in range(n_steps):
        s = stepper(model, s, dt)
        u[q] = abs(s.x[1, 1] + 1.0)
        if not u[q] <= 100 * u0:
            return math.inf
    return u[-window:].max() / u[:window].max()


@pytest.mark.parametrize("zeta", [0.0, 0.3])
def test_symplectic_limit_is_sharp(zeta):
    model = single_spring(2 * zeta * SPRING_M * SPRING_OMEGA)
    lim = D.stable_step_estimate(model, damping_ratio=zeta)["symplectic_euler_dt_max"]
    assert lim == pytest.approx(2 * (math.sqrt(1 + zeta**2) - zeta) / SPRING_OMEGA)
    assert _envelope_growth(P.symplectic_euler, model, 0.98 * lim) < 1.05
    assert _envelope_growth(P.symplectic_euler, model, 1.02 * lim) > 10


def test_forward_euler_limit_is_sharp_and_drag_zeta_reported():
    zeta = 0.3
    model = single_spring(2 * zeta * SPRING_M * SPRING_OMEGA)
    est = D.stable_step_estimate(model)
    assert est["drag_damping_ratio_at_omega_max"] == pytest.approx(zeta)
    lim = est["forward_euler_dt_max_with_drag"]
    assert lim == pytest.approx(2 * zeta / SPRING_OMEGA)
    assert _envelope_growth(P.forward_euler, model, 0.98 * lim) < 1.05
    assert _envelope_growth(P.forward_euler, model, 1.02 * lim) > 10


def test_invalid_damping_ratio():
    with pytest.raises(ValueError):
        D.stable_step_estimate(single_spring(), damping_ratio=-0.1)
