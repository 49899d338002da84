"""The general spring-list kernels: any topology, one iteration per spring, then per node.

1. *spring pass*, one iteration per spring: the spring's force on its ``i`` end,
   ``f_s = (k (l - L0) + c (w . u)) u``, written to a (S, 3) scratch array;
2. *node pass*, one iteration per node: the node gathers ``+f_s`` / ``-f_s`` of its springs
   through a node-centred CSR adjacency (:func:`adjacency`, built once per model), adds gravity,
   drag, wind and any other declared force, and integrates (forward / symplectic Euler, or the
   controlled step: effective force, controller, pins) in the same loop.

Each pass writes only its own row, so the parallel kernels (``prange``) give results equal bit for
bit to the serial ones (the sum over a node's springs is always taken in the same CSR order).
"""
from __future__ import annotations

import math

import numpy as np

from .bundles import _step_scalars, curve_tables, step_params
from .curve import _curve_value, _lookup_constants
from .scratch import _EMPTY, _model_constant, _scratch
from .switch import HAVE_NUMBA, _parallel, njit, prange

_TINY_LENGTH = 1e-300          # as forces._TINY_LENGTH

# ---------------------------------------------------------------------------
# numba kernels, each made twice by a factory: serial (range) and parallel (prange).
# The loop bodies are written out in full (no per-item helper functions: a call that
# passes arrays costs reference counting per argument per item).
# ---------------------------------------------------------------------------

# node pass modes
GATHER, FORWARD, SYMPLECTIC, CONTROLLED_OUTSIDE, CONTROLLED_LINEAR, CONTROLLED_CURVE = range(6)


def adjacency(spring_i: np.ndarray, spring_j: np.ndarray, n_nodes: int):
    """Node-centred CSR over the springs: node n's springs are ``adj[ptr[n]:ptr[n+1]]``
    (those where n is the i end, then those where it is the j end, each in spring order),
    ``sign`` +1 where n is the spring's i end, -1 at its j end."""
    s = spring_i.shape[0]
    ends = np.concatenate([spring_i, spring_j]).astype(np.int64)
    springs = np.concatenate([np.arange(s), np.arange(s)]).astype(np.int64)
    sign = np.concatenate([np.ones(s), -np.ones(s)])
    order = np.argsort(ends, kind="stable")
    ptr = np.zeros(n_nodes + 1, dtype=np.int64)
    np.cumsum(np.bincount(ends, minlength=n_nodes), out=ptr[1:])
    return ptr, springs[order], sign[order]

def adjacency_of(model):
    """The model's :func:`adjacency` (read-only arrays), built once per model."""
    def build():
        out = adjacency(model.spring_i, model.spring_j, model.n_nodes)
        for a in out:
            a.setflags(write=False)
        return out
    return _model_constant(model, "adjacency", build)


def _make_kernels(parallel: bool):
    loop = prange if parallel else range
    tag = 1 if parallel else 0   # referenced in the bodies: keeps the two versions apart in numba's cache

    @njit(cache=True, parallel=parallel)
    def spring_pass(x, v, si, sj, L0, k, c, damped, fs):
        assert tag >= 0
        for s in loop(si.shape[0]):
            i = si[s]
            j = sj[s]
            dx = x[j, 0] - x[i, 0]
            dy = x[j, 1] - x[i, 1]
            dz = x[j, 2] - x[i, 2]
            length = math.sqrt(dx * dx + dy * dy + dz * dz)
            inv = 1.0 / length if length > _TINY_LENGTH else 0.0
            ux = dx * inv
            uy = dy * inv
            uz = dz * inv
            mag = k[s] * (length - L0[s])
            if damped:
                mag += c[s] * ((v[j, 0] - v[i, 0]) * ux + (v[j, 1] - v[i, 1]) * uy
                               + (v[j, 2] - v[i, 2]) * uz)
            fs[s, 0] = mag * ux
            fs[s, 1] = mag * uy
            fs[s, 2] = mag * uz

    @njit(cache=True, parallel=parallel, _nrt=parallel)   # NRT off: no refcounts per lookup (prange needs it)
    def node_pass(mode, x, v, feff, fs, ptr, adj, sign, mass, inv_mass, extra, pinned, prm, curve, x_out, v_out,
                  feff_out):
        """Gather each node's spring forces, add the external ones, then by ``mode``:
        GATHER: feff_out = force; FORWARD / SYMPLECTIC: Euler step (x_out, v_out, feff_out =
        m v'/dt); CONTROLLED_*: feff_out = f_eff + force (0 on pins) and, for LINEAR / CURVE,
        dx = gain f_eff' / out_scale curve(clip(in_scale f_eff')), x_out = x + dx, v_out = dx/dt.
        ``prm``: the step's parameters (bundles.step_params), ``curve`` the curve's tables
        (bundles.CurveTables). Returns how many controller inputs the curve refused (NaN, or
        outside the universe with clip_error)."""
        assert tag >= 0
        tab, bucket, dead, utab = curve
        (g0, g1, g2, w0, w1, w2, drag, dt, gain, in_scale, out_scale, u_lo, u_hi, clip_error,
         no_fire) = _step_scalars(prm)
        last, nb, x_first, inv_h = _lookup_constants(tab, bucket)
        bad = 0
        has_extra = extra.shape[0] > 0
        for n in loop(mass.shape[0]):
            if mode != GATHER and pinned[n]:
                for a in range(3):
                    feff_out[n, a] = 0.0
                    if mode != CONTROLLED_OUTSIDE:
                        x_out[n, a] = x[n, a]
                        v_out[n, a] = 0.0
                continue
            fx = 0.0
            fy = 0.0
            fz = 0.0
            for q in range(ptr[n], ptr[n + 1]):
                sp = adj[q]
                sg = sign[q]
                fx += sg * fs[sp, 0]
                fy += sg * fs[sp, 1]
                fz += sg * fs[sp, 2]
            m = mass[n]
            fx += m * g0 - drag * v[n, 0] + w0
            fy += m * g1 - drag * v[n, 1] + w1
            fz += m * g2 - drag * v[n, 2] + w2
            if has_extra:
                fx += extra[n, 0]
                fy += extra[n, 1]
                fz += extra[n, 2]
            if mode == GATHER:
                feff_out[n, 0] = fx
                feff_out[n, 1] = fy
                feff_out[n, 2] = fz
                continue
            for a in range(3):
                f = fx if a == 0 else (fy if a == 1 else fz)
                if mode == FORWARD or mode == SYMPLECTIC:
                    vn = v[n, a] + (f * inv_mass[n]) * dt
                    if mode == SYMPLECTIC:
                        x_out[n, a] = x[n, a] + vn * dt
                    else:
                        x_out[n, a] = x[n, a] + v[n, a] * dt
                    v_out[n, a] = vn
                    feff_out[n, a] = m * vn / dt
                    continue
                fe = feff[n, a] + f
                feff_out[n, a] = fe
                if mode == CONTROLLED_OUTSIDE:
                    continue
                if mode == CONTROLLED_LINEAR:
                    d = gain * fe
                else:
                    z = in_scale * fe
                    if z != z:
                        bad += 1
                        z = 0.0
                    if z < u_lo:
                        if clip_error:
                            bad += 1
                        z = u_lo
                    elif z > u_hi:
                        if clip_error:
                            bad += 1
                        z = u_hi
                    y = _curve_value(z, tab, bucket, dead, utab, no_fire, x_first, inv_h, nb, last)
                    d = out_scale * y
                x_out[n, a] = x[n, a] + d
                v_out[n, a] = d / dt
        return bad

    return spring_pass, node_pass


if HAVE_NUMBA:
    _spring_pass_serial, _node_pass_serial = _make_kernels(False)
    _spring_pass_parallel, _node_pass_parallel = _make_kernels(True)




def _spring_pass(model, x, v):
    fs = _scratch(model, "fs", (model.n_springs, 3))
    if model.n_springs:
        run = _spring_pass_parallel if _parallel(model) else _spring_pass_serial
        run(x, v, model.spring_i, model.spring_j, model.rest_length, model.stiffness,
            model.spring_damping, model.has_spring_damping, fs)
    return fs

def _node_pass(mode, model, x, v, feff, fs, ext, extra, pinned, dt, gain=0.0, curve=None, outputs=True):
    ptr, adj, sign = adjacency_of(model)
    n = model.n_nodes
    feff_out = np.empty((n, 3))
    x_out = np.empty((n, 3)) if outputs else _EMPTY
    v_out = np.empty((n, 3)) if outputs else _EMPTY
    prm = step_params(ext.g, ext.drag, dt, ext.wind, gain, curve)
    run = _node_pass_parallel if _parallel(model) else _node_pass_serial
    bad = run(mode, x, v, feff, fs, ptr, adj, sign, model.mass, model.inv_mass, extra, pinned, prm,
              curve_tables(curve), x_out, v_out, feff_out)
    return x_out, v_out, feff_out, int(bad)

