"""A fuzzy system evaluated at crisp inputs with memberships computed exactly there.

Each input term's shape function is applied to the input values themselves (not interpolated
from a sampled universe); rule strengths combine them with the system's and/or/not operators,
times the rule weights. Then, per output:

- Mamdani: each rule's term is cut by its strength with the implication (`min` clips,
  `product` scales) and the rules' sets are joined with the aggregation s-norm. The output
  terms are sampled on the output's `points` and linearly interpolated between them (as skfuzzy
  holds them); the set is evaluated on those points and, for clipping, on every point where a
  term crosses its cut (where the clipped set bends). The defuzzifier integrates that
  piecewise-linear set exactly, with no floor on its area: a rule firing at 1e-80 alone still
  gives its term's centroid (skfuzzy divides by max(area, 2.2e-16)).
- Sugeno: each output term's value (`constant` [c], `linear` [c1..cn, c0]) at the inputs,
  weighted by its activation (the activations of rules naming the same term joined with the
  aggregation, as fuzzylite does); `wtaver` is the weighted average, `wtsum` the weighted sum.
- Tsukamoto: as Sugeno, each term's value being the x where its monotonic membership equals
  its activation (`operators.TSUKAMOTO_INVERSES`).

Where no rule of an output fires, the output's `no_fire` value (NaN when it is NaN or not
given). `evaluate` is the fast, vectorised version; `evaluate_plain` the obvious one, one
point and one rule at a time; the tests hold one against the other.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .defuzzifiers import DEFUZZIFIERS
from .operators import S_NORMS, T_NORMS, TSUKAMOTO_INVERSES, sugeno_value
from .membership import HEDGES, hedged
from .spec import FUNCTION, And, Expr, FuzzySystemSpec, Is, Not, Or, Variable

MAMDANI_DEFUZZIFIERS = tuple(DEFUZZIFIERS)
BLOCK_CELLS = 4_000_000      # floats of one block of Mamdani sets (rows x output points x rules)


def _no_fire(o: Variable) -> float:
    return float(o.no_fire) if o.no_fire is not None else math.nan


def difference(a, b) -> np.ndarray:
    """|a - b|, 0 rather than NaN where both sides are the same infinity (fuzzylite's Tsukamoto
    value where a sigmoid's activation is 1) or both NaN (a rule firing at 5e-324, whose set's area
    underflows to 0); NaN where only one side is."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.where((np.isinf(a) & (a == b)) | (np.isnan(a) & np.isnan(b)), 0.0, np.abs(a - b))


# --- antecedents -----------------------------------------------------------------------------
def _membership(spec: FuzzySystemSpec, variable: str, term: str, x) -> np.ndarray:
    t = spec.variable(variable).term(term)
    a = np.asarray(x, dtype=float)
    with np.errstate(all="ignore"):   # skfuzzy's functions take 1-d arrays: a grid (rules plot) is flattened
        return np.asarray(t.membership(a.reshape(-1)), dtype=float).reshape(a.shape)


def strength(spec: FuzzySystemSpec, e: Expr, x: dict, cache: dict | None = None, ops: tuple | None = None,
             so_far: dict | None = None) -> np.ndarray:
    """The truth of an antecedent at the crisp inputs x (arrays), memberships exact at x, with the
    and/or of `ops` (its rule block's; default the system's). An output named in a condition
    (fuzzylite's chained systems) has, for a term, the degree its rules so far gave that term
    (`so_far`, {(output, term): degree}; 0 where none did), the atom's hedges applied to it."""
    cache = {} if cache is None else cache
    and_op, or_op = (spec.and_op, spec.or_op) if ops is None else ops[:2]
    and_f, or_f = T_NORMS[and_op].compute, S_NORMS[or_op].compute
    if isinstance(e, Is):
        if so_far is not None and e.variable in spec.output_names:
            m = _output_degree(e, so_far)
        else:
            key = (e.variable, e.term)
            if key not in cache:
                cache[key] = _membership(spec, e.variable, e.term, x[e.variable])
            m = cache[key]
        return 1.0 - m if e.negated else m
    if isinstance(e, Not):
        return 1.0 - strength(spec, e.operand, x, cache, ops, so_far)
    if isinstance(e, And):
        return and_f(strength(spec, e.left, x, cache, ops, so_far), strength(spec, e.right, x, cache, ops, so_far))
    if isinstance(e, Or):
        return or_f(strength(spec, e.left, x, cache, ops, so_far), strength(spec, e.right, x, cache, ops, so_far))
    raise TypeError(e)  # pragma: no cover


def _output_degree(e: Is, so_far: dict):
    """fuzzylite's Aggregated.activation_degree: the degree of the term so far, hedges applied."""
    if e.hedges and e.hedges[-1] == "any":
        return hedged(np.float64(1.0), e.hedges[:-1])
    m = so_far.get((e.variable, e.base if e.hedges else e.term), np.float64(0.0))
    return hedged(np.asarray(m, dtype=float), e.hedges) if e.hedges else m


def conclusions(spec: FuzzySystemSpec, x: dict) -> list[list[np.ndarray]]:
    """Per rule, per conclusion, the degree it gives its term (see `_fire`)."""
    return [ds for _, ds in _fire(spec, x)]


def _fire(spec: FuzzySystemSpec, x: dict) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """Per rule, (strength times weight, [the degree each conclusion gives its term]): the rule's strength (its block's
    operators) times its weight, the conclusion's hedges applied (fuzzylite's Consequent.modify),
    broadcast to the inputs' shape. Rules are taken in order, so a condition naming an output sees
    the degrees of the rules before it joined with that output's aggregation (fuzzylite's order)."""
    shape = np.broadcast_shapes(*(np.shape(v) for v in x.values()))
    cache: dict = {}
    so_far: dict | None = {} if spec.chained else None
    out = []
    for r in spec.rules:
        a = np.broadcast_to(strength(spec, r.antecedent, x, cache, spec.operators(r), so_far) * r.weight,
                            shape).astype(float)
        degrees = []
        d = a
        for k, c in enumerate(r.consequents):
            # fuzzylite's Consequent.modify hedges the degree it carries on to the next conclusion
            # too: `then y is very A and z is B` gives B the degree very(a), as its .fld outputs say
            h = r.conclusion_hedges(k)
            d = np.asarray(hedged(d, h), dtype=float) if h else d
            degrees.append(d)
            if so_far is not None:
                key = (c.variable, c.term)
                agg = S_NORMS[spec.output_aggregation(spec.variable(c.variable))].compute
                so_far[key] = d if key not in so_far else np.asarray(agg(so_far[key], d), dtype=float)
        out.append((a, degrees))
    return out


def activations(spec: FuzzySystemSpec, x: dict) -> list[np.ndarray]:
    """Every rule's strength times its weight, broadcast to the inputs' shape."""
    return [a for a, _ in _fire(spec, x)]


def _term_weights(spec: FuzzySystemSpec, o: Variable, degrees: list) -> dict:
    """{term label: activation}: the degrees the rules give each term of o, joined with o's
    aggregation (fuzzylite's grouped terms)."""
    agg = S_NORMS[spec.output_aggregation(o)].compute
    out: dict = {}
    for rule, ds in zip(spec.rules, degrees):
        for c, a in zip(rule.consequents, ds):
            if c.variable == o.name:
                out[c.term] = a if c.term not in out else np.asarray(agg(out[c.term], a), dtype=float)
    return out


def fired(spec: FuzzySystemSpec, x: dict) -> dict:
    """{output: bool array}: where some rule concluding on it gives its term a degree above 0."""
    degrees = conclusions(spec, x)
    shape = np.broadcast_shapes(*(np.shape(v) for v in x.values()))
    out = {}
    for o in spec.outputs:
        mine = [d > 0.0 for r, ds in zip(spec.rules, degrees) for c, d in zip(r.consequents, ds) if c.variable == o.name]
        out[o.name] = np.any(mine, axis=0) if mine else np.zeros(shape, dtype=bool)
    return out


# --- the fast version ------------------------------------------------------------------------
def evaluate(spec: FuzzySystemSpec, inputs: dict, outputs: list[str] | None = None,
             previous: dict | None = None) -> dict:
    """{output: array} at the crisp inputs (arrays broadcast together), taken as given (the
    caller clips them to the universe when its policy says so). Outputs are computed in file
    order (a Takagi-Sugeno Function term reads the outputs before it). An output with
    lock-previous takes, where it is NaN, the value of the row before (rows in order, flattened),
    the first row's from `previous` ({output: value}, updated to the last row's: the state a
    caller carries from one block of rows to the next); without `previous`, each row alone."""
    x = {v.name: np.asarray(inputs[v.name], dtype=float) for v in spec.inputs}
    shape = np.broadcast_shapes(*(np.shape(v) for v in x.values()))
    degrees = conclusions(spec, x)
    xs = [np.broadcast_to(x[v.name], shape) for v in spec.inputs]
    out = {}
    for o in spec.outputs:
        locked = o.lock_previous and previous is not None
        mine = replace(o, no_fire=None) if locked else o      # NaN where no rule fires, then the row before
        if spec.output_kind(o) == "mamdani":
            y = _mamdani(spec, mine, degrees, shape)
        else:
            y = _weighted(spec, mine, _term_weights(spec, o, degrees), xs, shape, dict(x, **out))
        out[o.name] = _lock_previous(y, o, previous) if locked else y
    return {k: v for k, v in out.items() if outputs is None or k in outputs}


def _lock_previous(y: np.ndarray, o: Variable, previous: dict) -> np.ndarray:
    """fuzzylite's lock-previous over the rows in order: NaN takes the value before (the last
    row's of the previous call first), then the default where still NaN."""
    flat = np.array(y, dtype=float).reshape(-1)
    last = float(previous.get(o.name, math.nan))
    for i in range(flat.size):
        if math.isnan(flat[i]):
            flat[i] = last
        else:
            last = flat[i]
    if flat.size:
        previous[o.name] = flat[-1]
    flat = np.where(np.isnan(flat), _no_fire(o), flat)
    return flat.reshape(np.shape(y))


def _term_values(spec: FuzzySystemSpec, o: Variable, label: str, w: np.ndarray, xs: list,
                 values: dict | None = None) -> np.ndarray:
    t = o.term(label)
    if t.shape == FUNCTION:          # fuzzylite's Function: the inputs, the outputs so far, x = the activation
        from .formula import compiled
        return np.broadcast_to(compiled(t.formula, spec.formula_names(o)).evaluate(dict(values or {}, x=w)), w.shape)
    if spec.output_kind(o) == "sugeno":
        return np.broadcast_to(sugeno_value(t.shape, t.params, xs), w.shape)
    with np.errstate(all="ignore"):
        return np.asarray(TSUKAMOTO_INVERSES[t.shape](w, t.params), dtype=float)


def _weighted(spec, o: Variable, weights: dict, xs: list, shape, values: dict | None = None) -> np.ndarray:
    num = np.zeros(shape)
    den = np.zeros(shape)
    for label, w in weights.items():
        z = _term_values(spec, o, label, w, xs, values)
        num = num + np.where(w > 0.0, w * z, 0.0)
        den = den + w
    fired = den > 0.0
    with np.errstate(all="ignore"):
        y = num / den if o.defuzzify == "wtaver" else num
    return np.where(fired, y, _no_fire(o))


def _consequent_rules(spec, o: Variable, degrees):
    """(term index, degree, implication) of every conclusion on o."""
    labels = [t.label for t in o.terms]
    return [(labels.index(c.term), d, spec.operators(rule)[2]) for rule, ds in zip(spec.rules, degrees)
            for c, d in zip(rule.consequents, ds) if c.variable == o.name]


def _mamdani(spec, o: Variable, degrees, shape) -> np.ndarray:
    grid = o.grid
    mfs = np.stack([t.membership(grid) for t in o.terms])               # (T, L)
    pairs = _consequent_rules(spec, o, degrees)
    n = int(np.prod(shape)) if shape else 1
    if not pairs:
        return np.full(shape, _no_fire(o))
    cuts = np.stack([np.reshape(a, n) for _, a, _ in pairs], axis=1)    # (n, R)
    terms = np.array([t for t, _, _ in pairs])
    imps = np.array([imp for _, _, imp in pairs])
    y = np.full(n, np.nan)
    # rows grouped by which rules fire: a rule at 0 adds nothing (imp(0, m) = 0, s(a, 0) = a), and
    # outside the fired terms' support (plus a grid point each side) the set is 0
    groups, inverse = np.unique(cuts > 0.0, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    for g, active in enumerate(groups):
        if not active.any():
            continue                                    # no rule fires: no_fire
        nz = np.flatnonzero(mfs[terms[active]].max(axis=0) > 0.0)
        if not nz.size:
            continue
        lo, hi = max(nz[0] - 1, 0), min(nz[-1] + 2, grid.size)
        sub_grid, sub_mfs = grid[lo:hi], mfs[terms[active], lo:hi]
        members = np.flatnonzero(inverse == g)
        step = max(1, BLOCK_CELLS // (sub_grid.size * (1 + int(active.sum()))))
        for start in range(0, members.size, step):      # in blocks: memory stays near BLOCK_CELLS floats
            rows = members[start:start + step]
            c = cuts[np.ix_(rows, np.flatnonzero(active))]
            X = np.broadcast_to(sub_grid, (rows.size, sub_grid.size))
            live = imps[active]
            if (live == "min").any():                   # where a clipped term bends: it crosses its cut
                clip = np.flatnonzero(live == "min")
                r, xs = _cut_crossings(sub_grid, sub_mfs[clip], c[:, clip])
                X = _merge(sub_grid, r, xs, rows.size)
            y[rows] = defuzzify_sets(X, _aggregated(spec, o, sub_grid, sub_mfs, c, X, live), o.defuzzify)
    return np.where(np.isfinite(y), y, _no_fire(o)).reshape(shape)


def _cut_crossings(grid, mfs, cuts):
    """(row, x) of every point inside a grid interval where a sampled term (mfs (R, L), linear
    between the grid points) crosses its cut (cuts (n, R))."""
    rows_all, xs_all = [], []
    g0, g1 = grid[:-1], grid[1:]
    for r in range(mfs.shape[0]):
        m0, m1 = mfs[r, :-1], mfs[r, 1:]
        c = cuts[:, r:r + 1]
        hit = ((m0 - c) * (m1 - c) < 0.0) & (c > 0.0)
        rows, idx = np.nonzero(hit)
        if rows.size:
            cr = cuts[rows, r]
            xs = g0[idx] + (cr - m0[idx]) * (g1[idx] - g0[idx]) / (m1[idx] - m0[idx])
            rows_all.append(rows)
            xs_all.append(xs)
    if not rows_all:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    return np.concatenate(rows_all), np.concatenate(xs_all)


def _merge(grid, rows, xs, n) -> np.ndarray:
    """Each row: the grid and that row's crossing points, sorted, repeats and padding NaN at the end."""
    L = grid.size
    counts = np.bincount(rows, minlength=n) if rows.size else np.zeros(n, dtype=np.int64)
    width = L + int(counts.max(initial=0))
    X = np.full((n, width), np.nan)
    X[:, :L] = grid
    if rows.size:
        order = np.argsort(rows, kind="stable")
        rows, xs = rows[order], xs[order]
        start = np.r_[0, np.cumsum(counts)[:-1]]
        X[rows, L + np.arange(rows.size) - start[rows]] = xs
    X.sort(axis=1)
    dup = np.zeros_like(X, dtype=bool)
    dup[:, 1:] = X[:, 1:] == X[:, :-1]
    X[dup] = np.nan
    X.sort(axis=1)
    return X


def _aggregated(spec, o, grid, mfs, cuts, X, imps) -> np.ndarray:
    """The aggregated set at the points X (n, W): each rule's sampled term, interpolated at X,
    cut by its activation with its block's implication, the rules joined with o's aggregation."""
    agg = S_NORMS[spec.output_aggregation(o)].compute
    Y = None
    flat = X.reshape(-1)
    for r in range(mfs.shape[0]):
        m = np.interp(flat, grid, mfs[r]).reshape(X.shape)
        v = np.asarray(T_NORMS[imps[r]].compute(cuts[:, r:r + 1], m), dtype=float)
        # from 0, as fuzzylite's Aggregated.membership: s(0, v) = v for a membership in [0, 1]; a
        # Function term's values below 0 are then lifted to 0 by a max aggregation, as there
        Y = np.asarray(agg(np.zeros_like(v) if Y is None else Y, v), dtype=float)
    return np.where(np.isnan(X), np.nan, Y)


def defuzzify_sets(X, Y, defuzzify: str) -> np.ndarray:
    """Defuzzify each row of the piecewise-linear sets (X, Y) (NaN padding at the row ends),
    exactly, with no floor on the area: NaN where the set is zero everywhere."""
    valid = ~np.isnan(X)
    x1, x2 = X[:, :-1], X[:, 1:]
    y1, y2 = Y[:, :-1], Y[:, 1:]
    seg = valid[:, :-1] & valid[:, 1:]
    dx = np.where(seg, x2 - x1, 0.0)
    y1z, y2z = np.where(seg, y1, 0.0), np.where(seg, y2, 0.0)
    area = 0.5 * dx * (y1z + y2z)
    total = area.sum(axis=1)
    with np.errstate(all="ignore"):
        if defuzzify == "centroid":
            moment = dx * (np.where(seg, x1, 0.0) * (2 * y1z + y2z) + np.where(seg, x2, 0.0) * (y1z + 2 * y2z)) / 6.0
            out = moment.sum(axis=1) / total
        elif defuzzify == "bisector":
            run = np.cumsum(area, axis=1)
            half = 0.5 * total
            i = np.argmax(run >= half[:, None], axis=1)
            rows = np.arange(X.shape[0])
            before = np.where(i > 0, run[rows, np.maximum(i - 1, 0)], 0.0)
            out = _segment_at(x1[rows, i], dx[rows, i], y1z[rows, i], y2z[rows, i], half - before)
        else:
            Yv = np.where(valid, Y, -np.inf)
            top = Yv.max(axis=1, keepdims=True)
            at = valid & (Y == top)
            if defuzzify == "mom":
                out = np.where(at, X, 0.0).sum(axis=1) / at.sum(axis=1)
            elif defuzzify == "som":
                out = np.where(at, X, np.inf).min(axis=1)
            elif defuzzify == "lom":
                out = np.where(at, X, -np.inf).max(axis=1)
            else:
                raise ValueError(f"unknown defuzzifier {defuzzify!r}")
    return np.where(total > 0.0, out, np.nan)


def _segment_at(x1, w, y1, y2, a):
    """The u in [x1, x1 + w] where the area under the line from (x1, y1) to (x1 + w, y2) reaches a."""
    k = (y2 - y1) / np.where(w > 0, w, 1.0)
    with np.errstate(all="ignore"):
        disc = np.sqrt(np.maximum(y1 * y1 + 2.0 * k * a, 0.0))
        # t solves y1 t + k t^2 / 2 = a, written to stay accurate when k is small
        t = np.where(k == 0.0, a / np.where(y1 > 0, y1, 1.0), 2.0 * a / (y1 + disc))
    return x1 + np.clip(t, 0.0, w)


# --- the plain version -----------------------------------------------------------------------
def evaluate_plain(spec: FuzzySystemSpec, inputs: dict, previous: dict | None = None) -> dict:
    """The obvious version of `evaluate`: one point at a time, rule by rule, output by output,
    in Python floats where it can (`previous`: as `evaluate`'s)."""
    x = {v.name: np.asarray(inputs[v.name], dtype=float) for v in spec.inputs}
    shape = np.broadcast_shapes(*(np.shape(v) for v in x.values()))
    flat = {k: np.broadcast_to(v, shape).reshape(-1) for k, v in x.items()}
    n = int(np.prod(shape)) if shape else 1
    out = {o.name: np.empty(n) for o in spec.outputs}
    for i in range(n):
        point = {k: float(v[i]) for k, v in flat.items()}
        fired = _plain_rules(spec, point)
        for o in spec.outputs:
            locked = o.lock_previous and previous is not None
            y = _plain_point(spec, replace(o, no_fire=None) if locked else o, point, fired)
            if locked:
                if y != y:
                    y = previous.get(o.name, math.nan)
                previous[o.name] = y
                if y != y:
                    y = _no_fire(o)
            out[o.name][i] = y
            point[o.name] = y              # what a later output's Function term reads
    return {k: v.reshape(shape) for k, v in out.items()}


def _plain_truth(spec, e: Expr, point: dict, rule, so_far: dict) -> float:
    and_op, or_op, _ = spec.operators(rule)
    if isinstance(e, Is):
        if e.variable in spec.output_names:          # a chained system: the term's degree so far
            if e.hedges and e.hedges[-1] == "any":
                m = 1.0
                for h in reversed(e.hedges[:-1]):
                    m = float(HEDGES[h](np.float64(m)))
            else:
                m = so_far.get((e.variable, e.base if e.hedges else e.term), 0.0)
                for h in reversed(e.hedges):
                    m = float(HEDGES[h](np.float64(m)))
        else:
            m = float(spec.variable(e.variable).term(e.term).membership(np.array([point[e.variable]]))[0])
        return 1.0 - m if e.negated else m
    if isinstance(e, Not):
        return 1.0 - _plain_truth(spec, e.operand, point, rule, so_far)
    f = T_NORMS[and_op].compute if isinstance(e, And) else S_NORMS[or_op].compute
    return float(f(_plain_truth(spec, e.left, point, rule, so_far), _plain_truth(spec, e.right, point, rule, so_far)))


def _plain_rules(spec, point: dict) -> list:
    """(output, term, degree, implication) of every conclusion, rule by rule in order."""
    so_far: dict = {}
    out = []
    for rule in spec.rules:
        d = _plain_truth(spec, rule.antecedent, point, rule, so_far) * rule.weight
        for k, c in enumerate(rule.consequents):
            for h in reversed(rule.conclusion_hedges(k)):     # carried on to the next conclusions
                d = float(HEDGES[h](np.float64(d)))
            key = (c.variable, c.term)
            agg = S_NORMS[spec.output_aggregation(spec.variable(c.variable))].compute
            so_far[key] = d if key not in so_far else float(agg(so_far[key], d))
            out.append((c.variable, c.term, d, spec.operators(rule)[2]))
    return out


def _plain_point(spec, o: Variable, point: dict, conclusions: list) -> float:
    agg = S_NORMS[spec.output_aggregation(o)].compute
    kind = spec.output_kind(o)
    fired = [(o.term(term), d, imp) for name, term, d, imp in conclusions if name == o.name]
    if kind != "mamdani":
        grouped: dict = {}
        for term, a, _ in fired:
            grouped[term.label] = (term, a if term.label not in grouped else float(agg(grouped[term.label][1], a)))
        num = den = 0.0
        xs = [point[v.name] for v in spec.inputs]
        for term, w in grouped.values():
            if w > 0.0 and term.shape == FUNCTION:
                from .formula import parse
                names = spec.formula_names(o)
                z = float(parse(term.formula, names).evaluate({n: point[n] for n in names if n != "x"} | {"x": w}))
            elif w > 0.0:
                z = (float(sugeno_value(term.shape, term.params, xs)) if kind == "sugeno"
                     else float(TSUKAMOTO_INVERSES[term.shape](np.float64(w), term.params)))
            if w > 0.0:
                num += w * z
            den += w
        if den <= 0.0:
            return _no_fire(o)
        return num / den if o.defuzzify == "wtaver" else num
    grid = o.grid
    points = set(grid.tolist())
    # a conclusion fires only with a degree above 0, as in `evaluate` (its groups of firing rules): an
    # unbounded sum under a negation can give a negative degree, which adds nothing (no format but
    # this one writes a negated compound condition)
    sampled = [(term.membership(grid), a, imp) for term, a, imp in fired if a > 0.0]
    for m, a, imp in sampled:
        if imp == "min":                            # where a clipped term bends: it crosses its cut
            for j in range(len(grid) - 1):
                if a > 0.0 and (m[j] - a) * (m[j + 1] - a) < 0.0:
                    points.add(grid[j] + (a - m[j]) * (grid[j + 1] - grid[j]) / (m[j + 1] - m[j]))
    xs = sorted(points)
    ys = []
    for xv in xs:
        y = None
        for m, a, imp in sampled:
            v = float(T_NORMS[imp].compute(a, float(np.interp(xv, grid, m))))
            y = float(agg(0.0 if y is None else y, v))       # from 0, as fuzzylite
        ys.append(0.0 if y is None else y)
    value = _plain_defuzz(xs, ys, o.defuzzify)
    return _no_fire(o) if value is None else value


def _plain_defuzz(xs, ys, defuzzify):
    areas = [0.5 * (xs[i + 1] - xs[i]) * (ys[i] + ys[i + 1]) for i in range(len(xs) - 1)]
    total = sum(areas)
    if not total > 0.0:
        return None
    if defuzzify == "centroid":
        moment = 0.0
        for i in range(len(xs) - 1):   # a trapezoid's moment: the integral of x * y(x) over it
            a, b, ya, yb = xs[i], xs[i + 1], ys[i], ys[i + 1]
            moment += (b - a) * (a * (2 * ya + yb) + b * (ya + 2 * yb)) / 6.0
        return moment / total
    if defuzzify == "bisector":
        half, run = 0.5 * total, 0.0
        for i, area in enumerate(areas):
            if run + area >= half:
                return float(_segment_at(np.float64(xs[i]), np.float64(xs[i + 1] - xs[i]),
                                         np.float64(ys[i]), np.float64(ys[i + 1]), np.float64(half - run)))
            run += area
        return xs[-1]
    top = max(ys)
    at = [xv for xv, yv in zip(xs, ys) if yv == top]
    return {"mom": sum(at) / len(at), "som": min(at), "lom": max(at)}[defuzzify]


class ExactEvaluator:
    """The pointwise path with an `Evaluator`'s interface (`evaluate`, `spec`, `path`,
    `deviation`, `out_of_range`): the rule file's exact semantics, MATLAB's and fuzzylite's
    (memberships at the crisp input, the output sampled on its `points`, no area floor), for
    `rules eval --exact`. Inputs outside the universe are clipped or refused as the file says."""

    path = "pointwise (exact)"
    pointwise = True

    def __init__(self, spec: FuzzySystemSpec):
        self.spec = spec
        self.deviation = _ExactDeviation()
        # lock-previous (fuzzylite's): the rows evaluated so far, in order, are the state of the next
        self.previous: dict | None = {} if any(o.lock_previous for o in spec.outputs) else None
        if self.previous is not None:
            self.path = "pointwise (exact), rows in order (lock-previous)"

    @property
    def method(self) -> str:
        """The old spelling of `path`."""
        return self.path

    def out_of_range(self, name: str) -> str:
        return self.spec.variable(name).out_of_range

    def evaluate(self, inputs: dict) -> dict:
        from ..errors import RefusedInput
        x = {}
        for v in self.spec.inputs:
            a = np.asarray(inputs[v.name], dtype=float)
            if v.out_of_range == "error" and ((a < v.universe[0]) | (a > v.universe[1])).any():
                raise RefusedInput(f"'{v.name}' outside its universe [{v.universe[0]:g}, {v.universe[1]:g}]")
            x[v.name] = np.clip(a, *v.universe)
        with np.errstate(all="ignore"):
            return evaluate(self.spec, x, previous=self.previous)


class _ExactDeviation:
    def describe(self, reference: str = "") -> str:
        return ("the exact semantics (--exact): memberships at the input, each output sampled on its own "
                "points, no area floor; no table, so no deviation from them")
