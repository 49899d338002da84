"""The antecedent half of Mamdani inference, vectorised and exact with respect to skfuzzy.

skfuzzy fuzzifies an input by linear interpolation of each term's sampled membership
array (`interp_membership`), combines terms with the rule's and/or functions, multiplies
by the consequent's weight and accumulates several rules on one term with `np.fmax`.
`Prepared` does the same on whole numpy arrays at once. It holds only read-only arrays,
so one instance can be shared by any number of threads.
"""
from __future__ import annotations

import numpy as np

from .membership import SHAPES
from .operators import S_NORMS, T_NORMS
from .spec import And, Expr, FuzzySystemSpec, Is, Not, Or


def probsum(a, b):
    """Probabilistic sum a + b - ab (the 'or' dual of product)."""
    return np.asarray(a) + np.asarray(b) - np.asarray(a) * np.asarray(b)


AND_FUNCS = {"min": np.fmin, "product": np.multiply}
OR_FUNCS = {"max": np.fmax, "probsum": probsum}


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


class Prepared:
    """Sampled universes and membership arrays of a spec, ready for array evaluation."""

    def __init__(self, spec: FuzzySystemSpec):
        self.spec = spec
        self.grids = {v.name: _frozen(v.grid) for v in spec.inputs + spec.outputs}
        self.mfs = {(v.name, t.label): _frozen(t.membership(self.grids[v.name]))
                    for v in spec.inputs + spec.outputs for t in v.terms if t.shape in SHAPES}
        # skfuzzy's functions where skfuzzy has the operator; fuzzy.operators' for the others
        self.and_func = AND_FUNCS.get(spec.and_op) or T_NORMS[spec.and_op].compute
        self.or_func = OR_FUNCS.get(spec.or_op) or S_NORMS[spec.or_op].compute

    def __setstate__(self, state):
        # numpy unpickles arrays writeable: keep them read-only in the receiving process too
        self.__dict__.update(state)
        for a in list(self.grids.values()) + list(self.mfs.values()):
            a.setflags(write=False)

    # -- inputs ---------------------------------------------------------------
    def fuzzify(self, variable: str, x: np.ndarray, term: str) -> np.ndarray:
        """Membership of (already clipped) crisp x in a term, as skfuzzy interp_membership."""
        return np.interp(x, self.grids[variable], self.mfs[(variable, term)], left=0.0, right=0.0)

    def expression(self, e: Expr, x: dict, cache: dict) -> np.ndarray:
        if isinstance(e, Is):
            key = (e.variable, e.term)
            if key not in cache:
                cache[key] = self.fuzzify(e.variable, x[e.variable], e.term)
            m = cache[key]
            return 1.0 - m if e.negated else m
        if isinstance(e, Not):
            return 1.0 - self.expression(e.operand, x, cache)
        if isinstance(e, And):
            return self.and_func(self.expression(e.left, x, cache), self.expression(e.right, x, cache))
        if isinstance(e, Or):
            return self.or_func(self.expression(e.left, x, cache), self.expression(e.right, x, cache))
        raise TypeError(e)  # pragma: no cover

    def rule_strengths(self, x: dict) -> list[np.ndarray]:
        """Firing strength of every rule (before weights), each broadcast to the input shape."""
        cache: dict = {}
        shape = np.broadcast_shapes(*(np.shape(v) for v in x.values()))
        return [np.broadcast_to(self.expression(r.antecedent, x, cache), shape) for r in self.spec.rules]

    def activations(self, x: dict, strengths: list[np.ndarray] | None = None) -> dict:
        """Cut level of every consequent term that some rule names: {(output, term): array}."""
        if strengths is None:
            strengths = self.rule_strengths(x)
        out: dict = {}
        for rule, s in zip(self.spec.rules, strengths):
            for c in rule.consequents:
                value = s * rule.weight
                key = (c.variable, c.term)
                out[key] = value if key not in out else np.fmax(value, out[key])
        return out

    def fired(self, activations: dict, output: str) -> np.ndarray:
        """True where at least one term of `output` has a cut level above zero."""
        levels = [a for (var, _), a in activations.items() if var == output]
        return np.any(np.stack(levels) > 0.0, axis=0)


# --- the consequent half: skfuzzy's aggregation and defuzzification, vectorised -----------
#
# skfuzzy (ControlSystemSimulation, CrispValueCalculator.find_memberships) does, per input
# point and output: for every term some rule names, with cut level c, it adds to the
# output's universe the points where the term's sampled membership crosses c
# (`_interp_universe_fast`: the intervals where `mf >= c` changes, or `mf > 0` when c == 0,
# linearly interpolated); the aggregated set is max(0, max_t min(c_t, interp(mf_t))) on the
# union of the universe and those points (np.union1d: sorted, no duplicates); the crisp value
# is skfuzzy.defuzz on that set. Three versions do exactly that for many points at once:
# `consequent_values` (compiled, `defuzz_numba`: what the evaluator and its builds use),
# `consequent_values_numpy` (its numpy twin: the universe's grid part is shared, the inserted
# points are scattered into it; used where numba should not be loaded, as a cache entry's
# check) and `consequent_values_plain`, the literal per-point version with skfuzzy's own
# functions, which the tests compare both with.

def consequent_values(grid, mfs, cuts, defuzzify: str) -> np.ndarray:
    """skfuzzy's crisp output for each row of cuts (n, T) >= 0, T the named terms with sampled
    memberships mfs (T, L) on skfuzzy's universe grid (L,): the compiled version."""
    from .defuzz_numba import consequent_values as compiled
    return compiled(grid, mfs, cuts, defuzzify)


def _crossings(grid, mfs, cuts):
    """(row, x) of every point skfuzzy inserts: cuts (n, T) on terms mfs (T, L) over grid (L,)."""
    rows_all, xs_all = [], []
    g0, g1 = grid[:-1], grid[1:]
    for t in range(mfs.shape[0]):
        m = mfs[t]
        y = cuts[:, t]
        b = np.where(y[:, None] > 0.0, m[None, :] >= y[:, None], m[None, :] > 0.0)
        rows, idx = np.nonzero(b[:, 1:] != b[:, :-1])
        if rows.size:
            yr = y[rows]
            # skfuzzy's formula, in its order of operations
            xs = g0[idx] + (yr - m[idx]) * (g1[idx] - g0[idx]) / (m[idx + 1] - m[idx])
            rows_all.append(rows)
            xs_all.append(xs)
    if not rows_all:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    return np.concatenate(rows_all), np.concatenate(xs_all)


def consequent_values_numpy(grid, mfs, cuts, defuzzify: str) -> np.ndarray:
    """skfuzzy's crisp output for each row of cuts (n, T) >= 0, T the named terms with sampled
    memberships mfs (T, L) on grid (L,), every row with some cut > 0. grid may be a slice of
    the universe outside which every term with a cut > 0 is zero."""
    n, L = cuts.shape[0], grid.shape[0]
    agg = np.maximum(np.minimum(cuts[:, :, None], mfs[None]).max(axis=1), 0.0)      # (n, L)
    rows, xs = _crossings(grid, mfs, cuts)
    # inside the grid's range, not on a grid point, once per row (np.union1d)
    j = np.searchsorted(grid, xs, side="left")
    keep = (xs > grid[0]) & (xs < grid[-1])
    keep &= ~((j < L) & (grid[np.minimum(j, L - 1)] == xs))
    rows, xs, j = rows[keep], xs[keep], j[keep]
    order = np.lexsort((xs, rows))
    rows, xs, j = rows[order], xs[order], j[order]
    if rows.size:
        dup = np.r_[False, (rows[1:] == rows[:-1]) & (xs[1:] == xs[:-1])]
        rows, xs, j = rows[~dup], xs[~dup], j[~dup]
    counts = np.bincount(rows, minlength=n)
    width = L + (int(counts.max()) if rows.size else 0)
    X = np.full((n, width), grid[-1])
    Y = np.zeros((n, width))
    # a grid point i moves right by the number of inserted points before it (insertion index <= i)
    before = np.zeros((n, L + 1), dtype=np.int64)
    np.add.at(before, (rows, j), 1)
    shift = np.cumsum(before, axis=1)[:, :L]
    pos = np.arange(L)[None, :] + shift
    r_idx = np.repeat(np.arange(n), L).reshape(n, L)
    X[r_idx, pos] = grid[None, :]
    Y[r_idx, pos] = agg
    if rows.size:
        start = np.r_[0, np.cumsum(counts)[:-1]]
        rank = np.arange(rows.size) - start[rows]
        vals = np.zeros(rows.size)
        for t in range(mfs.shape[0]):
            vals = np.maximum(vals, np.minimum(cuts[rows, t], np.interp(xs, grid, mfs[t], left=0.0, right=0.0)))
        X[rows, j + rank] = xs
        Y[rows, j + rank] = vals
    return defuzzify_skfuzzy(X, Y, defuzzify)


def defuzzify_skfuzzy(X, Y, defuzzify: str) -> np.ndarray:
    """skfuzzy.defuzz row by row, with its case distinctions (rectangle, triangles, trapezoid,
    skipped zero segments) and its left-to-right sums. Rows may end in padding: points
    repeating the last x with membership 0 (zero width: skipped, as skfuzzy skips them)."""
    if defuzzify in ("mom", "som", "lom"):
        top = Y.max(axis=1, keepdims=True)
        at = Y == top
        if defuzzify == "mom":
            return (X * at).sum(axis=1) / at.sum(axis=1)
        if defuzzify == "som":
            return np.where(at, X, np.inf).min(axis=1)
        return np.where(at, X, -np.inf).max(axis=1)
    x1, x2, y1, y2 = X[:, :-1], X[:, 1:], Y[:, :-1], Y[:, 1:]
    dx = x2 - x1
    skip = ((y1 == 0.0) & (y2 == 0.0)) | (x1 == x2)
    rect = y1 == y2
    up = (y1 == 0.0) & (y2 != 0.0)
    down = (y2 == 0.0) & (y1 != 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        area = np.where(rect, dx * y1, np.where(up, 0.5 * dx * y2, np.where(down, 0.5 * dx * y1,
                                                                           0.5 * dx * (y1 + y2))))
        area = np.where(skip, 0.0, area)
        if defuzzify == "centroid":
            moment = np.where(rect, 0.5 * (x1 + x2), np.where(
                up, 2.0 / 3.0 * dx + x1, np.where(
                    down, 1.0 / 3.0 * dx + x1, (2.0 / 3.0 * dx * (y2 + 0.5 * y1)) / (y1 + y2) + x1)))
            ma = np.where(skip, 0.0, moment * area)
            total = np.cumsum(area, axis=1)[:, -1]
            return np.cumsum(ma, axis=1)[:, -1] / np.fmax(total, np.finfo(float).eps)
        if defuzzify != "bisector":
            raise ValueError(f"unknown defuzzifier {defuzzify!r}")
        run = np.cumsum(area, axis=1)
        total = run[:, -1]
        accum = np.where(skip, 0.0, run)          # skfuzzy leaves a skipped segment's entry at 0
        half = total / 2.0
        i = np.argmax(accum >= half[:, None], axis=1)
        rows = np.arange(X.shape[0])
        sub = half - np.where(i > 0, accum[rows, np.maximum(i - 1, 0)], 0.0)
        a1, a2, b1, b2 = x1[rows, i], x2[rows, i], y1[rows, i], y2[rows, i]
        w = a2 - a1
        m = (b2 - b1) / np.where(w != 0, w, 1.0)
        u_rect = sub / b1 + a1
        u_up = a1 + np.sqrt(2.0 * sub * w / b2)
        u_down = a2 - np.sqrt(w * w - (2.0 * sub * w / b1))
        u_gen = a1 - (b1 - np.sqrt(b1 * b1 + 2.0 * m * sub)) / m
        return np.where(b1 == b2, u_rect, np.where((b1 == 0.0) & (b2 != 0.0), u_up,
                                                     np.where((b2 == 0.0) & (b1 != 0.0), u_down, u_gen)))


def consequent_values_plain(grid, mfs, cuts, defuzzify: str) -> np.ndarray:
    """The literal version of `consequent_values` and `consequent_values_numpy`: skfuzzy's own
    functions, one point at a time."""
    import skfuzzy as fuzz
    from skfuzzy.fuzzymath.fuzzy_ops import _interp_universe_fast
    out = np.empty(cuts.shape[0])
    for r, row in enumerate(cuts):
        new = []
        for t, c in enumerate(row):
            new.extend(_interp_universe_fast(grid, mfs[t], c).tolist())
        universe = np.union1d(grid, new)
        mf = np.zeros_like(universe)
        for t, c in enumerate(row):
            np.maximum(mf, np.minimum(c, fuzz.interp_membership(grid, mfs[t], universe)), mf)
        out[r] = fuzz.defuzz(universe, mf, defuzzify)
    return out
