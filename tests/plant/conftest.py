"""Shared fixtures for the plant tests.

Every test that takes the ``stepper_name`` argument is parametrised over the
stepper registry ``fuzzycloth.plant.STEPPERS`` *at collection time*
(``pytest_generate_tests``), so a stepper registered in that dict before the
tests are collected is run through the same physics tests.

To that registry the tests add one stepper of their own, ``controlled_linear``:
the paper's effective-force step (``fuzzycloth.control.controlled_stepper``)
driven by the linear controller with gain dt^2/m.  It must behave exactly like
symplectic Euler, so it carries symplectic Euler's traits and has to pass the
same physics tests.  It lives here, not in the plant package: the plant does not
depend on fuzzycloth.control.

Each of those tests also runs twice, on the compiled kernels and on the numpy reference
(the ``kernels`` fixture, ``fuzzycloth.plant.kernels.use``).

A stepper may carry ``.traits`` (``fuzzycloth.plant.StepperTraits``); tests of
a convergence order are skipped, with a reason, for steppers that declare no
order.  Invariant tests (pins, purity, validation) run for every stepper.
"""

import os
import sys

import numpy as np
import pytest

_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)

from fuzzycloth.plant import STEPPERS, check_dt, symplectic_euler  # noqa: E402


def _controlled_linear_stepper():
    from fuzzycloth.control import LinearController, controlled_stepper

    def controlled_linear(model, state, dt):
        """controlled_stepper(LinearController(dt^2/m)), the gain taken from the model's mass now."""
        dt = check_dt(dt)
        mass = model.mass
        if not np.all(mass == mass[0]):
            # one gain for every node (the controller contract: the same rule everywhere)
            # equals dt^2/m only when every node has the same mass
            pytest.skip("controlled_linear needs one mass for all nodes (its single gain is dt^2/m)")
        return controlled_stepper(LinearController(dt * dt / float(mass[0])))(model, state, dt)

    controlled_linear.traits = symplectic_euler.traits  # it must behave identically
    return controlled_linear


#: test-only steppers, run through the same physics tests as the registry's
TEST_STEPPERS = {"controlled_linear": _controlled_linear_stepper()}
ALL_STEPPERS = {**STEPPERS, **TEST_STEPPERS}
assert not set(STEPPERS) & set(TEST_STEPPERS)


def pytest_generate_tests(metafunc):
    if "stepper_name" in metafunc.fixturenames:
        metafunc.parametrize("stepper_name", sorted(ALL_STEPPERS))


from fuzzycloth.plant import kernels as _kernels  # noqa: E402

#: every physics test runs on the compiled kernels and on the numpy reference
KERNELS = ("numba", "numpy") if _kernels.HAVE_NUMBA else ("numpy",)


@pytest.fixture(params=KERNELS)
def kernels(request):
    with _kernels.use(request.param):
        yield request.param


@pytest.fixture
def stepper(stepper_name, kernels):
    return ALL_STEPPERS[stepper_name]


@pytest.fixture
def traits(stepper):
    return getattr(stepper, "traits", None)
