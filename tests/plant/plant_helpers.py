"""Helpers shared by the plant tests (uniquely named so it cannot clash with
other test directories' modules in pytest's rootdir-conftest import mode)."""

import numpy as np
import pytest


def require_trait(traits, name):
    """Value of a declared trait, or skip the test if the stepper does not declare it."""
    value = None if traits is None else getattr(traits, name, None)
    if value is None:
        pytest.skip(f"stepper declares no {name}")
    return value


def run(stepper, model, state, dt, n_steps):
    """Take n_steps; return the final state and the (n_steps+1, N, 3) positions."""
    xs = np.empty((n_steps + 1,) + state.x.shape)
    xs[0] = state.x
    for q in range(n_steps):
        state = stepper(model, state, dt)
        xs[q + 1] = state.x
    return state, xs


def observed_order(errors):
    """log2 of successive error ratios, for step sizes halved each time."""
    e = np.asarray(errors, dtype=float)
    return np.log2(e[:-1] / e[1:])


# -- single spring: node 0 pinned at the origin, node 1 hangs at (0, -L0, 0) --
SPRING_K = 180.0  # the paper's spring constant
SPRING_M = 0.3  # the paper's mass
SPRING_L0 = 1.0
SPRING_AMP = 0.01  # initial axial stretch ("small amplitude"; the motion is exactly linear anyway)
SPRING_OMEGA = float(np.sqrt(SPRING_K / SPRING_M))


def single_spring(drag=0.0, *, k=SPRING_K, m=SPRING_M, L0=SPRING_L0):
    from fuzzycloth.plant import Drag, FamilySpec, build_cloth

    forces = [Drag(drag)] if drag else []
    return build_cloth(2, 1, L0, m, {"structural": FamilySpec(k)}, pins=[0], forces=forces)


def displaced_spring_state(model, amp=SPRING_AMP):
    """Free node pulled down the spring axis by ``amp``, at rest."""
    from fuzzycloth.plant import initial_state

    x = np.array(model.rest_positions)
    x[1, 1] -= amp
    return initial_state(model, x=x)


def axial_displacement(xs, L0=SPRING_L0):
    """Stretch of the single spring along its axis, from (T, 2, 3) positions."""
    return -(xs[:, 1, 1] + L0)


def damped_oscillator(t, amp, omega, zeta):
    """Exact u(t) of u'' + 2 zeta omega u' + omega^2 u = 0, u(0) = amp, u'(0) = 0, zeta < 1."""
    wd = omega * np.sqrt(1.0 - zeta**2)
    return amp * np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta * omega / wd * np.sin(wd * t))


def zero_crossing_frequency(t, u):
    """Angular frequency from the spacing of zero crossings (linear interpolation,
    whose error is O(dt^3) at a zero of a sinusoid), least-squares over all crossings."""
    s = np.sign(u)
    i = np.flatnonzero(s[:-1] * s[1:] < 0)
    tc = t[i] - u[i] * (t[i + 1] - t[i]) / (u[i + 1] - u[i])
    half_period = np.polyfit(np.arange(tc.size), tc, 1)[0]
    return np.pi / half_period, tc.size
