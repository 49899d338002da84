"""The control curve's compiled lookup and the tables it reads.

The compiled lookup (:func:`_curve_exact`, :func:`_curve_value`) reads a curve's nodes, values and
slopes (``tab``), its exact two-level bucket index (:func:`curve_index`), its dead intervals, and
optionally a uniform resample (:func:`curve_uniform`). :func:`exact_curve` and
:func:`uniform_curve` are the same lookups in numpy, the references the compiled ones are tested
against bit for bit. ``_NO_*``: the tables of a call with no curve.
"""
from __future__ import annotations

import numpy as np

from .switch import njit

#: rows of a uniform curve table (curve_uniform) before its cells: (inv_w, last node), (universe low,
#: curve there), (universe high, curve there)
UNIFORM_HEAD = 3


@njit(cache=True, inline="always", _nrt=False)
def _clipped(z, u_lo, u_hi):
    """A controller input as the curve reads it: NaN as 0 (the step refuses it anyway), then
    clipped to the universe [u_lo, u_hi]."""
    if z != z:
        z = 0.0
    if z < u_lo:
        z = u_lo
    elif z > u_hi:
        z = u_hi
    return z


@njit(cache=True, inline="always", _nrt=False)
def _curve_value(z, tab, bucket, dead, utab, no_fire, x_first, inv_h, nb, last):
    """A control curve at z (already clipped to its universe), as the kernels look it up: the exact
    lookup (:func:`_curve_exact`) when ``utab`` is empty, else the uniform resample of
    :func:`curve_uniform` (its layout there): for z strictly between the end nodes
    t = (z - nodes[0]) inv_w, k = int(t) (at most cells - 1), value + rise (t - k); at the
    universe's ends (where the clipped inputs land) the stored values; uncovered cells (NaN)
    and the floats between an end node and the universe's end take the exact lookup, bit for
    bit. (Measured: selects instead of these branches made the lookup slower, not faster.)"""
    y = 0.0
    exact = True
    if utab.shape[0] <= UNIFORM_HEAD:
        pass
    elif z > x_first and z < utab[0, 1]:
        t = (z - x_first) * utab[0, 0]
        k = int(t)
        ncell = utab.shape[0] - UNIFORM_HEAD
        if k >= ncell:
            k = ncell - 1
        y = utab[k + UNIFORM_HEAD, 0] + utab[k + UNIFORM_HEAD, 1] * (t - k)
        exact = y != y
    elif z >= utab[2, 0]:
        y = utab[2, 1]
        exact = False
    elif z <= utab[1, 0]:
        y = utab[1, 1]
        exact = False
    if exact:     # one inlined copy of the exact lookup
        y = _curve_exact(z, tab, bucket, dead, no_fire, x_first, inv_h, nb, last)
    return y


@njit(cache=True, inline="always", _nrt=False)
def _lookup_constants(tab, bucket):
    """(last, nb, x_first, inv_h) of a curve's tables, as :func:`_curve_exact` takes them: the last
    node's row, the first level's buckets, the first node and nb / span (0 for a single node)."""
    last = tab.shape[0] - 1
    nb = bucket[0]
    x_first = tab[0, 0]
    inv_h = nb / (tab[last, 0] - tab[0, 0]) if last > 0 else 0.0
    return last, nb, x_first, inv_h


@njit(cache=True, inline="always", _nrt=False)
def _curve_exact(z, tab, bucket, dead, no_fire, x_first, inv_h, nb, last):
    """A control curve at z (already clipped to its universe): np.interp(z, nodes, values) by
    numpy's formula, no_fire inside a dead (no rule fires) interval, bit for bit. The one lookup
    both the spring-list node pass and the stencil rows use. ``tab`` is (L, 3): node, value,
    slope of each segment (interleaved: one cache line per lookup; measured, three separate rows
    made the lookup several times slower).

    The segment comes from the exact two-level bucket index of :func:`curve_index` (``nb`` its
    first level's buckets, ``inv_h`` = nb / span): an entry e >= 0 means the z lie in segment e
    or e + 1, one compare; a scanned first-level bucket sends z to its slots on the finer grid;
    a slot entry -(lo + 1) (a cluster of adjacent-float nodes, a dead interval, an end) is
    clamped to the ends, bisected from lo, and checked against the dead intervals."""
    b = int((z - x_first) * inv_h)
    b = 0 if b < 0 else (nb - 1 if b >= nb else b)
    e = bucket[2 + b]
    if e < 0:
        sub = bucket[1]
        first = b * sub
        fb = int((z - x_first) * ((nb * sub) / (tab[last, 0] - tab[0, 0])))
        fb = first if fb < first else (first + sub - 1 if fb > first + sub - 1 else fb)
        e = bucket[2 + nb + (-e - 1) * sub + (fb - first)]
    if e >= 0:
        lo = e + 1 if tab[e + 1, 0] <= z else e
        xn = tab[lo, 0]
        y = tab[lo, 1] if xn == z else tab[lo, 2] * (z - xn) + tab[lo, 1]
    else:
        if z <= tab[0, 0]:
            y = tab[0, 1]
        elif z >= tab[last, 0]:
            y = tab[last, 1]
        else:
            # the last segment start <= z from lo on, by bisection (a slot may hold a cluster of
            # dozens of adjacent-float nodes, as the paper design's jumps at 0 and its ends)
            lo = -e - 1
            hi = last - 1
            while lo < hi:
                mid = (lo + hi + 1) >> 1
                if tab[mid, 0] <= z:
                    lo = mid
                else:
                    hi = mid - 1
            xn = tab[lo, 0]
            y = tab[lo, 1] if xn == z else tab[lo, 2] * (z - xn) + tab[lo, 1]
        for q in range(dead.shape[1]):
            if z >= dead[0, q] and z <= dead[1, q]:
                y = no_fire
    return y

_NO_TAB = np.zeros((2, 3))
_NO_TAB[1, 0] = 1.0
_NO_BUCKET = np.array([1, 1, 0], dtype=np.int64)   # curve_index's layout
_NO_DEAD = np.zeros((2, 0))
_NO_UTAB = np.zeros((0, 2))     # no uniform curve table: the exact lookup

def _bucket_of(z, x_first, inv_h, nb):
    """The bucket the compiled lookup puts each z in: int((z - x_first) * inv_h), clamped to
    [0, nb - 1] (the same float operations as _curve_exact, so the same buckets bit for bit)."""
    b = ((z - x_first) * inv_h).astype(np.int64)
    return np.clip(b, 0, nb - 1)


def _float_key(x):
    """Floats as int64 in the same order (adjacent floats are adjacent integers; -0.0 is 0.0)."""
    i = np.asarray(x, dtype=float).view(np.int64)
    return np.where(i < 0, -(i & 0x7FFFFFFFFFFFFFFF), i)


def _key_float(k):
    k = np.asarray(k, dtype=np.int64)
    return np.where(k < 0, (-k) | np.int64(-0x8000000000000000), k).view(float)


def _first_key(pred, lo_k, hi_k):
    """Per entry, the smallest float key in [lo_k, hi_k] where the monotone ``pred`` (of floats)
    holds, by bisection over the floats in their order; hi_k where it holds nowhere below."""
    lo_k, hi_k = np.array(lo_k, dtype=np.int64), np.array(hi_k, dtype=np.int64)
    at_lo = pred(_key_float(lo_k))
    while True:          # invariant (where not at_lo): not pred(lo_k), pred(hi_k) or hi_k the bound
        open_ = (hi_k - lo_k > 1) & ~at_lo
        if not open_.any():
            break
        mid = lo_k + (hi_k - lo_k) // 2
        ok = pred(_key_float(mid))
        hi_k = np.where(open_ & ok, mid, hi_k)
        lo_k = np.where(open_ & ~ok, mid, lo_k)
    return np.where(at_lo, lo_k, hi_k)


#: sub-buckets per scanned bucket in the curve index's second level
CURVE_SUB_BUCKETS = 64


def curve_index(nodes: np.ndarray, dead=(), per_node: int = 4, sub: int = CURVE_SUB_BUCKETS) -> np.ndarray:
    """The exact two-level bucket index of the compiled exact curve lookup (_curve_exact), one int64
    array: ``[nb, sub, main (nb entries), second level (sub entries per scanned bucket)]``.

    Level one: ``nb = per_node * len(nodes)`` uniform buckets over [nodes[0], nodes[-1]],
    b = int((z - nodes[0]) * inv_h) clamped (inv_h = nb / span). Entry b >= 0 is ``lo``, the
    segment (nodes[lo] <= z < nodes[lo + 1], lo clipped to [0, len - 2]) of the smallest float z
    the lookup's own formula puts in bucket b (found by bisection over the floats), when the
    bucket's largest z lies in segment lo or lo + 1 (one compare finds it). A bucket that spans
    more nodes, touches one of the closed ``dead`` intervals ((a, b) pairs) or is the first or
    last (which hold the z beyond the nodes) has the entry ``-(1 + i)``: the i-th scanned bucket,
    whose z are put by the finer grid fb = int((z - nodes[0]) * inv_h2) (inv_h2 = nb sub / span),
    clamped to the bucket's own ``sub`` slots, into the second level, built the same way; a slot
    there that is still not one compare (a cluster of adjacent-float nodes, a dead interval, an
    end) is ``-(lo + 1)``, which the lookup clamps, bisects from lo and checks against the dead
    intervals. So the lookup finds numpy's segment for every z; measured on the paper design,
    the first level alone left 90 % of a flag run's inputs (near a jump at 0) to the bisection."""
    nodes = np.asarray(nodes, dtype=float)
    n = len(nodes)
    if n < 2:
        return np.array([1, 1, 0], dtype=np.int64)
    nb = max(1, per_node * n)
    last = n - 1
    x_first = nodes[0]
    span = nodes[last] - nodes[0]
    inv_h = nb / span
    inv_h2 = (nb * sub) / span
    big = _float_key(x_first - span)          # below every z a bucket can hold (z is clipped)
    top = _float_key(nodes[last] + span)

    def seg(z):
        return np.clip(np.searchsorted(nodes, z, side="right") - 1, 0, last - 1)

    def slots(starts_k, ends_k, ends_flags):
        """lo and 'one compare' of each slot [start, end] (float keys)."""
        z0, z1 = _key_float(starts_k), _key_float(ends_k)
        lo, hi = seg(z0), seg(z1)
        simple = (hi - lo <= 1) & (ends_k >= starts_k) & ~ends_flags
        for da, db in dead:
            simple &= ~((z0 <= db) & (z1 >= da))
        return lo, simple

    # level one: g[b] = the smallest float of bucket b (b >= 1)
    bs = np.arange(1, nb)
    g0 = x_first + bs / inv_h
    pad = 1e-6 * span / nb
    lo_k, hi_k = _float_key(g0 - pad), _float_key(g0 + pad)
    if (_bucket_of(_key_float(lo_k), x_first, inv_h, nb) >= bs).any() or \
            (_bucket_of(_key_float(hi_k), x_first, inv_h, nb) < bs).any():
        raise ValueError("curve_index: the bucket starts are not where they should be")
    gk = _first_key(lambda z: _bucket_of(z, x_first, inv_h, nb) >= bs, lo_k, hi_k)
    start = np.concatenate([[big], gk])
    end = np.concatenate([gk - 1, [top]])
    ends = np.zeros(nb, dtype=bool)
    ends[0] = ends[-1] = True
    lo1, simple1 = slots(start, end, ends)
    scanned = np.flatnonzero(~simple1)
    main = np.where(simple1, lo1, 0)
    main[scanned] = -(1 + np.arange(scanned.size))
    # level two: the scanned buckets' slots on the finer grid, clamped to each bucket's own slots
    second = np.empty((scanned.size, sub), dtype=np.int64)
    if scanned.size:
        b = np.repeat(scanned, sub - 1)
        k = np.tile(np.arange(1, sub), scanned.size)
        first_slot = b * sub

        def slot_of(z):
            fb = ((z - x_first) * inv_h2).astype(np.int64)
            return np.clip(fb, first_slot, first_slot + sub - 1) - first_slot

        sk = _first_key(lambda z: slot_of(z) >= k, start[b], end[b])
        sk = sk.reshape(scanned.size, sub - 1)
        s_start = np.concatenate([start[scanned, None], sk], axis=1)
        s_end = np.concatenate([sk - 1, end[scanned, None]], axis=1)
        s_ends = np.zeros_like(s_start, dtype=bool)
        s_ends[scanned == 0, 0] = True
        s_ends[scanned == nb - 1, -1] = True
        lo2, simple2 = slots(s_start.ravel(), s_end.ravel(), s_ends.ravel())
        second[:] = np.where(simple2, lo2, -(lo2 + 1)).reshape(scanned.size, sub)
    return np.concatenate([[nb, sub], main, second.ravel()]).astype(np.int64)


def curve_slopes(nodes: np.ndarray, values: np.ndarray) -> np.ndarray:
    """np.interp's slopes, (len-1,), plus a trailing 0."""
    out = np.zeros(len(nodes))
    if len(nodes) > 1:
        out[:-1] = (values[1:] - values[:-1]) / (nodes[1:] - nodes[:-1])
    return out


#: the cell counts the uniform curve resample tries, fewest first (16 bytes a cell: 64 KiB to 1 MiB,
#: within a core's L2)
UNIFORM_CELLS = (4096, 8192, 16384, 32768, 65536)
#: the resample is refused (the exact lookup kept) when more than this share of its cells is not covered
UNIFORM_MAX_UNCOVERED = 0.01
_EPS = float(np.finfo(float).eps)


def exact_curve(z, nodes, values, dead, no_fire):
    """The plain curve: np.interp(z, nodes, values), no_fire in the closed ``dead`` intervals (z as
    the lookup gets it: clipped to the universe)."""
    y = np.interp(z, nodes, values)
    for a, b in dead:
        y = np.where((z >= a) & (z <= b), no_fire, y)
    return y


def _uniform_cells(z, x_first, utab):
    """The resample's cell formula with numpy for z strictly between the end nodes: the float
    operations of _curve_value's, in order. (value, cell)."""
    ncell = utab.shape[0] - UNIFORM_HEAD
    t = (z - x_first) * utab[0, 0]
    k = np.minimum(t.astype(np.int64), ncell - 1)
    return utab[k + UNIFORM_HEAD, 0] + utab[k + UNIFORM_HEAD, 1] * (t - k), k


def uniform_curve(z, nodes, values, dead, no_fire, utab):
    """The uniform resample ``utab`` (of :func:`curve_uniform`) at z (clipped to the universe), with
    numpy: the float operations of the compiled lookup (_curve_value), so its values bit for bit;
    the exact curve in the cells the resample does not cover and between an end node and the
    universe's end."""
    z = np.asarray(z, dtype=float)
    x_first = nodes[0]
    inside = (z > x_first) & (z < utab[0, 1])
    y, _ = _uniform_cells(np.where(inside, z, x_first), x_first, utab)
    y = np.where(inside, y, np.where(z >= utab[2, 0], utab[2, 1], np.where(z <= utab[1, 0], utab[1, 1], np.nan)))
    exact = y != y
    if exact.any():
        y = np.where(exact, exact_curve(z, nodes, values, dead, no_fire), y)
    return y


def curve_uniform(nodes, values, dead, no_fire, universe, tolerance: float, cells=UNIFORM_CELLS):
    """An optional uniform resample of the piecewise-linear curve np.interp(., nodes, values) (with
    no_fire in the closed ``dead`` intervals, inputs clipped to ``universe``) for the compiled
    lookup: ``(utab, info)``, or ``(None, info)`` when it is refused (info['refused'] says why)
    and the exact lookup stays.

    Layout: row 0 (inv_w = N / span, last node), row 1 (universe low, curve there), row 2
    (universe high, curve there), then the N equal cells over [nodes[0], nodes[-1]], cell k its
    exact value at its left edge and its rise to the right edge (NaN value: not covered). The
    lookup is t = (z - nodes[0]) inv_w, k = int(t), value + rise (t - k); at the universe's ends
    the stored values; in an uncovered cell and between an end node and the universe's end the
    exact lookup.

    Its added deviation is measured exactly: within a cell both the resample and the curve are
    linear between the curve's nodes and the cell's edges, so their largest difference is at one
    of those points; every node, every edge and the floats beside each edge are evaluated with
    the lookup's own float operations (a cluster of adjacent-float nodes, as a mom / som / lom
    jump is tabulated, is a run of such nodes, so both sides of a jump are evaluated). A rounding
    allowance (8 eps of the values and of the largest slope times the span) covers the floats
    in between.

    Policy: a cell whose measured deviation exceeds ``tolerance`` (absolute, > 0), or that
    touches a dead interval (within one cell), is not covered: the lookup takes the exact lookup
    there, so jumps and dead intervals are exact. The first N of ``cells`` (fewest first) that
    covers all but UNIFORM_MAX_UNCOVERED of its cells is kept; if none does, the resample is
    refused. info: cells, uncovered (cells), added (the largest deviation over the covered
    cells plus the rounding allowance: what the resample adds to the table's own bound),
    rounding (that allowance), tolerance."""
    nodes = np.asarray(nodes, dtype=float)
    values = np.asarray(values, dtype=float)
    info = {"tolerance": float(tolerance)}
    if not (tolerance > 0.0) or len(nodes) < 2 or not np.isfinite(values).all():
        info["refused"] = "no positive tolerance" if not (tolerance > 0.0) else "not a finite curve of two nodes"
        return None, info
    x_first, x_last = nodes[0], nodes[-1]
    u_lo, u_hi = float(universe[0]), float(universe[1])
    span = x_last - x_first
    slopes = curve_slopes(nodes, values)[:-1]
    ends = exact_curve(np.array([u_lo, u_hi]), nodes, values, dead, no_fire)
    last_reason = ""
    for ncell in cells:
        inv_w = ncell / span
        edges = x_first + np.arange(ncell + 1) / inv_w
        edges[-1] = x_last
        g = np.interp(edges, nodes, values)
        utab = np.empty((ncell + UNIFORM_HEAD, 2))
        utab[0] = (inv_w, x_last)
        utab[1] = (u_lo, ends[0])
        utab[2] = (u_hi, ends[1])
        utab[UNIFORM_HEAD:, 0] = g[:-1]
        utab[UNIFORM_HEAD:, 1] = g[1:] - g[:-1]
        probes = np.concatenate([nodes, edges, np.nextafter(edges, -np.inf), np.nextafter(edges, np.inf)])
        probes = probes[(probes > max(x_first, u_lo)) & (probes < min(x_last, u_hi))]
        fast, k = _uniform_cells(probes, x_first, utab)
        dev = np.abs(fast - np.interp(probes, nodes, values))
        cell_dev = np.zeros(ncell)
        np.maximum.at(cell_dev, k, dev)
        uncovered = cell_dev > tolerance
        for a, b in dead:
            if b < x_first or a > x_last:
                continue                      # beyond the nodes: the ends' values hold it
            ka = int(np.clip(np.floor((max(a, x_first) - x_first) * inv_w) - 1, 0, ncell - 1))
            kb = int(np.clip(np.floor((min(b, x_last) - x_first) * inv_w) + 1, 0, ncell - 1))
            uncovered[ka:kb + 1] = True
        share = uncovered.mean()
        if share > UNIFORM_MAX_UNCOVERED:
            last_reason = f"{ncell} cells leave {share:.1%} uncovered (at most {UNIFORM_MAX_UNCOVERED:.0%})"
            continue
        covered = ~uncovered[k]
        seg = np.clip(np.searchsorted(nodes, probes[covered], side="right") - 1, 0, len(nodes) - 2)
        steep = max(float(np.abs(utab[UNIFORM_HEAD:, 1][~uncovered]).max(initial=0.0)) * inv_w,
                    float(np.abs(slopes[seg]).max(initial=0.0)))
        rounding = 8 * _EPS * (2 * float(np.abs(values).max()) + steep * (max(abs(x_first), abs(x_last)) + span))
        utab[UNIFORM_HEAD:, 0][uncovered] = np.nan
        info.update(cells=ncell, uncovered=int(uncovered.sum()), rounding=rounding,
                    added=float(cell_dev[~uncovered].max(initial=0.0)) + rounding)
        return np.ascontiguousarray(utab), info
    info["refused"] = last_reason
    return None, info

