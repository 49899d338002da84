"""Building an evaluator: a one-input system's control curve as a table, and the measured bound
of what the evaluator answers from.

`build` tabulates each output of a one-input system (`sample_table`) when the evaluator starts
from a table, measures the table against skfuzzy (`deviation.measure`) and, for ``auto``, keeps
it only when its bound is within TABLE_BOUND of the output range, else measures the exact path;
a system of several inputs (or one refused a table) is the exact path, measured. Should the
exact path miss skfuzzy's own sample (`deviation.ExactPathDisagrees`), the build is redone with
skfuzzy at every node and probe.

A table's nodes start uniform, hold every critical point of the input (bounds, breakpoints,
crossings of two terms and the points beside each), the bends of its memberships
(`input_kinks`) and of its cut sets (`cut_bends`), and are bisected wherever linear
interpolation misses the reference at an interval's midpoint by more than the tolerance
(`probes.table_tolerance`), down to adjacent floats: a jump of mom/som/lom is located exactly.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .deviation import PROGRESS_CHUNK, ExactPathDisagrees, Oracle, measure
from .exact import frozen
from .probes import SKFUZZY_SAMPLE, critical_points, probe_points, table_tolerance
from .spec import FuzzySystemSpec

GAP_NUDGE = 1e-9               # of the span: how close to a no-fire point the table samples
MAX_EVALUATIONS = 30_000       # skfuzzy evaluations spent on one output's table at most
MAX_ROUNDS = 64                # bisection rounds (enough to reach adjacent floats from 1/1024 of a span)
MAX_KINKS = 4096               # bend points a table takes as nodes, per kind (input_kinks, cut_bends), at most
TABLE_BOUND = 2e-3             # of the output range: auto keeps a table only if its bound is within this


class Built(NamedTuple):
    """What a build gives the evaluator: its tables ({output: (nodes, values, no-fire
    intervals)}, empty for the exact path), their Deviation, build_info, the evaluation path
    it answers by ('table' or 'exact') and what its reference values came from."""
    table: dict
    deviation: object
    info: dict
    path: str
    build_with: str


def _build_bar(spec: FuzzySystemSpec, upper: int):
    from ..progress import bar
    name = Path(spec.source).name if spec.source else spec.name
    # total: an upper bound of the evaluations, set once (what is not needed is counted done)
    return bar(total=upper, desc=f"building evaluator for {name} (once, then cached)", unit=" evals",
               upper_bound=True, measured_after=PROGRESS_CHUNK, leave=True, dynamic_ncols=True)


def build(ev, held_out: int, progress: bool = False) -> Built:
    """Build the evaluator `ev` (its `spec`, `exact`, `requested` and starting `path`,
    `tolerance`, `build_with`, `answering_from`) from the exact path; should its skfuzzy sample
    disagree, once more from skfuzzy itself (the plain per-node path), with a note on stderr and
    in build_info."""
    try:
        return _build(ev, held_out, progress, ev.build_with)
    except ExactPathDisagrees as e:
        print(f"note: {e}; building the evaluator with skfuzzy at every node instead (slow)", file=sys.stderr)
        built = _build(ev, held_out, progress, "skfuzzy")
        built.info["exact_path_refused"] = str(e)
        return built


def _build(ev, held_out: int, progress: bool, build_with: str) -> Built:
    spec = ev.spec
    path = ev.path
    info: dict = {"build_with": build_with}
    table: dict = {}
    probes = probe_points(spec, held_out)
    n_probe = sum(len(next(iter(p.values()))) for p in probes.values())
    n_out = len(spec.outputs)
    # progress: a tqdm bar on stderr counting evaluations (exact or skfuzzy), shown only when the
    # evaluator is built, not loaded. Its total, set once, is an upper bound (every table's
    # evaluation budget, the measurement, and a second measurement should the table be
    # refused); budget the work turns out not to need is counted done: the bar only moves forward.
    bar = None
    if progress:
        upper = n_probe * n_out + (SKFUZZY_SAMPLE * n_out if build_with == "exact" else 0)
        if path == "table":
            upper += n_out * MAX_EVALUATIONS + (n_probe * n_out if ev.requested == "auto" else 0)
        bar = _build_bar(spec, upper)
    oracle = Oracle(ev.exact, build_with, bar)
    try:
        if path == "table":
            floors = {}
            for o in spec.outputs:
                table[o.name], floors[o.name] = sample_table(ev.exact, o, info, oracle, ev.tolerance)
            if any(t is None for t in table.values()):
                if ev.requested != "auto":
                    raise ValueError("the table path needs some rule to fire at two or more input values")
                path, table = "exact", {}
                info["table_refused"] = "a rule fires at fewer than two input values: nothing to tabulate"
                deviation = measure(ev.answering_from(None), probes, info, oracle)
            else:
                # asked for a table: measured, never refused
                deviation = measure(ev.answering_from(table), probes, info, oracle, floors)
                if ev.requested == "auto" and deviation.bound_worst_rel > TABLE_BOUND:
                    info["table_refused"] = (f"the table's deviation bound {deviation.bound_worst_rel:.3g} of "
                                             f"the range exceeds {TABLE_BOUND:g}: the exact path is used")
                    path, table = "exact", {}
                    deviation = measure(ev.answering_from(None), probes, info, oracle)
        else:
            deviation = measure(ev.answering_from(None), probes, info, oracle)
    finally:
        if bar is not None:
            if bar.total > bar.n:
                bar.update(bar.total - bar.n)   # any budget left unspent
            bar.close()
    info["path"] = path
    return Built(table, deviation, info, path, build_with)


def input_kinks(v) -> np.ndarray:
    """The points of an input's universe grid where some term's sampled membership bends (its
    second difference is not zero to rounding): skfuzzy fuzzifies by linear interpolation of the
    sampled memberships, so a control curve is smooth between them and has a kink at each. At
    most MAX_KINKS of them; where there are more (a fine grid under a curved term), each kink is
    a small bend, and none is returned."""
    g = v.grid
    bent = np.zeros(len(g), dtype=bool)
    for t in v.terms:
        m = t.membership(g)
        d2 = np.abs(m[:-2] - 2.0 * m[1:-1] + m[2:])
        bent[1:-1] |= d2 > 1e-12 * max(1.0, float(np.max(np.abs(m))) if m.size else 1.0)
    k = np.flatnonzero(bent)
    return g[k] if len(k) <= MAX_KINKS else np.zeros(0)


def dead_intervals(spec: FuzzySystemSpec, output) -> list[tuple[float, float]]:
    """The closed intervals of a one-input system's input where no rule of `output` fires."""
    from .rulefile import coverage
    return [g.intervals[spec.inputs[0].name] for g in coverage(spec) if g.output == output.name]


def sample_table(exact, o, info: dict, oracle: Oracle, tolerance: float):
    """(table, floor): output o's control curve (nodes, values, no-fire intervals) by the
    reference `oracle`, on nodes that start uniform, hold every critical point of the input
    (bounds, breakpoints, crossings of two terms, and points just beside each), and are bisected
    wherever linear interpolation misses the reference at an interval's midpoint by more than
    the tolerance, down to adjacent floats: a jump (mom, som, lom switch from one term's plateau
    to another's) is then located exactly, with no float in between. The floor is what the
    table is known to guarantee (the least bound its measurement may claim). The table is None
    where a rule fires at fewer than two nodes (nothing to tabulate)."""
    spec = exact.spec
    inp = spec.inputs[0]
    lo, hi = inp.universe
    span = hi - lo
    dead = dead_intervals(spec, o)

    def is_dead(xs):
        m = np.zeros(np.shape(xs), dtype=bool)
        for a, b in dead:
            m |= (xs >= a) & (xs <= b)
        return m

    nodes = np.union1d(np.union1d(np.linspace(lo, hi, 1025), critical_points(inp)), input_kinks(inp))
    for a, b in dead:  # sample just outside each gap: the one-sided limits
        nodes = np.union1d(nodes, [a - GAP_NUDGE * span, b + GAP_NUDGE * span,
                                   np.nextafter(a, -np.inf), np.nextafter(b, np.inf)])
    nodes = nodes[(nodes >= lo) & (nodes <= hi) & ~is_dead(nodes)]
    bends = cut_bends(exact, o, nodes, info)
    if bends.size:
        nodes = np.union1d(nodes, bends[(bends >= lo) & (bends <= hi) & ~is_dead(bends)])
    fired = exact.fired({inp.name: nodes})[o.name]
    nodes = nodes[fired]
    if len(nodes) < 2:
        return None, 0.0         # a rule fires at fewer than two nodes: nothing to tabulate

    def f(xs):
        return oracle.values(o, {inp.name: xs})

    values = f(nodes)
    tol = table_tolerance(o.defuzzify, tolerance) * exact.ranges[o.name]
    evaluated = len(nodes)
    rounds = 0
    active = np.ones(len(nodes) - 1, dtype=bool)
    misses = [0.0, 0.0]          # the largest misses of the last two rounds' failed intervals
    unresolved = False
    while True:
        mids = 0.5 * (nodes[:-1] + nodes[1:])
        # an interval whose midpoint lies in a gap straddles it: never interpolated across;
        # adjacent floats have no midpoint
        cand = active & ~is_dead(mids) & (mids > nodes[:-1]) & (mids < nodes[1:])
        idx = np.flatnonzero(cand)
        if not idx.size:
            break
        room = MAX_EVALUATIONS - evaluated
        if room <= 0 or rounds >= MAX_ROUNDS:
            unresolved = True
            break
        if len(idx) > room:
            unresolved = True
            idx = idx[:room]
        xm = mids[idx]
        ym = f(xm)
        evaluated += len(xm)
        miss = np.abs(ym - 0.5 * (values[idx] + values[idx + 1]))
        bad = miss > tol
        misses = [misses[1], float(miss[bad].max()) if bad.any() else 0.0]
        # every evaluated midpoint joins the table; only the halves of intervals that
        # missed are tested again
        order = np.argsort(np.r_[nodes, xm], kind="stable")
        nodes = np.r_[nodes, xm][order]
        values = np.r_[values, ym][order]
        missed = xm[bad]
        active = np.isin(nodes[:-1], missed) | np.isin(nodes[1:], missed)
        rounds += 1
        if unresolved:
            break
    # what the table is known to guarantee: the bisection test everywhere it was passed;
    # where the budget ran out first, the misses of the intervals left untested
    floor = tol
    tie = rounding_tie_step(exact, o, nodes)
    if tie:
        # skfuzzy's own value flickers at isolated inputs (see rounding_tie_step): no
        # table can follow it, so the claim holds only with that step added
        floor = tol + tie
        info.setdefault("rounding_tie_step", {})[o.name] = tie / exact.ranges[o.name]
    if unresolved:
        floor = max(floor, *misses)
        info.setdefault("table_unresolved_miss", {})[o.name] = max(misses) / exact.ranges[o.name]
    oracle.skip(MAX_EVALUATIONS - evaluated)
    info.setdefault("table_points", {})[o.name] = int(len(nodes))
    key = "skfuzzy_evaluations" if oracle.build_with == "skfuzzy" else "exact_evaluations"
    info[key] = info.get(key, 0) + evaluated
    info["bisection_rounds"] = max(rounds, info.get("bisection_rounds", 0))
    if unresolved:
        info.setdefault("table_budget_spent", []).append(o.name)
    return (frozen(nodes), frozen(values), tuple(tuple(map(float, d)) for d in dead)), floor


def cut_bends(exact, o, nodes: np.ndarray, info: dict) -> np.ndarray:
    """The inputs between the given nodes where skfuzzy's control curve bends because its
    aggregated set changes form: where a term's cut level c_t(x) passes the sampled
    membership value of some term at some point of the output's grid (a clipped set's
    corner moves past a grid point, or two clipped sets trade places there), or where two
    cut levels cross. Between such points (and the input kinks of `input_kinks`) the curve
    is smooth, so the bisection's midpoint test means what it says; across one, a midpoint
    can pass while the interval misses by ten times the tolerance (a dense check found
    such intervals: tests/fuzz/generated_breakers). Each is located by bisection on the
    exact cut levels (no skfuzzy evaluation), to adjacent floats. Crossings are found where
    a cut level is monotone between two nodes (the other nodes are dense enough for that);
    at most MAX_KINKS in all: where there are more (a fine output grid), each is a small
    bend, and none is returned (build_info['cut_bends_skipped'] counts them)."""
    name = exact.spec.inputs[0].name
    grid, mfs, _ = exact.sets[o.name]
    if len(nodes) < 2 or not mfs.size:
        return np.zeros(0)
    c = exact.cuts({name: nodes})[0][o.name]                               # (n, T)
    n_t = c.shape[1]
    levels = np.unique(mfs[(mfs > 0.0) & (mfs < 1.0)])
    lo_c, hi_c = np.minimum(c[:-1], c[1:]), np.maximum(c[:-1], c[1:])      # (n - 1, T)
    first = np.searchsorted(levels, lo_c, side="right")
    # levels strictly between the cut levels at two nodes (none where the cut is flat, as
    # on a plateau that sits exactly at a level: there the count would come out -1)
    count = np.maximum(np.searchsorted(levels, hi_c, side="left") - first, 0)
    pairs = [(t, u) for t in range(n_t) for u in range(t + 1, n_t)]
    cross = {(t, u): np.flatnonzero((c[:-1, t] - c[:-1, u]) * (c[1:, t] - c[1:, u]) < 0.0) for t, u in pairs}
    total = int(count.sum()) + sum(len(v) for v in cross.values())
    if total == 0:
        return np.zeros(0)
    if total > MAX_KINKS:
        info.setdefault("cut_bends_skipped", {})[o.name] = total
        return np.zeros(0)
    # one row per crossing: interval i, term t, other term u (-1: a level), level
    i_k, t_k = np.nonzero(count)
    reps = count[i_k, t_k]
    iv = np.repeat(i_k, reps)
    tv = np.repeat(t_k, reps)
    offs = np.arange(reps.sum()) - np.repeat(np.cumsum(reps) - reps, reps)
    lv = levels[np.repeat(first[i_k, t_k], reps) + offs]
    uv = np.full(len(iv), -1)
    for (t, u), idx in cross.items():
        iv = np.r_[iv, idx]
        tv = np.r_[tv, np.full(len(idx), t)]
        uv = np.r_[uv, np.full(len(idx), u)]
        lv = np.r_[lv, np.zeros(len(idx))]
    rows = np.arange(len(iv))

    def g(x):
        cx = exact.cuts({name: x})[0][o.name]
        other = np.where(uv >= 0, cx[rows, np.maximum(uv, 0)], lv)
        return cx[rows, tv] - other

    left, right = nodes[iv].astype(float), nodes[iv + 1].astype(float)
    g_left = g(left)
    for _ in range(MAX_ROUNDS * 2):
        mid = 0.5 * (left + right)
        open_ = (mid > left) & (mid < right)
        if not open_.any():
            break
        same = np.sign(g(mid)) == np.sign(g_left)
        left = np.where(open_ & same, mid, left)
        right = np.where(open_ & ~same, mid, right)
    info.setdefault("cut_bends", {})[o.name] = len(iv)
    return np.unique(np.r_[left, right])


def rounding_tie_step(exact, o, nodes: np.ndarray) -> float:
    """The largest output grid step where skfuzzy's mom, som, lom or bisector value is
    decided by a rounding tie at some table node, else 0.

    Where the top of the aggregated set is a term's cut level c below that term's peak,
    skfuzzy inserts the points where the sampled membership crosses c; their membership,
    min(c, interp(crossing)), is c or falls an ulp short of it depending on the input's
    rounding, while the grid point beside them holds exactly c. So whether a crossing
    point is one of the maxima (mom, som, lom: picked by exact equality), or whether its
    segment counts as a rectangle or as a nearly flat slope (bisector's case distinction,
    whose formula then loses its digits), changes from one float input to the next: at
    isolated inputs skfuzzy's value moves to within the grid interval holding the
    crossing. A dense check found such isolated inputs (tests/fuzz/generated_breakers:
    stress1_36_lom, 58 of 200,001 inputs, 0.099 of the range on an 11-point output)."""
    if o.defuzzify == "centroid" or exact.pointwise:
        return 0.0          # the pointwise path computes its maxima exactly: no rounding tie
    grid, mfs, _ = exact.sets[o.name]
    if not mfs.size:
        return 0.0
    cuts = exact.cuts({exact.spec.inputs[0].name: nodes})[0][o.name]      # (n, T)
    peak = mfs.max(axis=1)                                                # (T,)
    level = np.minimum(cuts, peak[None, :])
    top = level.max(axis=1, keepdims=True)
    tied = (cuts > 0.0) & (cuts < peak[None, :]) & (level >= top * (1.0 - 1e-12))
    return float(np.max(np.diff(grid))) if tied.any() else 0.0
