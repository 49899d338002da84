"""Scratch buffers and per-model constants of the kernels, and the placeholder arrays.

Buffers are reused between steps, per model and per thread (fresh large arrays cost page faults on
every step) and are never part of a result; small constants of a model's calls (bands, pin masks,
stencil slots) are built once per model and thread (:func:`_per_model`). Both live in a weak
dictionary keyed by the model, so they go with it.
"""
from __future__ import annotations

import threading
import weakref

import numpy as np

# ---------------------------------------------------------------------------
# scratch buffers: reused between steps, per model and per thread (fresh large arrays cost
# page faults on every step); never part of a result
# ---------------------------------------------------------------------------

_local = threading.local()


def _model_store(model) -> dict:
    """This thread's dict of buffers and constants for ``model`` (dropped with the model)."""
    bufs = getattr(_local, "bufs", None)
    if bufs is None:
        bufs = _local.bufs = weakref.WeakKeyDictionary()
    per = bufs.get(model)
    if per is None:
        per = bufs[model] = {}
    return per


_constants = weakref.WeakKeyDictionary()


def _model_constant(model, key, build):
    """A constant the kernels derive from ``model`` (its force terms reduced, its adjacency), built
    once per model for every thread, and dropped with the model."""
    per = _constants.get(model)
    if per is None:
        per = _constants[model] = {}
    a = per.get(key)
    if a is None:
        a = per[key] = build()
    return a


def _scratch(model, key: str, shape) -> np.ndarray:
    per = _model_store(model)
    a = per.get(key)
    if a is None or a.shape != tuple(shape):
        a = per[key] = np.empty(shape)
    return a

def _per_model(model, key, build):
    """A small constant of the model's stencil calls (bands, a writable pin mask), built once
    per model and thread (as _scratch): the per-call path of a single step then allocates
    only the new state."""
    per = _model_store(model)
    a = per.get(key)
    if a is None:
        a = per[key] = build()
    return a

_EMPTY = np.zeros((0, 3))

def _c(a):
    return np.ascontiguousarray(a, dtype=float)


_NO_PINS = np.zeros(0, dtype=bool)

#: placeholder for an array a kernel call does not touch: (2, 3) so that it is column-major only
#: (a (0, 3) array is also row-major, which numba would type, and compile, apart)
_EMPTY_F = np.zeros((2, 3), order="F")


def _f(a):
    """a as a column-major float array (the stencil kernels' layout: each component contiguous)."""
    if a.shape[0] == 0:
        return _EMPTY_F
    return np.asfortranarray(a, dtype=float)


def _scratch_f(model, key, n):
    a = _scratch(model, key, (3, n))
    return a.T            # (n, 3), column-major

