"""The kernels' Python entry points, called by the forces, the steppers and the controlled step when
:func:`fast`: each takes the stencil kernels on a model with a regular grid (``model.stencil``),
else the spring-list kernels.
"""
from __future__ import annotations

import math

import numpy as np

from . import springlist, stencil, terms
from .scratch import _EMPTY, _NO_PINS, _c, _f
from .springlist import CONTROLLED_CURVE, CONTROLLED_LINEAR, CONTROLLED_OUTSIDE, FORWARD, GATHER, SYMPLECTIC
from .stencil import (STENCIL_CURVE, STENCIL_FORWARD, STENCIL_LINEAR, STENCIL_OUTSIDE, STENCIL_SYMPLECTIC,
                      stencil_steps)
from .bundles import N_PARAMS, NO_CURVE
from .switch import _parallel, njit

# ---------------------------------------------------------------------------
# Python entry points (called by forces / steppers / control.stepper when fast())
# ---------------------------------------------------------------------------

def spring_forces(model, x, v):
    """As forces.spring_forces (springs only)."""
    if model.stencil is not None:
        ext = terms.ExternalForces(np.zeros(3), np.zeros(3), 0.0, ())
        return stencil._stencil_gather(model, x, v, ext, _EMPTY)
    x, v = _c(x), _c(v)
    fs = springlist._spring_pass(model, x, v)
    ext = terms.ExternalForces(np.zeros(3), np.zeros(3), 0.0, ())
    zero = np.zeros(model.n_nodes)
    ptr, adj, sign = springlist.adjacency_of(model)
    out = np.empty((model.n_nodes, 3))
    prm = np.zeros(N_PARAMS)
    run = springlist._node_pass_parallel if _parallel(model) else springlist._node_pass_serial
    run(GATHER, x, v, _EMPTY, fs, ptr, adj, sign, zero, zero, _EMPTY, _NO_PINS, prm, NO_CURVE, _EMPTY, _EMPTY, out)
    return out


def total_force(model, x, v, t):
    """As forces.total_force."""
    if model.stencil is not None:
        ext = terms.external(model, t)
        return stencil._stencil_gather(model, x, v, ext, terms.generic_force(model, ext, x, v, t))
    x, v = _c(x), _c(v)
    ext = terms.external(model, t)
    extra = terms.generic_force(model, ext, x, v, t)
    fs = springlist._spring_pass(model, x, v)
    return springlist._node_pass(GATHER, model, x, v, _EMPTY, fs, ext, extra, _NO_PINS, 1.0, outputs=False)[2]


def explicit_step(model, x, v, t, dt, pinned, symplectic: bool, feff=_EMPTY):
    """(x', v', f_eff') of forward (symplectic=False) or symplectic Euler; ``v`` has the pinned
    nodes' velocity zeroed already (on a stencil model it need not: the kernel zeroes it). On a
    stencil model the kernel also checks that x, v and ``feff`` (the state's, when given: the
    explicit steps do not read it) are finite, raising check_state's error if not."""
    if model.stencil is not None:
        mode = STENCIL_SYMPLECTIC if symplectic else STENCIL_FORWARD
        ext = terms.external(model, t)
        extra = terms.generic_force(model, ext, x, v, t)
        x_out, v_out, feff, _, _, _ = stencil_steps(model, mode, x, v, feff, t, dt, pinned, 1, extra=extra, ext=ext)
        return x_out, v_out, feff
    x, v = _c(x), _c(v)
    ext = terms.external(model, t)
    extra = terms.generic_force(model, ext, x, v, t)
    fs = springlist._spring_pass(model, x, v)
    x_out, v_out, feff, _ = springlist._node_pass(SYMPLECTIC if symplectic else FORWARD, model, x, v, _EMPTY, fs, ext,
                                       extra, pinned, dt)
    return x_out, v_out, feff


def controlled_step(model, x, v, feff, t, dt, pinned, kind: int, gain=0.0, curve=None):
    """The controlled step's compiled part. kind 0 returns (None, None, f_eff', 0): the caller
    runs the controller; kind 1 (linear, ``gain``) and 2 (``curve``, a CurveController's
    compiled table) return (x', v', f_eff', refused) where refused counts the node components
    whose controller input the curve refuses (the caller then re-runs the plain path, which
    raises the controller's own error)."""
    if model.stencil is not None:
        mode = (STENCIL_OUTSIDE, STENCIL_LINEAR, STENCIL_CURVE)[kind]
        ext = terms.external(model, t)
        extra = terms.generic_force(model, ext, x, v, t)
        x_out, v_out, feff_out, _, bad, _ = stencil_steps(model, mode, x, v, feff, t, dt, pinned, 1, gain, curve,
                                                          extra=extra, outputs=kind != 0, ext=ext)
        if kind == 0:
            return None, None, feff_out, 0
        return x_out, v_out, feff_out, bad
    x, v, feff = _c(x), _c(v), _c(feff)
    ext = terms.external(model, t)
    extra = terms.generic_force(model, ext, x, v, t)
    fs = springlist._spring_pass(model, x, v)
    mode = (CONTROLLED_OUTSIDE, CONTROLLED_LINEAR, CONTROLLED_CURVE)[kind]
    x_out, v_out, feff_out, bad = springlist._node_pass(mode, model, x, v, feff, fs, ext, extra, pinned, dt, gain, curve,
                                             outputs=kind != 0)
    if kind == 0:
        return None, None, feff_out, 0
    return x_out, v_out, feff_out, bad

@njit(cache=True)
def _spring_lengths(x, si, sj, out):
    for s in range(si.shape[0]):
        i = si[s]
        j = sj[s]
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        dz = x[j, 2] - x[i, 2]
        out[s] = math.sqrt(dx * dx + dy * dy + dz * dz)


def spring_lengths(model, x):
    """As forces.spring_lengths: (S,) lengths, no (S, 3) temporaries."""
    x = _f(x) if model.stencil is not None else _c(x)
    out = np.empty(model.n_springs)
    _spring_lengths(x, model.spring_i, model.spring_j, out)
    return out

