"""The stencil kernels' row passes: one step of a band of rows of a regular grid.

What is computed, and in which order, is described below; the sweeps over the bands, the block of
steps and the Python set-up are in :mod:`.stencil`.
"""
from __future__ import annotations

import math

from .curve import UNIFORM_HEAD, _clipped, _curve_exact, _curve_value, _lookup_constants
from .bundles import P_SCAN, _step_scalars
from .finite import _nonfinite_1d
from .springlist import _TINY_LENGTH
from .switch import _NOALIAS, njit

# ---------------------------------------------------------------------------
# stencil kernels: a regular grid with uniform springs per offset (model.stencil)
# ---------------------------------------------------------------------------
#
# No spring index arrays, no (S, 3) scratch, one pass per step. Rows are taken in order; each
# spring is computed once, from its i end's row (the offsets point forward: to the same row's
# later columns or to the next two rows), into a ring of spring-force rows: per offset, the last
# three rows of springs, each padded with zero columns. When row r's springs are done, every
# spring touching row r is in the ring (i ends in row r, j ends in rows r-2 .. r), so row r's
# forces are gathered in one pass (_node_sum: per node, the sum over the offsets of its force as
# an i end minus its force as a j end) and the row is integrated at once. (Adding each spring's
# force into two accumulator rows instead, per offset, cost a third of a 128x128 step; with the
# gather a block step is 1.03-1.15x faster, measured side by side.) A thread takes a contiguous
# band of rows [r0, r1) and first replays the springs of rows r0-2 and r0-1 into its own ring: no
# atomics, and a node's forces are summed in the same order whatever the number of threads, so any
# thread count gives the serial result bit for bit.
#
# The gathered rows are integrated a chunk at a time (STENCIL_CHUNK entries: several short rows
# per call of the row step, whose calls cost more than their arithmetic on a 16-column row), and a
# small grid swept by one band computes its springs for the whole grid at once (_grid_forces: one
# call per offset over the contiguous range of i ends, not one per row; measured at 18x16 a step
# took 6.3 us against 15.5 us row by row). Both give the row-by-row result bit for bit: each
# spring's and each node's arithmetic, and the order of every sum, is the same.
#
# A block call advances n steps in one compiled call, ping-ponging between the output arrays and
# one scratch array per quantity. f_eff of the explicit steps (m v / dt) is written at the last
# step only. (The controlled step's v' = act(f_eff')/dt could be recomputed from f_eff instead of
# stored: measured, the second curve lookup per component cost more than the bytes it saves.)

STENCIL_GATHER, STENCIL_FORWARD, STENCIL_SYMPLECTIC, STENCIL_OUTSIDE, STENCIL_LINEAR, STENCIL_CURVE = range(6)


@njit(cache=True, inline="always", _nrt=False)
def _columns(a, lo, L):
    """Rows lo .. lo+L-1 of an (N, 3) array as three 1-D views, one per component."""
    return a[lo:lo + L, 0], a[lo:lo + L, 1], a[lo:lo + L, 2]


@njit(cache=True, boundscheck=False, _nrt=False)
def _stencil_row_springs(x, v, pinned, a0, b0, L, k, L0, c, damped, zero_pin, t0, t1, t2):
    """Forces on the i ends of L springs of one offset: i ends a0 .. a0+L-1, j ends b0 .. b0+L-1,
    into t0[:L], t1[:L], t2[:L] (one per component). One loop over contiguous nodes (the compiler
    vectorises it when the state arrays are column-major, (N, 3) order 'F'). Every array is read
    through a slice indexed by the loop counter alone: numba wraps a negative index, and an index
    the compiler cannot prove non-negative (a0 + j) made every load a gather (measured: the loop
    ran at half speed)."""
    xa0, xa1, xa2 = _columns(x, a0, L)
    xb0, xb1, xb2 = _columns(x, b0, L)
    if damped:
        va0, va1, va2 = _columns(v, a0, L)
        vb0, vb1, vb2 = _columns(v, b0, L)
        pa_ = pinned[a0:a0 + L]
        pb_ = pinned[b0:b0 + L]
    for j in range(L):
        dx = xb0[j] - xa0[j]
        dy = xb1[j] - xa1[j]
        dz = xb2[j] - xa2[j]
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        inv = 1.0 / length if length > _TINY_LENGTH else 0.0
        ux = dx * inv
        uy = dy * inv
        uz = dz * inv
        mag = k * (length - L0)
        if damped:
            # the explicit steppers move pinned nodes with v = 0; the force and the
            # controlled step read v as given
            pa = zero_pin and pa_[j]
            pb = zero_pin and pb_[j]
            w0 = (0.0 if pb else vb0[j]) - (0.0 if pa else va0[j])
            w1 = (0.0 if pb else vb1[j]) - (0.0 if pa else va1[j])
            w2 = (0.0 if pb else vb2[j]) - (0.0 if pa else va2[j])
            mag += c * (w0 * ux + w1 * uy + w2 * uz)
        t0[j] = mag * ux
        t1[j] = mag * uy
        t2[j] = mag * uz


@njit(cache=True, boundscheck=False, _nrt=False)
def _explicit_row(acc, xa, va, xo, vo, fo, base, cols, mga, wa, drag, m, inv_m, dt, symplectic, write_f):
    """Forward / symplectic Euler of one component of one row (uniform masses, no extra force
    term), with the same arithmetic as the general loop of _stencil_rows, branch-free (pinned
    nodes are computed too and overwritten after): the compiler vectorises it. Returns how many
    of the row's (x', v') are not finite."""
    nonfinite = 0
    xa = xa[base:base + cols]     # slices indexed by the loop counter alone (see _stencil_row_springs)
    va = va[base:base + cols]
    xo = xo[base:base + cols]
    vo = vo[base:base + cols]
    fo = fo[base:base + cols] if write_f else fo
    acc = acc[:cols]
    for j in range(cols):
        v_ = va[j]
        f = acc[j] + (mga - drag * v_ + wa)
        vn = v_ + (f * inv_m) * dt
        xn = xa[j] + (vn if symplectic else v_) * dt
        xo[j] = xn
        vo[j] = vn
        if write_f:
            fo[j] = m * vn / dt
        nonfinite += 0 if (xn - xn == 0.0 and vn - vn == 0.0) else 1
    return nonfinite


@njit(cache=True, inline="always", _nrt=False)
def _moved(xa, xo, vo, j, d, dt, fe):
    """The controlled step's move of component j by d: x' = x + d, v' = d / dt. 1 when x', v' or
    the effective force fe is not finite, else 0."""
    xn = xa[j] + d
    xo[j] = xn
    vn = d / dt
    vo[j] = vn
    return 0 if (xn - xn == 0.0 and vn - vn == 0.0 and fe - fe == 0.0) else 1


@njit(cache=True, boundscheck=False, _nrt=False, **_NOALIAS)
def _controlled_row(acc, xa, va, fa, xo, vo, fo, base, cols, mga, wa, drag, dt, curve, gain, in_scale, out_scale,
                    u_lo, u_hi, clip_error, no_fire, tab, bucket, dead, utab, x_first, inv_h, nb, last, ybuf):
    """The controlled step (linear, or the control curve when ``curve``) of one component of one
    row (uniform masses, no extra force term), with the same arithmetic as the general loop of
    _stencil_rows and no per-node pin test (pinned nodes are computed too and overwritten
    after). Returns (refused inputs, non-finite outputs) of the row."""
    bad = 0
    nonfinite = 0
    xa = xa[base:base + cols]     # slices indexed by the loop counter alone (see _stencil_row_springs)
    va = va[base:base + cols]
    fa = fa[base:base + cols]
    xo = xo[base:base + cols]
    vo = vo[base:base + cols]
    fo = fo[base:base + cols]
    acc = acc[:cols]
    if curve and utab.shape[0] > UNIFORM_HEAD:
        # the control curve's uniform resample, the lookup of _curve_value's with the same float
        # operations (so the same values, bit for bit), in three branch-free loops (selects) that
        # vectorise, which a loop calling the exact lookup does not: the clipped inputs; their
        # lookups, NaN where the exact lookup is needed (a cell the resample does not cover, the
        # floats between an end node and the universe's end); the step. Then those few components
        # again with the exact lookup. (Measured on one 512-column row in L1: the inputs and the
        # lookups in one loop took 1.3x as long as in two; the lookups and the step in one loop
        # were not vectorised.)
        ncell = utab.shape[0] - UNIFORM_HEAD
        inv_w = utab[0, 0]
        x_hi = utab[0, 1]
        lo_node = utab[1, 0]
        lo_value = utab[1, 1]
        hi_node = utab[2, 0]
        hi_value = utab[2, 1]
        cell_value = utab[UNIFORM_HEAD:, 0]
        cell_rise = utab[UNIFORM_HEAD:, 1]
        yb = ybuf[:cols]
        for j in range(cols):
            f = acc[j] + (mga - drag * va[j] + wa)
            fe = fa[j] + f
            fo[j] = fe
            z = in_scale * fe
            bad += 1 if (z != z or (clip_error and (z < u_lo or z > u_hi))) else 0
            yb[j] = _clipped(z, u_lo, u_hi)
        for j in range(cols):
            zc = yb[j]
            inside = zc > x_first and zc < x_hi
            t = (zc - x_first) * inv_w if inside else 0.0
            k = int(t)
            k = ncell - 1 if k >= ncell else (0 if k < 0 else k)
            y = cell_value[k] + cell_rise[k] * (t - k)
            if not inside:
                y = hi_value if zc >= hi_node else (lo_value if zc <= lo_node else math.nan)
            yb[j] = y
        nexact = 0
        for j in range(cols):
            y = yb[j]
            nexact += 1 if y != y else 0
            nonfinite += _moved(xa, xo, vo, j, out_scale * y, dt, fo[j])
        if nexact:
            for j in range(cols):
                if yb[j] != yb[j]:
                    y = _curve_exact(_clipped(in_scale * fo[j], u_lo, u_hi), tab, bucket, dead, no_fire, x_first,
                                     inv_h, nb, last)
                    yb[j] = y
                    nonfinite += _moved(xa, xo, vo, j, out_scale * y, dt, fo[j]) - 1
        return bad, nonfinite
    if not curve:
        # the linear controller: its own loop (a loop holding the exact lookup is not vectorised)
        for j in range(cols):
            f = acc[j] + (mga - drag * va[j] + wa)
            fe = fa[j] + f
            fo[j] = fe
            nonfinite += _moved(xa, xo, vo, j, gain * fe, dt, fe)
        return bad, nonfinite
    # the curve with no uniform resample: the exact lookup for every component
    for j in range(cols):
        f = acc[j] + (mga - drag * va[j] + wa)
        fe = fa[j] + f
        fo[j] = fe
        z = in_scale * fe
        if z != z or (clip_error and (z < u_lo or z > u_hi)):
            bad += 1
        d = out_scale * _curve_value(_clipped(z, u_lo, u_hi), tab, bucket, dead, utab, no_fire, x_first, inv_h, nb, last)
        nonfinite += _moved(xa, xo, vo, j, d, dt, fe)
    return bad, nonfinite


#: entries of a row chunk at most: the rows whose forces are gathered before they are integrated
#: in one call per component (stencil_chunk_rows); a 16-column row integrated on its own cost more
#: in calls than in arithmetic
STENCIL_CHUNK = 512


def stencil_chunk_rows(cols: int) -> int:
    """Rows of a chunk of a grid of ``cols`` columns (one at least): the row buffers' length is this
    times cols."""
    return max(1, STENCIL_CHUNK // cols)


#: the first step's scan of the input state (prm[P_SCAN] of _stencil_rows)
SCAN_NONE, SCAN_ALL, SCAN_FEFF = 0.0, 1.0, 2.0

#: columns of zeros on each side of a row of spring forces (the largest column offset): a node's
#: j-end force is read at its column minus the offset's, with no test for the row's ends
STENCIL_PAD = 2
#: slots of the spring-force ring, one per offset of model.STENCIL_OFFSETS (a model's own offsets
#: take the first slots; the others stay zero)
STENCIL_SLOTS = 6


@njit(cache=True, boundscheck=False, _nrt=False, **_NOALIAS)
def _node_sum(out, i0, i1, i2, i3, i4, i5, j0, j1, j2, j3, j4, j5, n):
    """out[:n] = the sum over the six offsets of (force at the node as a spring's i end) - (force
    at it as a j end): twelve row slices read in one loop and one store, branch-free (the force
    rows are zero where no spring is). Written in place of adding each spring's force into two
    accumulator rows, which read and wrote the accumulators once per offset (measured: a third
    of a step at 128x128). The array arguments never overlap out (noalias: it vectorises)."""
    o = out[:n]
    for c in range(n):
        o[c] = (((i0[c] - j0[c]) + (i1[c] - j1[c])) + ((i2[c] - j2[c]) + (i3[c] - j3[c]))) + \
               ((i4[c] - j4[c]) + (i5[c] - j5[c]))


@njit(cache=True, inline="always", _nrt=False)
def _row_force(frows, slots, a, cols, r, out):
    """out[:cols] = the spring forces on row r's nodes, component a, from the force ring
    (frows[q, ring row, component, PAD + column]: ring row r % 3 of slot q holds the springs of
    offset slots[q] whose i end is in row r; a slot of no offset is zero, at offset (0, 0))."""
    P = STENCIL_PAD
    o = r % 3
    return _node_sum(out, frows[0, o, a, P:P + cols], frows[1, o, a, P:P + cols], frows[2, o, a, P:P + cols],
                     frows[3, o, a, P:P + cols], frows[4, o, a, P:P + cols], frows[5, o, a, P:P + cols],
                     frows[0, (r - slots[0, 0]) % 3, a, P - slots[0, 1]:P - slots[0, 1] + cols],
                     frows[1, (r - slots[1, 0]) % 3, a, P - slots[1, 1]:P - slots[1, 1] + cols],
                     frows[2, (r - slots[2, 0]) % 3, a, P - slots[2, 1]:P - slots[2, 1] + cols],
                     frows[3, (r - slots[3, 0]) % 3, a, P - slots[3, 1]:P - slots[3, 1] + cols],
                     frows[4, (r - slots[4, 0]) % 3, a, P - slots[4, 1]:P - slots[4, 1] + cols],
                     frows[5, (r - slots[5, 0]) % 3, a, P - slots[5, 1]:P - slots[5, 1] + cols], cols)


#: nodes of a grid at most whose spring forces a serial sweep computes for the whole grid at once
#: (_grid_forces: one call per offset and per component, not per row; its flat force rows are
#: STENCIL_SLOTS x 3 x (nodes + stencil_flat_pad) floats)
STENCIL_WHOLE_NODES = 4096


def stencil_flat_pad(cols: int) -> int:
    """Zero entries before a flat force row (_grid_forces): at least the largest j-end offset (two rows)."""
    return 2 * cols + STENCIL_PAD


@njit(cache=True, inline="always", _nrt=False)
def _offset_span(r0, r_end, cols, dj):
    """The i ends of an offset with column step dj in rows r0 .. r_end - 1 as one contiguous range:
    (c_lo, c_hi, a0, a1), the i-end columns c_lo .. c_hi - 1 of each row and the range a0 .. a1 - 1
    of node indices. The range also holds the pairs that wrap from a row's end to the next row's
    start (_zero_wrapped), which are no springs."""
    c_lo = -dj if dj < 0 else 0
    c_hi = cols - dj if dj > 0 else cols
    return c_lo, c_hi, r0 * cols + c_lo, (r_end - 1) * cols + c_hi


@njit(cache=True, inline="always", _nrt=False)
def _zero_wrapped(seg, a0, r0, r_end, cols, c_lo, c_hi):
    """seg[i - a0] = 0 for the i of _offset_span's range a0 .. that wrap between rows (no springs)."""
    for r in range(r0, r_end - 1):
        for c in range(c_hi, cols + c_lo):
            seg[r * cols + c - a0] = 0.0


@njit(cache=True, boundscheck=False, _nrt=False)
def _grid_forces(x, v, pinned, rows, cols, offs, kk, LL, cc, damped, zero_pin, flat, acc):
    """acc[a, :N] = the spring forces on every node of the whole grid (component a), with the row
    passes' arithmetic and order, so the same values bit for bit. Per offset q, its springs' forces
    on their i ends come from one _stencil_row_springs call over the contiguous range of i ends,
    into flat[q, a, P + i] (P = stencil_flat_pad). With a column offset that range also holds the
    pairs that wrap from a row's end to the next row's start, which are no springs; those entries
    are set to 0 after, as is every entry of no spring. Then one _node_sum per component of the
    i-end rows and the j-end rows (flat shifted by the offset's di cols + dj), the gather's
    order. For a small grid: a row at a time took a few hundred calls a step, which cost more
    than the springs (measured at 18x16)."""
    N = rows * cols
    P = flat.shape[2] - N
    nf = kk.shape[0]
    for q in range(flat.shape[0]):
        fq = flat[q]
        di, dj = offs[q, 0], offs[q, 1]
        if q >= nf or rows - di <= 0:
            fq[:, :] = 0.0
            continue
        c_lo, c_hi, a0, a1 = _offset_span(0, rows - di, cols, dj)
        _stencil_row_springs(x, v, pinned, a0, a0 + di * cols + dj, a1 - a0, kk[q], LL[q], cc[q], damped, zero_pin,
                             fq[0, P + a0:P + a1], fq[1, P + a0:P + a1], fq[2, P + a0:P + a1])
        for a in range(3):
            fq[a, :P + a0] = 0.0
            fq[a, P + a1:] = 0.0
            _zero_wrapped(fq[a, P + a0:P + a1], a0, 0, rows - di, cols, c_lo, c_hi)
    o0 = offs[0, 0] * cols + offs[0, 1]
    o1 = offs[1, 0] * cols + offs[1, 1]
    o2 = offs[2, 0] * cols + offs[2, 1]
    o3 = offs[3, 0] * cols + offs[3, 1]
    o4 = offs[4, 0] * cols + offs[4, 1]
    o5 = offs[5, 0] * cols + offs[5, 1]
    for a in range(3):
        _node_sum(acc[a], flat[0, a, P:P + N], flat[1, a, P:P + N], flat[2, a, P:P + N], flat[3, a, P:P + N],
                  flat[4, a, P:P + N], flat[5, a, P:P + N], flat[0, a, P - o0:P - o0 + N],
                  flat[1, a, P - o1:P - o1 + N], flat[2, a, P - o2:P - o2 + N], flat[3, a, P - o3:P - o3 + N],
                  flat[4, a, P - o4:P - o4 + N], flat[5, a, P - o5:P - o5 + N], N)


@njit(cache=True, boundscheck=False, _nrt=False)
def _stencil_rows(r0, r1, mode, src, dst, write_v, write_f, grid, pinned, extra, prm, curve, frows, tmp, flat):
    """One step of rows [r0, r1) (see above) from ``src`` (x, v, feff) into ``dst`` (x_out, v_out,
    feff_out); ``grid``, ``curve``: the bundles of .bundles, ``prm`` the step's parameters;
    ``frows`` the band's force ring, ``tmp`` its accumulators, ``flat`` the whole grid's flat force
    rows (_grid_forces) or an empty array. Returns
    (refused controller inputs, non-finite outputs, non-finite inputs counted in the rows:
    prm[P_SCAN] says which, see _stencil_block: entries of x and v for SCAN_ALL, and of feff, when
    it has a row per node, for SCAN_ALL and SCAN_FEFF). write_v / write_f: whether v_out / feff_out
    are written (explicit modes)."""
    x, v, feff = src
    x_out, v_out, feff_out = dst
    cols, offs, kk, LL, cc, damped, mass, m_uniform = grid
    tab, bucket, dead, utab = curve
    rows = x.shape[0] // cols
    g0, g1, g2, w0, w1, w2, drag, dt, gain, in_scale, out_scale, u_lo, u_hi, clip_error, no_fire = _step_scalars(prm)
    last, nb, x_first, inv_h = _lookup_constants(tab, bucket)
    uniform = m_uniform == m_uniform
    has_extra = extra.shape[0] > 0
    nf = kk.shape[0]          # the model's offsets: offs[:nf] (offs has STENCIL_SLOTS rows, the rest (0, 0))
    zero_pin = mode == STENCIL_FORWARD or mode == STENCIL_SYMPLECTIC
    bad = 0
    nonfinite = 0
    nonfinite_in = 0
    # the block's first step: count the input state's non-finite entries of x and v (SCAN_ALL) and
    # of feff (SCAN_ALL, SCAN_FEFF) while each row is in cache (see _stencil_block)
    scan = prm[P_SCAN] == SCAN_ALL
    scan_f = prm[P_SCAN] != SCAN_NONE and feff.shape[0] == x.shape[0]
    acc = tmp[:3]
    ybuf = tmp[3]
    chunk = max(1, tmp.shape[1] // cols)      # rows gathered before they are integrated (stencil_chunk_rows)
    c0 = r0                                   # the first row of the chunk being gathered
    start = r0 - 2 if r0 >= 2 else 0
    # the whole grid's forces at once (a serial sweep of a small grid, given flat buffers: _grid_forces),
    # then one pass of the loop below for rows 0 .. r1 - 1 as one chunk
    whole = r0 == 0 and r1 == rows and flat.shape[2] >= x.shape[0] and tmp.shape[1] >= x.shape[0]
    if whole:
        _grid_forces(x, v, pinned, rows, cols, offs, kk, LL, cc, damped, zero_pin, flat, acc)
        start = r1 - 1
    else:
        frows[:] = 0.0        # the rows above the band's first (none, or replayed below) and the pads: zero
    for r in range(start, r1):
        if not whole:
            # -- the springs whose i end is in row r, into ring row r % 3 of their offset's slot
            for q in range(nf):
                di = offs[q, 0]
                dj = offs[q, 1]
                fq = frows[q, r % 3]
                if r + di >= rows:
                    fq[:] = 0.0           # no springs of this offset from row r (it held row r - 3's)
                    continue
                j0 = -dj if dj < 0 else 0
                j1 = cols - dj if dj > 0 else cols
                L = j1 - j0
                c0_ = STENCIL_PAD + j0
                _stencil_row_springs(x, v, pinned, r * cols + j0, (r + di) * cols + dj + j0, L, kk[q], LL[q], cc[q],
                                     damped, zero_pin, fq[0, c0_:c0_ + L], fq[1, c0_:c0_ + L], fq[2, c0_:c0_ + L])
            if r < r0:            # a replayed row of the band above: only its springs are needed here
                continue
            # -- every spring touching row r is in the ring (i ends in row r, j ends in rows r - 2 .. r):
            # its forces go into the chunk's accumulators
            off = (r - c0) * cols
            for a in range(3):
                _row_force(frows, offs, a, cols, r, acc[a, off:off + cols])
            if r + 1 - c0 < chunk and r + 1 < r1:
                continue
        # -- rows c0 .. r are complete: external forces and the step, for the chunk at once (each
        # node's arithmetic is its own: the chunk's length changes no value)
        base = c0 * cols
        cn = (r + 1 - c0) * cols  # the chunk's nodes: base .. base + cn - 1
        c0 = r + 1
        if scan_f or scan:
            # the input state's NaN / inf, counted while the rows are in cache (the steppers' check_state
            # leaves this scan to the kernel)
            for a in range(3):
                if scan:
                    nonfinite_in += _nonfinite_1d(x[base:base + cn, a]) + _nonfinite_1d(v[base:base + cn, a])
                if scan_f:
                    nonfinite_in += _nonfinite_1d(feff[base:base + cn, a])
        if zero_pin and uniform and not has_extra and write_v:
            # forward / symplectic Euler, the common case: one branch-free loop per component,
            # then the chunk's pinned nodes are set (and their computed values not counted)
            for a in range(3):
                ga = g0 if a == 0 else (g1 if a == 1 else g2)
                wa = w0 if a == 0 else (w1 if a == 1 else w2)
                nonfinite += _explicit_row(acc[a], x[:, a], v[:, a], x_out[:, a], v_out[:, a], feff_out[:, a], base,
                                           cn, m_uniform * ga, wa, drag, m_uniform, 1.0 / m_uniform, dt,
                                           mode == STENCIL_SYMPLECTIC, write_f)
            for j in range(cn):
                n = base + j
                if pinned[n]:
                    for a in range(3):
                        xn = x_out[n, a]
                        vn = v_out[n, a]
                        if not (xn - xn == 0.0 and vn - vn == 0.0):
                            nonfinite -= 1
                        x_out[n, a] = x[n, a]
                        v_out[n, a] = 0.0
                        if write_f:
                            feff_out[n, a] = 0.0
            continue
        if (mode == STENCIL_LINEAR or mode == STENCIL_CURVE) and uniform and not has_extra and write_v:
            for a in range(3):
                ga = g0 if a == 0 else (g1 if a == 1 else g2)
                wa = w0 if a == 0 else (w1 if a == 1 else w2)
                b_, nf_ = _controlled_row(acc[a], x[:, a], v[:, a], feff[:, a], x_out[:, a], v_out[:, a],
                                          feff_out[:, a], base, cn, m_uniform * ga, wa, drag, dt,
                                          mode == STENCIL_CURVE, gain, in_scale, out_scale, u_lo, u_hi, clip_error,
                                          no_fire, tab, bucket, dead, utab, x_first, inv_h, nb, last, ybuf)
                bad += b_
                nonfinite += nf_
            for j in range(cn):
                n = base + j
                if pinned[n]:
                    for a in range(3):
                        fe = feff_out[n, a]
                        xn = x_out[n, a]
                        vn = v_out[n, a]
                        z = in_scale * fe
                        if mode == STENCIL_CURVE and (z != z or (clip_error and (z < u_lo or z > u_hi))):
                            bad -= 1
                        if not (xn - xn == 0.0 and vn - vn == 0.0 and fe - fe == 0.0):
                            nonfinite -= 1
                        feff_out[n, a] = 0.0
                        x_out[n, a] = x[n, a]
                        v_out[n, a] = 0.0
            continue
        for a in range(3):
            ga = g0 if a == 0 else (g1 if a == 1 else g2)
            wa = w0 if a == 0 else (w1 if a == 1 else w2)
            for j in range(cn):
                n = base + j
                f = acc[a, j]
                pin = pinned[n]
                if mode != STENCIL_GATHER and pin:
                    feff_out[n, a] = 0.0
                    if mode != STENCIL_OUTSIDE:
                        x_out[n, a] = x[n, a]
                        if write_v:
                            v_out[n, a] = 0.0
                    continue
                m = m_uniform if uniform else mass[n]
                if pin and zero_pin:
                    va = 0.0
                else:
                    va = v[n, a]
                f += m * ga - drag * va + wa
                if has_extra:
                    f += extra[n, a]
                if mode == STENCIL_GATHER:
                    feff_out[n, a] = f
                    continue
                if mode == STENCIL_FORWARD or mode == STENCIL_SYMPLECTIC:
                    vn = va + (f * (1.0 / m)) * dt
                    if mode == STENCIL_SYMPLECTIC:
                        xn = x[n, a] + vn * dt
                    else:
                        xn = x[n, a] + va * dt
                    x_out[n, a] = xn
                    if write_v:
                        v_out[n, a] = vn
                    if write_f:
                        feff_out[n, a] = m * vn / dt
                    if not (xn - xn == 0.0 and vn - vn == 0.0):
                        nonfinite += 1
                    continue
                fe = feff[n, a] + f
                feff_out[n, a] = fe
                if mode == STENCIL_OUTSIDE:
                    continue
                if mode == STENCIL_CURVE:
                    z0 = in_scale * fe
                    if z0 != z0 or (clip_error and (z0 < u_lo or z0 > u_hi)):
                        bad += 1
                # the controller's displacement for fe
                if mode == STENCIL_LINEAR:
                    d = gain * fe
                else:
                    y = _curve_value(_clipped(in_scale * fe, u_lo, u_hi), tab, bucket, dead, utab, no_fire, x_first, inv_h,
                                     nb, last)
                    d = out_scale * y
                xn = x[n, a] + d
                x_out[n, a] = xn
                vn = d / dt
                if write_v:
                    v_out[n, a] = vn
                if not (xn - xn == 0.0 and vn - vn == 0.0 and fe - fe == 0.0):
                    nonfinite += 1
    return bad, nonfinite, nonfinite_in



