"""The reference integrator against closed-form solutions."""

import numpy as np
import pytest

from fuzzycloth.plant import Gravity, Pin, ReferenceResult, build_cloth, initial_state, reference_solution
from plant_helpers import (
    SPRING_AMP,
    SPRING_M,
    SPRING_OMEGA,
    axial_displacement,
    damped_oscillator,
    displaced_spring_state,
    single_spring,
)


@pytest.mark.parametrize("zeta", [0.0, 0.1])
@pytest.mark.parametrize("method", ["DOP853", "Radau"])
def test_reference_matches_analytic_single_spring(zeta, method):
    model = single_spring(2.0 * zeta * SPRING_M * SPRING_OMEGA)
    t = np.linspace(0.0, 2.0, 201)
    ref = reference_solution(model, displaced_spring_state(model), t, method=method)
    assert isinstance(ref, ReferenceResult) and ref.positions.shape == (201, 2, 3)
    assert ref.method == method and ref.rtol == 1e-10 and method in ref.describe()
    exact = damped_oscillator(t, SPRING_AMP, SPRING_OMEGA, zeta)
    assert np.max(np.abs(axial_displacement(ref.positions) - exact)) < 1e-8
    assert np.all(ref.positions[:, 0] == 0.0)  # the pinned node is held exactly


def test_reference_respects_pin_release_time():
    g = np.array([0.0, -9.81, 0.0])
    t_r = 0.3
    model = build_cloth(1, 2, 0.1, 0.3, {}, pins=[Pin(0, t_r), Pin(1)], forces=[Gravity(tuple(g))])
    t = np.linspace(0.0, 1.0, 101)  # includes t_r exactly as a sample point
    ref = reference_solution(model, initial_state(model), t)
    assert len(ref.segments) == 2
    x0 = model.rest_positions[0]
    exact = x0 + 0.5 * g * np.clip(t - t_r, 0.0, None)[:, None] ** 2
    np.testing.assert_allclose(ref.positions[:, 0], exact, rtol=0, atol=1e-9)
    assert np.all(ref.positions[:, 1] == model.rest_positions[1])


def test_reference_input_validation():
    model = single_spring()
    s = initial_state(model)
    with pytest.raises(ValueError):
        reference_solution(model, s, [0.2, 0.1])
    with pytest.raises(ValueError):
        reference_solution(model, s, [-1.0, 0.1])
    with pytest.raises(ValueError):
        reference_solution(model, s, [])
