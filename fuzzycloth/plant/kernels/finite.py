"""The state check's NaN / inf scan (:func:`all_finite`, read by plant.checks.check_state), and
the compiled counts the stencil kernels use for the same scan inside a step.
"""
from __future__ import annotations

import math

import numpy as np

from .switch import fast, njit

# ---------------------------------------------------------------------------
# the state check's finiteness scan (plant.model.check_state)
# ---------------------------------------------------------------------------

#: arrays of fewer entries are scanned by numpy (a compiled call costs more than it saves)
FINITE_SCAN_MIN = 4096


@njit(cache=True, inline="always", boundscheck=False, _nrt=False)
def _nonfinite_1d(r):
    """How many entries of a 1-D float array are NaN or infinite (the loop vectorises)."""
    bad = 0
    for j in range(r.shape[0]):
        bad += 0 if r[j] - r[j] == 0.0 else 1
    return bad


@njit(cache=True, boundscheck=False, _nrt=False)
def _count_nonfinite(a):
    """How many entries of a 2-D float array are NaN or infinite, in one pass in memory order
    (a column-major array by columns, any other by rows)."""
    bad = 0
    if a.strides[0] <= a.strides[1]:
        for j in range(a.shape[1]):
            bad += _nonfinite_1d(a[:, j])
    else:
        for i in range(a.shape[0]):
            bad += _nonfinite_1d(a[i])
    return bad


def all_finite(a: np.ndarray) -> bool:
    """Whether every entry of a 2-D float array is finite: numpy's two reductions (min and max
    propagate NaN and cannot overflow), or on the compiled kernels, for arrays of at least
    FINITE_SCAN_MIN entries, one compiled pass (half the memory traffic: at 512x512 the state
    check was a third of a symplectic step). Equal answers (tests/plant/test_kernels.py)."""
    if a.size >= FINITE_SCAN_MIN and a.ndim == 2 and a.dtype == np.float64 and fast():
        return _count_nonfinite(a) == 0
    return math.isfinite(np.minimum.reduce(a, axis=None)) and math.isfinite(np.maximum.reduce(a, axis=None))

