"""Shared fixtures for the plant tests.

Every test that takes the ``stepper_name`` argument is parametrised over the
stepper registry ``fuzzycloth.plant.STEPPERS`` *at collection time*
(``pytest_generate_tests``), so a stepper registered in that dict before the
tests are collected is run through the same physics tests.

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

from fuzzycloth.plant import STEPPERS  # noqa: E402


def pytest_generate_tests(metafunc):
    if "stepper_name" in metafunc.fixturenames:
        metafunc.parametrize("stepper_name", sorted(STEPPERS))


@pytest.fixture
def stepper(stepper_name):
    return STEPPERS[stepper_name]


@pytest.fixture
def traits(stepper):
    return getattr(stepper, "traits", None)
