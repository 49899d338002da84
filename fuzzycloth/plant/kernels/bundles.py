"""The kernels' argument bundles: what a compiled call is given, grouped by what it describes.

* a step's scalars, in one float array (:func:`step_params`) read through the named indices
  ``P_*`` below (numba reads a module's integer constants as compile-time constants, so a kernel
  indexing by name is the code it was with literal indices); the stencil block writes the wind
  (``P_WIND``) and the first step's scan (``P_SCAN``) into it step by step, hence an array;
* :class:`Grid`: a regular grid's springs and masses (``model.stencil``), built once per model;
* :class:`CurveTables`: a control curve's compiled tables (:data:`NO_CURVE` when there is none);
* :class:`Work`: a stencil call's row bands and buffers, reused from call to call.

The named tuples below give each bundle's fields and order; the kernels are given them as plain
tuples (``tuple(bundle)``) and unpack them at their start, so the loops see the same arrays and
scalars as before. (Plain, because numba's dispatcher types a named tuple on its slow path:
measured, a call with one named tuple of four arrays took 5.1 us against 2.4 us with a plain tuple
and 1.7 us with four arguments, which a single step of a small grid would feel.)
The per-row kernels that _stencil_rows calls (:mod:`.stencil_rows`) keep their arrays as separate
arguments: numba's noalias flag, which applies to array arguments, lets their loops vectorise.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .curve import _NO_BUCKET, _NO_DEAD, _NO_TAB, _NO_UTAB
from .switch import njit

#: indices of a step's parameters (:func:`step_params`); P_G and P_WIND are three entries each
P_G = 0              # gravity's acceleration (x, y, z)
P_WIND = 3           # the wind's force on every node (x, y, z)
P_DRAG = 6           # the drag coefficient
P_DT = 7             # the step
P_GAIN = 8           # the linear controller's gain
P_IN_SCALE = 9       # the control curve's input scale
P_OUT_SCALE = 10     # its output scale
P_U_LO = 11          # its universe's low end
P_U_HI = 12          # and high end
P_CLIP_ERROR = 13    # 1.0: an input outside the universe is refused, 0.0: clipped
P_NO_FIRE = 14       # the curve's value where no rule fires
P_SCAN = 15          # the stencil block's scan of its input state in this step (stencil_rows.SCAN_*)
N_PARAMS = 16

#: the curve's parameters (P_IN_SCALE .. P_NO_FIRE) of a call with no curve
NO_CURVE_PARAMS = (1.0, 1.0, 0.0, 0.0, 0.0, 0.0)


class Grid(NamedTuple):
    """A regular grid as the stencil kernels step it: ``cols`` columns; ``offs`` the offsets
    padded to STENCIL_SLOTS rows (stencil._slots); per offset the stiffness ``kk``, rest length
    ``LL`` and damping ``cc``; ``damped`` whether any offset is; the masses ``mass`` and
    ``m_uniform``, the one mass of every node or NaN."""
    cols: int
    offs: np.ndarray
    kk: np.ndarray
    LL: np.ndarray
    cc: np.ndarray
    damped: bool
    mass: np.ndarray
    m_uniform: float


class CurveTables(NamedTuple):
    """A control curve's compiled tables (control.controllers: its ``tab``, ``bucket``,
    ``dead_bounds`` and ``utab``; curve.py their layouts)."""
    tab: np.ndarray
    bucket: np.ndarray
    dead: np.ndarray
    utab: np.ndarray


class Work(NamedTuple):
    """A stencil call's row bands (``bands[t]:bands[t + 1]`` per thread) and per-band buffers:
    the spring-force ``rings``, the row accumulators ``tmps``, the whole grid's flat force rows
    ``flats`` (a small grid in one band; else empty) and the per-band ``counts``."""
    bands: np.ndarray
    rings: np.ndarray
    tmps: np.ndarray
    flats: np.ndarray
    counts: np.ndarray


NO_CURVE = tuple(CurveTables(_NO_TAB, _NO_BUCKET, _NO_DEAD, _NO_UTAB))


@njit(cache=True, inline="always", _nrt=False)
def _step_scalars(prm):
    """A step's parameters by name, as the kernels read them: (g0, g1, g2, w0, w1, w2, drag, dt,
    gain, in_scale, out_scale, u_lo, u_hi, clip_error (a bool), no_fire)."""
    return (prm[P_G], prm[P_G + 1], prm[P_G + 2], prm[P_WIND], prm[P_WIND + 1], prm[P_WIND + 2], prm[P_DRAG],
            prm[P_DT], prm[P_GAIN], prm[P_IN_SCALE], prm[P_OUT_SCALE], prm[P_U_LO], prm[P_U_HI],
            prm[P_CLIP_ERROR] != 0.0, prm[P_NO_FIRE])


def curve_tables(curve) -> tuple:
    """The tables of a compiled control curve (a CurveTables as a plain tuple), or NO_CURVE for None."""
    if curve is None:
        return NO_CURVE
    return curve.tab, curve.bucket, curve.dead_bounds, curve.utab


def curve_params(curve) -> tuple:
    """P_IN_SCALE .. P_NO_FIRE of a compiled control curve, or NO_CURVE_PARAMS for None."""
    if curve is None:
        return NO_CURVE_PARAMS
    return (curve.input_scale, curve.output_scale, curve.lo, curve.hi, float(curve.clip_error), curve.no_fire)


def step_params(g, drag, dt, wind=None, gain=0.0, curve=None) -> np.ndarray:
    """A step's parameters (the P_* layout): gravity ``g`` (3,), the ``drag`` coefficient, the
    step ``dt``, the ``wind`` force (3,; None: zero, as a stencil block sets it per step), the
    linear controller's ``gain`` and the compiled ``curve``'s parameters (or those of none);
    P_SCAN 0."""
    prm = np.zeros(N_PARAMS)
    prm[P_G:P_G + 3] = g
    if wind is not None:
        prm[P_WIND:P_WIND + 3] = wind
    prm[P_DRAG] = drag
    prm[P_DT] = dt
    prm[P_GAIN] = gain
    prm[P_IN_SCALE:P_NO_FIRE + 1] = curve_params(curve)
    return prm
