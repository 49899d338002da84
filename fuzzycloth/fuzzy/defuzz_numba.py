"""skfuzzy's aggregation and defuzzification of one consequent, compiled with numba.

For each row of cut levels this does, in skfuzzy's order of operations, what skfuzzy's
`CrispValueCalculator` does for one input point (`find_memberships`, then `defuzz`): the
points where each named term's sampled membership crosses its cut (`_interp_universe_fast`,
`mf > 0` for a cut of 0), their union with the output's universe (`np.union1d`: sorted, no
duplicates), the aggregated set max(0, max_t min(c_t, interp(mf_t))) on it (`np.interp`'s
formula, zero outside the universe), and `skfuzzy.defuzz`: centroid and bisector with their
case distinctions and left-to-right sums, mom as `np.mean` (numpy's pairwise summation), som
and lom. `inference.consequent_values_plain` calls skfuzzy's own functions for the same
thing and `inference.consequent_values_numpy` is its numpy twin; tests compare all three.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .defuzzifiers import DEFUZZIFIERS

DEFUZZIFIER_CODES = {n: d.code for n, d in DEFUZZIFIERS.items()}   # the registry's numbers of the defuzzifiers
EPS = float(np.finfo(float).eps)


@njit(cache=True, error_model="numpy")
def _block_sum(a, lo, n):
    """numpy's pairwise summation of a[lo:lo + n] for n <= 128: one block."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True, error_model="numpy")
def _pairwise_sum(a, n):
    """What np.add.reduce gives for a[:n] (contiguous): numpy sums it in buffers of 8192
    elements, left to right, each by pairwise summation (`_pairwise_block`)."""
    res = _pairwise_block(a, 0, min(n, 8192))
    for lo in range(8192, n, 8192):
        res += _pairwise_block(a, lo, min(n - lo, 8192))
    return res


@njit(cache=True, error_model="numpy")
def _pairwise_block(a, start, n):
    """numpy's pairwise summation of a[start:start + n]: blocks of at most 128, halves of a
    multiple of 8 above that, left + right. Written with an explicit stack (numba's cache
    cannot hold a recursive function)."""
    los = np.empty(64, dtype=np.int64)
    ns = np.empty(64, dtype=np.int64)
    state = np.empty(64, dtype=np.int64)
    left = np.empty(64)
    los[0], ns[0], state[0] = start, n, 0
    sp = 1
    ret = 0.0
    while sp:
        top = sp - 1
        lo, m = los[top], ns[top]
        if m <= 128:
            ret = _block_sum(a, lo, m)
            sp -= 1
            continue
        half = m // 2
        half -= half % 8
        if state[top] == 0:            # first the left half
            state[top] = 1
            los[sp], ns[sp], state[sp] = lo, half, 0
            sp += 1
        elif state[top] == 1:          # then the right half
            left[top] = ret
            state[top] = 2
            los[sp], ns[sp], state[sp] = lo + half, m - half, 0
            sp += 1
        else:
            ret = left[top] + ret
            sp -= 1
    return ret


@njit(cache=True, error_model="numpy")
def _fmax_eps(v):
    """np.fmax(v, eps): eps where v is smaller or NaN."""
    return v if v >= EPS else EPS


@njit(cache=True, error_model="numpy")
def _defuzz(x, y, nu, defuzzify, scratch):
    """skfuzzy.defuzz(x[:nu], y[:nu], defuzzify)."""
    if defuzzify >= 2:
        top = y[0]
        for i in range(1, nu):
            if y[i] > top:
                top = y[i]
        k = 0
        for i in range(nu):
            if y[i] == top:
                scratch[k] = x[i]
                k += 1
        if defuzzify == 2:
            return _pairwise_sum(scratch, k) / k
        best = scratch[0]
        for i in range(1, k):
            if (defuzzify == 3 and scratch[i] < best) or (defuzzify == 4 and scratch[i] > best):
                best = scratch[i]
        return best
    if nu == 1:
        return x[0] * y[0] / _fmax_eps(y[0]) if defuzzify == 0 else x[0]
    sum_moment_area = 0.0
    sum_area = 0.0
    for i in range(1, nu):
        x1, x2, y1, y2 = x[i - 1], x[i], y[i - 1], y[i]
        scratch[i - 1] = 0.0                 # bisector's accum_area: 0 where a segment is skipped
        if not ((y1 == y2 and y2 == 0.0) or x1 == x2):
            if y1 == y2:                     # rectangle
                moment = 0.5 * (x1 + x2)
                area = (x2 - x1) * y1
            elif y1 == 0.0 and y2 != 0.0:    # triangle, height y2
                moment = 2.0 / 3.0 * (x2 - x1) + x1
                area = 0.5 * (x2 - x1) * y2
            elif y2 == 0.0 and y1 != 0.0:    # triangle, height y1
                moment = 1.0 / 3.0 * (x2 - x1) + x1
                area = 0.5 * (x2 - x1) * y1
            else:
                moment = (2.0 / 3.0 * (x2 - x1) * (y2 + 0.5 * y1)) / (y1 + y2) + x1
                area = 0.5 * (x2 - x1) * (y1 + y2)
            sum_moment_area += moment * area
            sum_area += area
            scratch[i - 1] = sum_area
    if defuzzify == 0:
        return sum_moment_area / _fmax_eps(sum_area)
    half = sum_area / 2.0
    index = 0
    for i in range(nu - 1):
        if scratch[i] >= half:
            index = i
            break
    subarea = 0.0 if index == 0 else scratch[index - 1]
    x1, x2, y1, y2 = x[index], x[index + 1], y[index], y[index + 1]
    subarea = half - subarea
    w = x2 - x1
    if y1 == y2:
        return subarea / y1 + x1
    if y1 == 0.0 and y2 != 0.0:
        return x1 + np.sqrt(2.0 * subarea * w / y2)
    if y2 == 0.0 and y1 != 0.0:
        return x2 - np.sqrt(w * w - (2.0 * subarea * w / y1))
    m = (y2 - y1) / w
    return x1 - (y1 - np.sqrt(y1 * y1 + 2.0 * m * subarea)) / m


@njit(cache=True, error_model="numpy")
def _interp(grid, m, j, v):
    """np.interp(v, grid, m, left=0, right=0) for v with grid[j] < v < grid[j + 1]
    (j = -1: left of the grid, j = len - 1: right of it)."""
    if j < 0 or j >= grid.shape[0] - 1:
        return 0.0
    slope = (m[j + 1] - m[j]) / (grid[j + 1] - grid[j])
    res = slope * (v - grid[j]) + m[j]
    if res != res:
        res = slope * (v - grid[j + 1]) + m[j + 1]
        if res != res and m[j] == m[j + 1]:
            res = m[j]
    return res


@njit(cache=True, error_model="numpy")
def _crossings(grid, m, c, lo, hi, new, k):
    """skfuzzy's `_interp_universe_fast(grid, m, c)` appended to new[k:]: where `m >= c` (for
    c == 0, `m > 0`) changes between grid[i] and grid[i + 1], for i in lo..hi - 1 (outside,
    it does not change). Returns the new count."""
    prev = m[lo] > 0.0 if c == 0.0 else m[lo] >= c
    for i in range(lo, hi):
        cur = m[i + 1] > 0.0 if c == 0.0 else m[i + 1] >= c
        if cur != prev:
            new[k] = grid[i] + (c - m[i]) * (grid[i + 1] - grid[i]) / (m[i + 1] - m[i])
            k += 1
        prev = cur
    return k


@njit(cache=True, error_model="numpy")
def consequent_kernel(grid, mfs, cuts, defuzzify, out):
    """out[r] = skfuzzy's crisp value for the cut levels cuts[r] (T,) of the terms mfs (T, L)
    sampled on grid (L,), for every row r (see the module's text)."""
    n, n_terms = cuts.shape
    L = grid.shape[0]
    new = np.empty(max(1, n_terms * (L - 1)))
    ux = np.empty(L + new.shape[0])
    uy = np.empty(L + new.shape[0])
    uj = np.empty(L + new.shape[0], dtype=np.int64)    # grid index; -2 - j: inserted after grid[j]
    scratch = np.empty(L + new.shape[0])
    # each term's support (grid indices where m > 0, widened by one) bounds where its cut can
    # be crossed; a cut of 0 is crossed at the support's ends: the same for every row
    lo = np.zeros(n_terms, dtype=np.int64)
    hi = np.zeros(n_terms, dtype=np.int64)
    zero = np.empty(max(1, n_terms * (L - 1)))
    zero_at = np.zeros(n_terms + 1, dtype=np.int64)
    for t in range(n_terms):
        first, last = L, -1
        for i in range(L):
            if mfs[t, i] > 0.0:
                if first == L:
                    first = i
                last = i
        lo[t] = max(first - 1, 0) if last >= 0 else 0
        hi[t] = min(last + 1, L - 1) if last >= 0 else 0
        zero_at[t + 1] = _crossings(grid, mfs[t], 0.0, 0, L - 1, zero, zero_at[t])
    active = np.empty(n_terms, dtype=np.int64)
    for r in range(n):
        k = 0
        n_active = 0
        for t in range(n_terms):
            c = cuts[r, t]
            if c == 0.0:
                for q in range(zero_at[t], zero_at[t + 1]):
                    new[k] = zero[q]
                    k += 1
            else:
                active[n_active] = t
                n_active += 1
                k = _crossings(grid, mfs[t], c, lo[t], hi[t], new, k)
        s = np.sort(new[:k])
        # np.union1d(grid, s): merged, equal values kept once
        nu, gi, si = 0, 0, 0
        while gi < L or si < k:
            if si >= k or (gi < L and grid[gi] <= s[si]):
                v, j = grid[gi], gi
                gi += 1
            else:
                v, j = s[si], -2 - (gi - 1)
                si += 1
            if nu and ux[nu - 1] == v:
                continue
            ux[nu] = v
            uj[nu] = j
            nu += 1
        for p in range(nu):
            j = uj[p]
            level = 0.0
            for a in range(n_active):    # a cut of 0: min(0, membership) adds nothing to max(0, ...)
                t = active[a]
                mu = mfs[t, j] if j >= 0 else _interp(grid, mfs[t], -2 - j, ux[p])
                v = min(cuts[r, t], mu)
                if v > level:
                    level = v
            uy[p] = level
        out[r] = _defuzz(ux, uy, nu, defuzzify, scratch)


def consequent_values(grid, mfs, cuts, defuzzify: str) -> np.ndarray:
    """skfuzzy's crisp output for each row of cuts (n, T) >= 0 (see `consequent_kernel`)."""
    grid = np.ascontiguousarray(grid, dtype=float)
    mfs = np.ascontiguousarray(mfs, dtype=float).reshape(-1, len(grid))
    cuts = np.ascontiguousarray(cuts, dtype=float).reshape(-1, mfs.shape[0])
    out = np.empty(cuts.shape[0])
    if cuts.shape[0]:
        consequent_kernel(grid, mfs, cuts, DEFUZZIFIER_CODES[defuzzify], out)
    return out
