"""The Python API holds the same line as the CLI: a wrong type, shape, NaN
or inf, or a path where a spec belongs, gets a TypeError or ValueError naming the argument;
a controller's deliberate refusal is told apart from its bugs."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.control import ControllerError, FunctionController, LinearController, controlled_stepper
from fuzzycloth.errors import RefusedInput
from fuzzycloth.fuzzy.compile import compile_spec
from fuzzycloth.fuzzy.evaluator import Evaluator
from fuzzycloth.fuzzy.rulefile import load_rules
from fuzzycloth.plant import STEPPERS, FamilySpec, build_cloth, initial_state
from fuzzycloth.plant.checks import check_state
from fuzzycloth.plant.model import check_dt

SMALL = Path(__file__).resolve().parent / "small_rules.yaml"


@pytest.fixture(scope="module")
def ev():
    return Evaluator(load_rules(SMALL), use_cache=False, held_out=50, tolerance=1e-3)


@pytest.mark.parametrize("value, exc, words", [
    (None, TypeError, "input 'e' must be a number"),
    ("0.5", TypeError, "input 'e' must be a number"),
    ({"e": 1}, TypeError, "input 'e' must be a number"),
    ([True, False], TypeError, "booleans"),
    ([1 + 2j], TypeError, "dtype complex"),
    (np.inf, ValueError, "input 'e' contains infinity"),
    ([0.0, -np.inf], ValueError, "input 'e' contains infinity (1 of 2 values)"),
    (np.nan, ValueError, "input 'e' contains NaN"),
])
def test_evaluator_refuses_what_is_not_a_finite_number(ev, value, exc, words):
    with pytest.raises(exc) as info:
        ev(value)
    assert words in str(info.value)


def test_evaluator_still_evaluates_numbers_like_skfuzzy(ev):
    x = np.array([-0.9, -0.2, 0.0, 0.35, 0.8])
    ref = compile_spec(ev.spec).compute({"e": x})["u"]
    assert np.max(np.abs(ev(x) - ref)) <= 1e-3 * 2  # the table's tolerance, a fraction of the range 2
    assert np.array_equal(ev(3), ev(1.0))  # clipped to the universe, as skfuzzy does


def test_evaluator_arguments(ev):
    with pytest.raises(TypeError, match="load it first with fuzzycloth.fuzzy.rulefile.load_rules"):
        Evaluator(str(SMALL))
    with pytest.raises(TypeError, match="spec must be a FuzzySystemSpec"):
        Evaluator(SMALL)
    with pytest.raises(ValueError, match="oversample must be in 1..64"):
        Evaluator(ev.spec, oversample=0)
    with pytest.raises(TypeError, match="held_out must be a whole number"):
        Evaluator(ev.spec, held_out=2.5)
    with pytest.raises(ValueError, match="tolerance must be"):
        Evaluator(ev.spec, tolerance=float("nan"))
    with pytest.raises(TypeError, match="inputs must be a mapping"):
        ev.evaluate([1.0])


def test_out_of_universe_is_a_refusal_not_a_bug(ev):
    strict = Evaluator(ev.spec, out_of_range="error", use_cache=False, held_out=50, tolerance=1e-3)
    with pytest.raises(RefusedInput, match="outside its universe"):
        strict(2.0)


def _cloth():
    return build_cloth(3, 3, 1.0, 0.3, {"structural": FamilySpec(100.0)}, pins=[0])


STEP_NAMES = sorted(STEPPERS)


@pytest.mark.parametrize("name", STEP_NAMES)
def test_steppers_refuse_a_nan_state(name):
    model = _cloth()
    s = initial_state(model)
    x = s.x.copy()
    x[4, 1] = np.nan
    with pytest.raises(ValueError, match=r"state\.x is not finite at node 4"):
        STEPPERS[name](model, dataclasses.replace(s, x=x), 0.01)
    v = s.v.copy()
    v[2, 0] = np.inf
    with pytest.raises(ValueError, match=r"state\.v is not finite at node 2"):
        STEPPERS[name](model, dataclasses.replace(s, v=v), 0.01)


@pytest.mark.parametrize("name", STEP_NAMES)
def test_steppers_refuse_wrong_types_and_shapes(name):
    model = _cloth()
    s = initial_state(model)
    with pytest.raises(TypeError, match="state must be a ClothState"):
        STEPPERS[name](model, None, 0.01)
    with pytest.raises(ValueError, match=r"state\.x must have shape \(9, 3\)"):
        STEPPERS[name](model, dataclasses.replace(s, x=s.x[:4]), 0.01)
    with pytest.raises(TypeError, match=r"state\.f_eff must be a numpy array"):
        STEPPERS[name](model, dataclasses.replace(s, f_eff=[[0, 0, 0]] * 9), 0.01)
    with pytest.raises(TypeError, match="model must be a ClothModel"):
        STEPPERS[name]("cloth.yaml", s, 0.01)


@pytest.mark.parametrize("dt, exc", [(1e308, ValueError), (1e7, ValueError), ("0.01", TypeError),
                                     (None, TypeError), (True, TypeError), (float("nan"), ValueError)])
def test_dt_is_checked(dt, exc):
    with pytest.raises(exc, match="dt"):
        check_dt(dt)
    model = _cloth()
    for name in STEP_NAMES:
        with pytest.raises(exc, match="dt"):
            STEPPERS[name](model, initial_state(model), dt)


def test_check_state_accepts_a_good_state():
    model = _cloth()
    check_state(model, initial_state(model))


def test_controller_bug_is_not_reported_as_a_refusal():
    model = _cloth()
    state = initial_state(model)

    def buggy(obs):
        raise ValueError("a bug inside the controller")
    step = controlled_stepper(FunctionController(buggy, name="buggy"))
    with pytest.raises(ValueError, match="a bug inside the controller") as info:
        step(model, state, 0.01)
    assert not isinstance(info.value, ControllerError)

    def refusing(obs):
        raise RefusedInput("observation outside what I accept")
    step = controlled_stepper(FunctionController(refusing, name="strict"))
    with pytest.raises(ControllerError, match="controller strict refused the observation: observation outside"):
        step(model, state, 0.01)


def test_fuzzy_controller_refusal_is_a_controller_error(ev):
    strict = Evaluator(ev.spec, out_of_range="error", use_cache=False, held_out=50, tolerance=1e-3)
    model = _cloth()
    step = controlled_stepper(FunctionController(strict, input_scale=1e3, output_scale=1e-3, name="fuzzy"))
    pushed = dataclasses.replace(initial_state(model), f_eff=np.full((9, 3), 5.0))
    with pytest.raises(ControllerError, match="refused the observation"):
        step(model, pushed, 0.01)
    lin = controlled_stepper(LinearController(0.01 ** 2 / 0.3))
    assert np.isfinite(lin(model, initial_state(model), 0.01).x).all()
