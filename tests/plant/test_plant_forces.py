"""Force terms and their Jacobians."""

import math

import numpy as np
import pytest
import scipy.sparse as sp

from fuzzycloth.plant import (
    Drag,
    FamilySpec,
    Gravity,
    Wind,
    build_cloth,
    spring_forces,
    spring_jacobian,
    total_force,
    total_jacobian,
)

DAMPED_FAMILIES = {
    "structural": FamilySpec(180.0, 0.7),
    "shear": FamilySpec(120.0, 0.3),
    "bend": FamilySpec(40.0, 0.1),
}


def _random_stretched(model, seed=0, scale=0.03):
    rng = np.random.default_rng(seed)
    x = model.rest_positions + scale * rng.standard_normal(model.rest_positions.shape)
    x = x * 1.1  # stretch every spring on average
    v = rng.standard_normal(x.shape)
    return x, v


def _fd_jacobian(fun, z, eps):
    """Central finite differences of fun: (N,3) -> (N,3), as a dense 3N x 3N."""
    n = z.size
    out = np.empty((n, n))
    flat = z.ravel()
    for q in range(n):  # test-only reference, not library code
        zp, zm = flat.copy(), flat.copy()
        zp[q] += eps
        zm[q] -= eps
        out[:, q] = (fun(zp.reshape(z.shape)) - fun(zm.reshape(z.shape))).ravel() / (2 * eps)
    return out


def test_spring_jacobian_matches_finite_differences():
    model = build_cloth(3, 3, 0.1, 0.3, DAMPED_FAMILIES)
    assert model.has_spring_damping and model.n_springs == 12 + 8 + 6
    x, v = _random_stretched(model)
    dfdx, dfdv = spring_jacobian(model, x, v)
    assert sp.issparse(dfdx) and dfdx.format == "csr" and dfdx.shape == (27, 27)
    assert sp.issparse(dfdv) and dfdv.format == "csr"
    fd_x = _fd_jacobian(lambda xx: spring_forces(model, xx, v), x, 1e-6)
    fd_v = _fd_jacobian(lambda vv: spring_forces(model, x, vv), v, 1e-6)
    scale_x, scale_v = np.abs(fd_x).max(), np.abs(fd_v).max()
    np.testing.assert_allclose(dfdx.toarray(), fd_x, rtol=0, atol=1e-7 * scale_x)
    np.testing.assert_allclose(dfdv.toarray(), fd_v, rtol=0, atol=1e-7 * scale_v)
    # the damping part makes df/dx non-symmetric; without it df/dx is symmetric
    assert np.abs(dfdx - dfdx.T).max() > 1e-3 * scale_x


def test_undamped_spring_jacobian_symmetric_and_dfdv_zero():
    fam = {k: FamilySpec(s.stiffness) for k, s in DAMPED_FAMILIES.items()}
    model = build_cloth(3, 3, 0.1, 0.3, fam)
    x, v = _random_stretched(model, seed=1)
    dfdx, dfdv = spring_jacobian(model, x, v)
    assert dfdv.nnz == 0
    np.testing.assert_allclose(dfdx.toarray(), dfdx.toarray().T, atol=1e-12)
    fd_x = _fd_jacobian(lambda xx: spring_forces(model, xx, v), x, 1e-6)
    np.testing.assert_allclose(dfdx.toarray(), fd_x, rtol=0, atol=1e-7 * np.abs(fd_x).max())


def test_total_jacobian_matches_finite_differences_with_drag_wind_gravity():
    model = build_cloth(
        3, 3, 0.1, 0.3, DAMPED_FAMILIES,
        forces=[Gravity(), Drag(2.5), Wind((2.0, 0.0, 0.1), 0.5, 1.0)],
    )
    x, v = _random_stretched(model, seed=2)
    t = 0.37
    dfdx, dfdv = total_jacobian(model, x, v, t)
    fd_x = _fd_jacobian(lambda xx: total_force(model, xx, v, t), x, 1e-6)
    fd_v = _fd_jacobian(lambda vv: total_force(model, x, vv, t), v, 1e-6)
    np.testing.assert_allclose(dfdx.toarray(), fd_x, rtol=0, atol=1e-7 * np.abs(fd_x).max())
    np.testing.assert_allclose(dfdv.toarray(), fd_v, rtol=0, atol=1e-7 * np.abs(fd_v).max())


def test_single_spring_force_formula_and_newtons_third_law():
    k, c, L0 = 50.0, 0.4, 1.0
    model = build_cloth(2, 1, L0, 0.3, {"structural": FamilySpec(k, c)})
    x = np.array([[0.0, 0.0, 0.0], [0.0, -1.2, 0.0]])  # stretched by 0.2
    v = np.array([[0.0, 0.0, 0.0], [0.3, -0.5, 0.0]])  # axial rate (v_j - v_i).u = 0.5
    f = spring_forces(model, x, v)
    u = np.array([0.0, -1.0, 0.0])
    np.testing.assert_allclose(f[0], (k * 0.2 + c * 0.5) * u, rtol=1e-14)
    np.testing.assert_allclose(f[1], -f[0], rtol=1e-14)


def test_spring_forces_sum_to_zero_and_vanish_at_rest():
    model = build_cloth(5, 4, 0.1, 0.3, DAMPED_FAMILIES)
    x, v = _random_stretched(model, seed=3)
    f = spring_forces(model, x, v)
    assert np.abs(f).max() > 1.0
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-10 * np.abs(f).max())
    rest = spring_forces(model, model.rest_positions, np.zeros_like(x))
    assert np.abs(rest).max() < 1e-12


def test_external_terms():
    model = build_cloth(2, 3, 0.1, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], {})
    x = model.rest_positions
    v = np.arange(18.0).reshape(6, 3)
    g = Gravity((0.0, -9.81, 1.0)).force(model, x, v, 0.0)
    np.testing.assert_allclose(g, model.mass[:, None] * np.array([0.0, -9.81, 1.0]))
    np.testing.assert_allclose(Drag(2.0).force(model, x, v, 0.0), -2.0 * v)
    w = Wind((2.0, 0.0, 0.1), gust_amplitude=0.5, gust_frequency=2.0)
    t = 0.0625  # sin(2 pi 2 t) = sin(pi/4)
    np.testing.assert_allclose(
        w.force(model, x, v, t), np.tile([2.0, 0.0, 0.1], (6, 1)) * (1 + 0.5 * math.sin(math.pi / 4))
    )
    steady = Wind((2.0, 0.0, 0.1))
    assert np.array_equal(steady.force(model, x, v, 0.3), np.tile([2.0, 0.0, 0.1], (6, 1)))
    total = total_force(
        build_cloth(2, 3, 0.1, model.mass, {}, forces=[Gravity(), Drag(2.0), steady]), x, v, 0.0
    )
    np.testing.assert_allclose(
        total, model.mass[:, None] * [0, -9.81, 0] - 2.0 * v + np.array([2.0, 0.0, 0.1])
    )


@pytest.mark.parametrize(
    "make",
    [
        lambda: Gravity((0.0, float("nan"), 0.0)),
        lambda: Gravity((0.0, 1.0)),
        lambda: Drag(-1.0),
        lambda: Drag(float("nan")),
        lambda: Wind((1.0, 0.0, float("inf"))),
        lambda: Wind((1.0, 0.0, 0.0), 0.5, -1.0),
        lambda: FamilySpec(-1.0),
        lambda: FamilySpec(1.0, -0.1),
        lambda: FamilySpec(float("nan")),
    ],
)
def test_invalid_force_parameters_raise(make):
    with pytest.raises(ValueError):
        make()
