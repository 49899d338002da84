"""The stencil kernels' sweeps and blocks, and their Python set-up.

A sweep is one step of the whole grid, its row bands taken in turn (serial) or by the threads
(parallel), each band by :func:`.stencil_rows._stencil_rows`; a block (:func:`_stencil_block`) is
n steps in one compiled call. :func:`stencil_steps` is the entry point.
"""
from __future__ import annotations

import numpy as np

from . import terms
from .bundles import NO_CURVE, P_SCAN, P_WIND, Grid, Work, curve_tables, step_params
from .finite import _count_nonfinite
from .scratch import _EMPTY, _EMPTY_F, _NO_PINS, _f, _per_model, _scratch, _scratch_f
from .stencil_rows import (SCAN_ALL, SCAN_FEFF, SCAN_NONE, STENCIL_CURVE, STENCIL_FORWARD, STENCIL_GATHER,
                           STENCIL_LINEAR, STENCIL_OUTSIDE, STENCIL_PAD, STENCIL_SLOTS, STENCIL_SYMPLECTIC,
                           STENCIL_WHOLE_NODES, _stencil_rows, stencil_chunk_rows, stencil_flat_pad)
from .switch import _nb, _parallel, njit, prange

def _make_sweep(parallel: bool):
    """One step of every row band (serial: in turn; parallel: a band per thread), made twice by
    this factory as the spring-list kernels are. (numba's cache loads a factory's functions in a
    new process too: its index key holds the closure's variables, which ``tag`` keeps apart.)"""
    loop = prange if parallel else range
    tag = 1 if parallel else 0   # referenced in the body: keeps the two versions apart in numba's cache

    @njit(cache=True, parallel=parallel, _nrt=parallel)   # NRT off in the serial one (prange needs it)
    def sweep(mode, src, dst, write_v, write_f, grid, pinned, extra, prm, curve, work):
        assert tag >= 0
        bands, rings, tmps, flats, counts = work
        nbands = bands.shape[0] - 1
        for t in loop(nbands):
            b_, nf_, ni_ = _stencil_rows(bands[t], bands[t + 1], mode, src, dst, write_v, write_f, grid, pinned,
                                         extra, prm, curve, rings[t], tmps[t], flats[t])
            counts[t, 0] = b_
            counts[t, 1] = nf_
            counts[t, 2] = ni_
        bad = 0
        nonfinite = 0
        nonfinite_in = 0
        for t in range(nbands):
            bad += counts[t, 0]
            nonfinite += counts[t, 1]
            nonfinite_in += counts[t, 2]
        return bad, nonfinite, nonfinite_in

    return sweep


_stencil_sweep_serial = _make_sweep(False)
_stencil_sweep_parallel = _make_sweep(True)


@njit(cache=True, inline="always", _nrt=False)
def _stencil_sweep(par, mode, src, dst, write_v, write_f, grid, pinned, extra, prm, curve, work):
    """One step of the grid from the state ``src`` (x, v, feff) into ``dst`` (x', v', feff'), by
    the parallel sweep when ``par``: (refused inputs, non-finite outputs, non-finite inputs).
    Compiled callers pass runtime values, never a constant (True, 1): numba types a constant
    argument as a literal (Literal[bool](True)) and compiles every callee again for it (measured:
    a cold compile of the first fuzzy run made each sweep, row pass and block twice). Inlined, so
    that where ``par`` is a compile-time constant (the blocks of _make_block) numba prunes the
    other branch and never compiles the sweep it does not call."""
    if par:
        return _stencil_sweep_parallel(mode, src, dst, write_v, write_f, grid, pinned, extra, prm, curve, work)
    return _stencil_sweep_serial(mode, src, dst, write_v, write_f, grid, pinned, extra, prm, curve, work)


@njit(cache=True, boundscheck=False, _nrt=False)
def _pinned_nonfinite(x, v, feff, pinned):
    """Whether a pinned node has a NaN or infinite entry of x, v or (when it has a row per node) feff."""
    with_f = feff.shape[0] == x.shape[0]
    for n in range(pinned.shape[0]):
        if pinned[n]:
            for a in range(3):
                if not (x[n, a] - x[n, a] == 0.0 and v[n, a] - v[n, a] == 0.0):
                    return True
                if with_f and not feff[n, a] - feff[n, a] == 0.0:
                    return True
    return False


def _stencil_block(par, nsteps, mode, src, dst, tmp, grid, pinned, extra, prm, winds, curve, work):
    """The block of the parallel sweep when ``par``, else of the serial one (from Python; compiled
    code calls _stencil_block_serial or _stencil_block_parallel itself)."""
    block = _stencil_block_parallel if par else _stencil_block_serial
    return block(nsteps, mode, src, dst, tmp, grid, pinned, extra, prm, winds, curve, work)


def _make_block(parallel: bool):
    """The block kernel of the serial or the parallel sweep, made twice by this factory: ``parallel``
    is a constant of the compiled code, so a serial block never compiles the parallel sweep
    (measured: the first fuzzy run's cold compile 34.5 -> 29.3 s of CPU)."""

    @njit(cache=True, _nrt=False)
    def block(nsteps, mode, src, dst, tmp, grid, pinned, extra, prm, winds, curve, work):
        return _block_steps(parallel, nsteps, mode, src, dst, tmp, grid, pinned, extra, prm, winds, curve, work)

    return block


@njit(cache=True, inline="always", _nrt=False)
def _block_steps(par, nsteps, mode, src, dst, tmp, grid, pinned, extra, prm, winds, curve, work):
    """nsteps steps from ``src`` (x, v, feff) into ``dst`` (x_out, v_out, feff_out) (``tmp``: scratch
    of the same shapes), threads over row bands when ``par``; ``grid``, ``curve``, ``work``: the
    bundles of .bundles, ``prm`` the step's parameters (its wind and scan entries are set here
    step by step), ``winds`` (n or 1, 3) the wind per step. Returns (steps done, refused inputs,
    non-finite outputs, non-finite entries of the input state): it stops after the first step that
    refuses a controller input or makes a non-finite value, or after the first when its input
    state has one (the caller raises check_state's error)."""
    x, v, feff = src
    controlled = mode == STENCIL_LINEAR or mode == STENCIL_CURVE
    explicit = mode == STENCIL_FORWARD or mode == STENCIL_SYMPLECTIC
    stepping = controlled or explicit
    # the input state's scan (first step). A stepping mode counts every free node's non-finite x, v
    # and (controlled) feff among its non-finite outputs: x' and v' are sums with them (0 * inf is
    # NaN, so a drag of 0 passes v's on too), and the controlled step tests feff' = feff + f. Only
    # the explicit modes' feff (given, not read) is scanned in the rows; a pinned node's entries
    # are looked at here; and only when the first step makes a non-finite value, refuses an input
    # or finds a pinned node's entry is the whole input counted, in a pass of its own (measured at
    # 512x512, one step per call, paired medians: leaving x and v out of the rows' scan made a
    # symplectic step 1.09x faster; leaving feff out too would have given another 1.09x). The
    # controller-outside mode counts no outputs: it scans everything in the rows; the force
    # gather's count is not read.
    if explicit:
        first_scan = SCAN_FEFF
    elif mode == STENCIL_OUTSIDE:
        first_scan = SCAN_ALL
    else:
        first_scan = SCAN_NONE
    p = prm                 # (a fresh array of each call: its wind entries are set per step)
    for s in range(nsteps):
        w = winds[s] if winds.shape[0] > 1 else winds[0]
        p[P_WIND] = w[0]
        p[P_WIND + 1] = w[1]
        p[P_WIND + 2] = w[2]
        lastone = s == nsteps - 1
        p[P_SCAN] = first_scan if s == 0 else SCAN_NONE
        to_out = (nsteps - 1 - s) % 2 == 0
        write_v = nsteps > 0      # True here; a runtime bool (see _stencil_sweep's docstring)
        write_f = lastone or controlled
        # (the four calls written out: src, dst and tmp may be typed apart, so no variable holds them all)
        if s == 0:
            if to_out:
                bad, nf, nin = _stencil_sweep(par, mode, src, dst, write_v, write_f, grid, pinned, extra, p, curve,
                                              work)
            else:
                bad, nf, nin = _stencil_sweep(par, mode, src, tmp, write_v, write_f, grid, pinned, extra, p, curve,
                                              work)
        elif to_out:
            bad, nf, nin = _stencil_sweep(par, mode, tmp, dst, write_v, write_f, grid, pinned, extra, p, curve, work)
        else:
            bad, nf, nin = _stencil_sweep(par, mode, dst, tmp, write_v, write_f, grid, pinned, extra, p, curve, work)
        if s == 0 and stepping and (nf or bad or nin or _pinned_nonfinite(x, v, feff, pinned)):
            nin = _count_nonfinite(x) + _count_nonfinite(v) + (_count_nonfinite(feff) if feff.shape[0] == x.shape[0]
                                                                else 0)
        if s == 0 and nin:
            return 1, bad, nf, nin
        if bad or nf:
            return s + 1, bad, nf, 0
    return nsteps, 0, 0, 0


_stencil_block_serial = _make_block(False)
_stencil_block_parallel = _make_block(True)





def _stencil_setup(model):
    """What every stencil call needs besides its arrays: (threads, a :class:`.bundles.Work` as a
    plain tuple: row bands, force rings, row buffers, flat force rows, per-band counts), the
    buffers reused from call to call (the tuple too, per model, thread and thread count)."""
    nthr = _stencil_threads(model)

    def build():
        bands = _bands(model, nthr)
        rings, tmps, flats = _stencil_buffers(model, len(bands) - 1)
        counts = np.zeros((len(bands) - 1, 3), dtype=np.int64)
        return tuple(Work(bands, rings, tmps, flats, counts))
    return nthr, _per_model(model, ("stencil_work", nthr), build)


def _grid(model) -> tuple:
    """The model's :class:`.bundles.Grid`, as a plain tuple (built once per model and thread)."""
    def build():
        st = model.stencil
        return tuple(Grid(st.cols, _slots(model), st.stiffness, st.rest_length, st.damping, st.damped, model.mass,
                          st.mass))
    return _per_model(model, "stencil_grid", build)


def _stencil_buffers(model, nbands):
    """Per band: the ring of spring-force rows (slot per offset, three rows, three components,
    padded columns) and the accumulators of a chunk of rows (three) with the curve's buffer (one),
    each stencil_chunk_rows rows long. A grid of at most STENCIL_WHOLE_NODES nodes in one band
    instead has the whole grid's flat force rows (slot per offset, three components: the rows of
    _grid_forces) and accumulators of every node; otherwise the flat rows are empty."""
    st = model.stencil
    cols, N = st.cols, st.rows * st.cols
    whole = nbands == 1 and N <= STENCIL_WHOLE_NODES
    flat = (nbands, STENCIL_SLOTS, 3, stencil_flat_pad(cols) + N) if whole else (nbands, STENCIL_SLOTS, 3, 0)
    tmp = N if whole else stencil_chunk_rows(cols) * cols
    return (_scratch(model, f"stencil_frows{nbands}", (nbands, STENCIL_SLOTS, 3, 3, cols + 2 * STENCIL_PAD)),
            _scratch(model, f"stencil_tmp{nbands}", (nbands, 4, tmp)),
            _scratch(model, f"stencil_flat{nbands}", flat))



def _bands(model, threads: int) -> np.ndarray:
    rows = model.stencil.rows
    nb = max(1, min(int(threads), rows))
    return _per_model(model, ("bands", nb), lambda: np.linspace(0, rows, nb + 1).round().astype(np.int64))


def _pin_flags(model, pinned) -> np.ndarray:
    """pinned as a writable bool array (one compiled version, not one for read-only masks too);
    the model's constant mask (no pin ever released) is copied once, any other per call."""
    N = model.n_nodes
    if pinned.shape[0] != N:
        return _per_model(model, "no_pins", lambda: np.zeros(N, dtype=bool))
    if pinned is model._pins_forever:
        return _per_model(model, "pins_forever", lambda: np.array(pinned, dtype=bool))
    return np.array(pinned, dtype=bool)


def _slots(model) -> np.ndarray:
    """The model's stencil offsets padded to STENCIL_SLOTS rows with (0, 0) (the kernels step the
    first len(stiffness) of them; the rest name force rows that stay zero)."""
    def build():
        offs = model.stencil.offsets
        out = np.zeros((STENCIL_SLOTS, 2), dtype=np.int64)
        out[:len(offs)] = offs
        return out
    return _per_model(model, "stencil_slots", build)


def _stencil_threads(model) -> int:
    return _nb.get_num_threads() if _parallel(model) else 1


def stencil_steps(model, mode, x, v, feff, t, dt, pinned, n=1, gain=0.0, curve=None, winds=None, extra=_EMPTY,
                  outputs=True, ext=None):
    """n steps (mode STENCIL_*) of a model with ``model.stencil`` in one compiled call:
    (x', v', f_eff', steps done, refused, non-finite). ``winds``: (n, 3) wind force per step or
    None (the wind at ``t`` for every step); ``extra``: (N, 3) forces of terms the kernels do not
    know (single steps only). Stops after the first step that refuses a controller input or
    makes a non-finite value."""
    N = model.n_nodes
    if ext is None:
        ext = terms.external(model, t)
    if winds is None:
        winds = ext.wind.reshape(1, 3)
    x, v, feff = _f(x), _f(v), _f(feff)
    feff_out = np.empty((N, 3), order="F")
    x_out = np.empty((N, 3), order="F") if outputs else _EMPTY_F
    v_out = np.empty((N, 3), order="F") if outputs else _EMPTY_F
    if n > 1:
        x_s = _scratch_f(model, "stencil_x", N)
        v_s = _scratch_f(model, "stencil_v", N)
        f_s = _scratch_f(model, "stencil_f", N)
    else:
        x_s = v_s = f_s = _EMPTY_F
    prm = step_params(ext.g, ext.drag, dt, None, gain, curve)
    nthr, work = _stencil_setup(model)
    pinned = _pin_flags(model, pinned)
    done, bad, nf, nin = _stencil_block(nthr > 1, int(n), int(mode), (x, v, feff), (x_out, v_out, feff_out),
                                        (x_s, v_s, f_s), _grid(model), pinned, extra, prm,
                                        np.ascontiguousarray(winds, dtype=float), curve_tables(curve), work)
    if nin:
        # the input state has a NaN or inf: check_state's own error (the steppers leave this scan to
        # the kernel: see _stencil_block; feff when it is given, as the explicit steppers give it
        # though they do not read it)
        from ..checks import check_finite
        for name, a in (("x", x), ("v", v), ("f_eff", feff)):
            if a.shape[0] == N:
                check_finite(name, a)
        raise AssertionError(f"the stencil kernel counted {nin} non-finite input entries; numpy finds none")
    return x_out, v_out, feff_out, int(done), int(bad), int(nf)


def _stencil_gather(model, x, v, ext, extra):
    N = model.n_nodes
    prm = step_params(ext.g, ext.drag, 1.0, ext.wind)
    x, v = _f(x), _f(v)
    out = np.empty((N, 3), order="F")
    nthr, work = _stencil_setup(model)
    none = (_EMPTY_F, _EMPTY_F, _EMPTY_F)
    _stencil_block(nthr > 1, 1, STENCIL_GATHER, (x, v, _EMPTY_F), (_EMPTY_F, _EMPTY_F, out), none, _grid(model),
                   _pin_flags(model, _NO_PINS), extra, prm, prm[P_WIND:P_WIND + 3].reshape(1, 3).copy(), NO_CURVE,
                   work)
    return out
