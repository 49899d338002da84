"""Physics tests written once and run against every stepper in STEPPERS.

Truths these tests encode (derived, then checked numerically):

* Linear spring, frequency.  The discrete oscillation frequencies are
  forward and implicit Euler: atan(w dt)/dt = w (1 - (w dt)^2/3 + ...),
  symplectic Euler: 2 asin(w dt/2)/dt = w (1 + (w dt)^2/24 + ...).
  So the *frequency* error is order 2 for all three Euler variants (not 1).
* Linear spring, position at a fixed time.  Order 1 for all three: forward
  Euler's amplitude grows, implicit Euler's decays, by (1 + w^2 dt^2)^(+-n/2);
  symplectic Euler keeps the amplitude but starts with an O(dt) phase offset.
* Free fall.  x_n - (x0 + g t^2/2) = C g dt t exactly, C = -1/2 (forward),
  +1/2 (symplectic and implicit Euler).

Order tests read ``stepper.traits`` and are skipped for a stepper that
declares no order; the invariant tests run for every registered stepper.
"""

import math

import numpy as np
import pytest

import fuzzycloth.plant as P
from fuzzycloth.plant import (
    Drag,
    FamilySpec,
    Gravity,
    Pin,
    Wind,
    build_cloth,
    initial_state,
)
from fuzzycloth.plant import diagnostics as D
from plant_helpers import (
    SPRING_AMP,
    SPRING_M,
    SPRING_OMEGA,
    axial_displacement,
    damped_oscillator,
    displaced_spring_state,
    observed_order,
    require_trait,
    run,
    single_spring,
    zero_crossing_frequency,
)

ALL_FAMILIES = {
    "structural": FamilySpec(180.0, 0.2),
    "shear": FamilySpec(180.0),
    "bend": FamilySpec(60.0),
}

# Exact discrete frequency of the undamped linear spring, for the steppers whose
# difference equation we know (see module docstring).
DISCRETE_OMEGA = {
    "forward_euler": lambda w, h: math.atan(w * h) / h,
    "implicit_euler": lambda w, h: math.atan(w * h) / h,
    "symplectic_euler": lambda w, h: 2.0 * math.asin(w * h / 2.0) / h,
    # the controller-driven step with gain dt^2/m (tests/plant/conftest.py) is symplectic Euler
    "controlled_linear": lambda w, h: 2.0 * math.asin(w * h / 2.0) / h,
}


# ---------------------------------------------------------------------------
# 1. single spring: frequency and convergence order
# ---------------------------------------------------------------------------


def _spring_run(stepper, dt, t_end, drag=0.0):
    model = single_spring(drag)
    n = int(round(t_end / dt))
    _, xs = run(stepper, model, displaced_spring_state(model), dt, n)
    return np.arange(n + 1) * dt, axial_displacement(xs), xs


def test_single_spring_frequency_and_its_order(stepper_name, stepper, traits):
    p = require_trait(traits, "frequency_order")
    dts = [0.002, 0.001, 0.0005]  # w dt = 0.049 ... 0.012
    errs = []
    for dt in dts:
        t, u, xs = _spring_run(stepper, dt, 3.0)  # ~12 periods
        # the motion stays on the spring axis
        assert np.all(xs[:, 1, 0] == 0.0) and np.all(xs[:, 1, 2] == 0.0)
        w_meas, n_cross = zero_crossing_frequency(t, u)
        assert n_cross >= 20
        errs.append(abs(w_meas - SPRING_OMEGA) / SPRING_OMEGA)
        if stepper_name in DISCRETE_OMEGA:
            w_theory = DISCRETE_OMEGA[stepper_name](SPRING_OMEGA, dt)
            assert w_meas == pytest.approx(w_theory, rel=1e-6)
    # measured frequency matches sqrt(k/m)
    assert errs[-1] < 1e-3
    orders = observed_order(errs)
    assert np.all(np.abs(orders - p) < 0.3), (errs, orders)


def test_single_spring_position_error_order(stepper, traits):
    p = require_trait(traits, "global_order")
    dts = [0.001, 0.0005, 0.00025]
    errs = []
    for dt in dts:
        t, u, _ = _spring_run(stepper, dt, 0.5)  # ~2 periods
        exact = SPRING_AMP * np.cos(SPRING_OMEGA * t)
        errs.append(np.max(np.abs(u - exact)) / SPRING_AMP)
    orders = observed_order(errs)
    assert np.all((orders > p - 0.3) & (orders < p + 0.5)), (errs, orders)
    assert errs[-1] < 0.05


# ---------------------------------------------------------------------------
# 6a. linear damped single spring against its exact solution
# ---------------------------------------------------------------------------


def test_damped_spring_converges_to_exact_solution(stepper, traits):
    p = require_trait(traits, "global_order")
    zeta = 0.1
    drag = 2.0 * zeta * SPRING_M * SPRING_OMEGA
    errs = []
    for dt in [0.001, 0.0005, 0.00025]:
        t, u, _ = _spring_run(stepper, dt, 0.5, drag=drag)
        exact = damped_oscillator(t, SPRING_AMP, SPRING_OMEGA, zeta)
        errs.append(np.max(np.abs(u - exact)) / SPRING_AMP)
    orders = observed_order(errs)
    assert np.all((orders > p - 0.3) & (orders < p + 0.5)), (errs, orders)
    assert errs[-1] < 0.05


# ---------------------------------------------------------------------------
# 2. hanging chain settles to the analytic static stretch
# ---------------------------------------------------------------------------

# dt per stepper: forward Euler needs dt < c/(m w_max^2) = 0.0042 here and its
# fastest mode then decays at only ~3.8/s at dt = 0.001, hence the 8 s run.
CHAIN_DT = {"forward_euler": 0.001, "symplectic_euler": 0.005, "implicit_euler": 0.01}


def test_hanging_chain_static_stretch(stepper_name, stepper):
    n, k, m, L0, g, c = 8, 180.0, 0.3, 0.1, 9.81, 3.0  # c ~ critical for the slowest mode
    model = build_cloth(
        n, 1, L0, m, {"structural": FamilySpec(k)},
        pins=[0], forces=[Gravity((0.0, -g, 0.0)), Drag(c)],
    )
    dt = CHAIN_DT.get(stepper_name, 0.005)
    state, _ = run(stepper, model, initial_state(model), dt, int(round(8.0 / dt)))
    assert D.is_finite(state)
    below = n - 1 - np.arange(n - 1)  # nodes below spring s (s = 0 at the top)
    expected = L0 + below * m * g / k
    lengths = np.linalg.norm(state.x[1:] - state.x[:-1], axis=1)
    np.testing.assert_allclose(lengths, expected, rtol=0, atol=1e-9)
    # the chain hangs straight down from the pin
    np.testing.assert_array_equal(state.x[0], model.rest_positions[0])
    assert np.max(np.abs(state.x[:, [0, 2]])) < 1e-12


# ---------------------------------------------------------------------------
# 3. pinned nodes never move; released pins start moving after release
# ---------------------------------------------------------------------------

DT_BINARY = 2.0**-10  # exactly representable, so t = q*dt exactly


def _flag(pins, rows=6, cols=5):
    return build_cloth(
        rows, cols, 0.1, 0.3, ALL_FAMILIES, pins=pins,
        forces=[Gravity(), Wind((2.0, 0.0, 0.1)), Drag(3.0)],
    )


def test_pinned_nodes_never_move(stepper):
    rows, cols = 6, 5
    corners = [0, cols - 1]
    model = _flag(corners, rows, cols)
    state = initial_state(model)
    x0 = state.x.copy()
    for _ in range(100):
        state = stepper(model, state, DT_BINARY)
        assert np.array_equal(state.x[corners], x0[corners])  # bit-identical
        assert np.all(state.v[corners] == 0.0) and np.all(state.f_eff[corners] == 0.0)
    assert state.step == 100 and state.t == 100 * DT_BINARY
    free = np.ones(model.n_nodes, bool)
    free[corners] = False
    assert np.min(np.linalg.norm(state.x[free] - x0[free], axis=1)) > 1e-4


def test_released_pin_moves_only_after_release(stepper):
    rows, cols = 6, 5
    t_r = 32 * DT_BINARY
    released = cols - 1
    model = _flag([Pin(0), Pin(released, t_r)], rows, cols)
    state = initial_state(model)
    x_pin = state.x[released].copy()
    history = []
    for _ in range(40):
        state = stepper(model, state, DT_BINARY)
        history.append(state)
    for s in history:
        if s.t <= t_r:
            assert np.array_equal(s.x[released], x_pin)
            assert np.all(s.v[released] == 0.0)
        assert np.array_equal(s.x[0], model.rest_positions[0])  # the other pin holds
    after = {s.step: s for s in history}
    q_r = 32
    # first step taken from t_r gives the node a velocity; forward Euler moves it
    # one step later (its position update uses the old, zero, velocity)
    assert np.linalg.norm(after[q_r + 1].v[released]) > 0
    moved = [np.linalg.norm(after[q].x[released] - x_pin) for q in range(q_r + 2, q_r + 9)]
    assert moved[0] > 0 and all(b > a for a, b in zip(moved, moved[1:]))


# ---------------------------------------------------------------------------
# 4. free fall
# ---------------------------------------------------------------------------


def _free_fall(stepper, dt, t_end, g):
    model = build_cloth(2, 2, 0.1, 0.3, {}, forces=[Gravity(g)])  # no springs
    n = int(round(t_end / dt))
    _, xs = run(stepper, model, initial_state(model), dt, n)
    t = np.arange(n + 1) * dt
    exact = model.rest_positions[None] + 0.5 * np.asarray(g) * t[:, None, None] ** 2
    return t, xs - exact


def test_free_fall(stepper, traits):
    C = require_trait(traits, "free_fall_coeff")
    g = np.array([0.3, -9.81, 0.0])
    t_end = 1.0
    errors = {}
    for dt in (0.01, 0.005):
        t, err = _free_fall(stepper, dt, t_end, g)
        # |error| <= |C| |g| dt t (with fp slack), and it is exactly that term
        bound = abs(C) * np.linalg.norm(g) * dt * t
        assert np.all(np.linalg.norm(err, axis=2) <= bound[:, None] * (1 + 1e-9) + 1e-13)
        np.testing.assert_allclose(err, C * g * dt * t[:, None, None] * np.ones_like(err), rtol=1e-8, atol=1e-13)
        errors[dt] = np.abs(err[-1, 0, 1])
    assert errors[0.01] / errors[0.005] == pytest.approx(2.0, rel=1e-6)


# ---------------------------------------------------------------------------
# contract: purity, time bookkeeping, f_eff, dt validation
# ---------------------------------------------------------------------------


def test_stepper_is_pure_and_keeps_time(stepper):
    model = _flag([0, 4])
    s0 = initial_state(model)
    s0 = stepper(model, s0, DT_BINARY)  # non-trivial velocities
    copies = (s0.x.copy(), s0.v.copy(), s0.f_eff.copy())
    a = stepper(model, s0, DT_BINARY)
    b = stepper(model, s0, DT_BINARY)
    for before, now in zip(copies, (s0.x, s0.v, s0.f_eff)):
        assert np.array_equal(before, now)  # input untouched
    for u, w in zip((a.x, a.v, a.f_eff), (b.x, b.v, b.f_eff)):
        assert np.array_equal(u, w)  # no hidden state
    assert a.t == s0.t + DT_BINARY and a.step == s0.step + 1


def test_f_eff_is_mass_velocity_over_dt(stepper):
    model = _flag([0, 4])
    state = initial_state(model)
    dt = 0.002
    for _ in range(5):
        state = stepper(model, state, dt)
    np.testing.assert_allclose(state.f_eff, model.mass[:, None] * state.v / dt, rtol=1e-14, atol=0)


@pytest.mark.parametrize("name", ["forward_euler", "symplectic_euler"])
def test_f_eff_is_running_force_sum_eq9_eq10(name):
    stepper = P.STEPPERS[name]
    model = _flag([0, 4])
    dt = 0.002
    state = stepper(model, initial_state(model), dt)
    nxt = stepper(model, state, dt)
    free = ~model.pinned_mask(0.0)
    force = P.total_force(model, state.x, state.v, state.t)
    # Eq. 9: F_eff(t) = F_eff(t - dt) + F(t)
    np.testing.assert_allclose((nxt.f_eff - state.f_eff)[free], force[free], rtol=1e-9, atol=1e-9)
    if name == "symplectic_euler":  # Eq. 10: dx = F_eff dt^2 / m
        dx = nxt.x - state.x
        np.testing.assert_allclose(dx, nxt.f_eff * dt**2 / model.mass[:, None], rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("dt", [0.0, -0.01, float("nan"), float("inf")])
def test_invalid_dt_raises(stepper, dt):
    model = single_spring()
    with pytest.raises(ValueError, match="dt"):
        stepper(model, initial_state(model), dt)


# ---------------------------------------------------------------------------
# 5. not declared -> not computed
# ---------------------------------------------------------------------------


def _boom(*args, **kwargs):
    raise AssertionError("this must not be computed")


def test_undeclared_wind_is_never_evaluated(stepper, monkeypatch):
    # Wind.force (numpy path) and the compiled kernels both read Wind.force_vector
    monkeypatch.setattr(Wind, "force_vector", _boom)
    model = build_cloth(3, 3, 0.1, 0.3, ALL_FAMILIES, pins=[0], forces=[Gravity(), Drag(1.0)])
    state = initial_state(model)
    for _ in range(3):
        state = stepper(model, state, 0.001)
    assert D.is_finite(state)
    # the patch is live: a declared wind does get evaluated
    windy = build_cloth(3, 3, 0.1, 0.3, ALL_FAMILIES, pins=[0], forces=[Wind((1.0, 0.0, 0.0))])
    with pytest.raises(AssertionError, match="must not be computed"):
        stepper(windy, initial_state(windy), 0.001)


def test_no_springs_means_no_spring_code(stepper, monkeypatch):
    from fuzzycloth.plant import forces

    monkeypatch.setattr(forces, "spring_forces", _boom)
    monkeypatch.setattr(forces, "spring_jacobian", _boom)
    from fuzzycloth.plant import kernels
    monkeypatch.setattr(kernels.springlist, "_spring_pass", _boom)
    monkeypatch.setattr(kernels, "implicit_system", _boom)
    model = build_cloth(2, 2, 0.1, 0.3, {}, forces=[Gravity(), Drag(0.5)])
    assert model.n_springs == 0
    state = stepper(model, initial_state(model), 0.01)
    assert state.v[0, 1] < 0  # it did fall


def counting_kernel(real, calls):
    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)
    return counting


def test_jacobian_assembled_only_by_steppers_that_declare_it(stepper, traits, monkeypatch):
    uses = require_trait(traits, "uses_jacobian")
    from fuzzycloth.plant import forces

    calls = []
    real = forces.spring_jacobian

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(forces, "spring_jacobian", counting if uses else _boom)
    # the compiled implicit step assembles its matrix in plant.kernels instead
    from fuzzycloth.plant import kernels
    monkeypatch.setattr(kernels, "implicit_system", counting_kernel(kernels.implicit_system, calls) if uses else _boom)
    model = _flag([0, 4])
    state = initial_state(model)
    for _ in range(4):
        state = stepper(model, state, 0.001)
    assert D.is_finite(state)
    assert len(calls) == (4 if uses else 0)


def test_explicit_steppers_do_not_declare_jacobian_use():
    assert P.STEPPERS["forward_euler"].traits.uses_jacobian is False
    assert P.STEPPERS["symplectic_euler"].traits.uses_jacobian is False
    assert P.STEPPERS["implicit_euler"].traits.uses_jacobian is True


# ---------------------------------------------------------------------------
# 6b. stiff cloth at dt = 0.03: implicit Euler bounded, forward Euler not
# ---------------------------------------------------------------------------


def _stiff_flag():
    rows, cols = 18, 16  # the paper's grid, spring constant x10
    k = 180.0 * 10
    fam = {"structural": FamilySpec(k), "shear": FamilySpec(k), "bend": FamilySpec(k)}
    wind = (2.0, 0.0, 0.1)
    model = build_cloth(
        rows, cols, 0.1, 0.3, fam, pins=[0, cols - 1],
        forces=[Gravity(), Drag(3.0), Wind(wind)],
    )
    return model, np.asarray(wind)


def _total_energy(model, state, wind):
    # wind is a constant force, so it has the potential -F_w . x per node:
    # E_mech - W_wind is non-increasing for the dissipative (drag) ODE.
    return D.mechanical_energy(model, state) - float(np.sum(state.x @ wind))


def test_implicit_euler_bounded_on_stiff_cloth_at_dt_003():
    model, wind = _stiff_flag()
    est = D.stable_step_estimate(model)
    assert est["forward_euler_dt_max_with_drag"] < 0.03  # forward Euler is predicted unstable
    state = initial_state(model)
    e0 = _total_energy(model, state, wind)
    box_lo = model.rest_positions.min(axis=0) - 3.0
    box_hi = model.rest_positions.max(axis=0) + 3.0
    for _ in range(100):
        state = P.implicit_euler(model, state, 0.03)
        assert D.is_finite(state)
        assert _total_energy(model, state, wind) <= e0 + 1e-9 * abs(e0)
        assert np.all(state.x >= box_lo) and np.all(state.x <= box_hi)
        # Stated bound: this cloth's static equilibrium has max strain 0.99 (the
        # corner structural springs carry half the weight each; found by a 45 s
        # implicit run, residual 1e-4 m g).  1.5 leaves room for the transient.
        assert D.max_strain(model, state.x) < 1.5


def test_forward_euler_blows_up_on_stiff_cloth_at_dt_003():
    model, wind = _stiff_flag()
    state = initial_state(model)
    e0 = _total_energy(model, state, wind)
    blew_up = False
    with np.errstate(all="ignore"):
        for _ in range(100):
            state = P.forward_euler(model, state, 0.03)
            if not D.is_finite(state) or _total_energy(model, state, wind) > e0 + 1e3 * abs(e0):
                blew_up = True
                break
    assert blew_up
