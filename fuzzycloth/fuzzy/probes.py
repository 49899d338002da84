"""What the evaluator and its grid tables measure their deviation from skfuzzy with: the probe
points (`probe_points`: where an evaluation can be worst, `critical_points`, and seeded random
and held-out points), the record of the measurement (`Deviation`) and the refinement tests of
a table (`table_tolerance`). fuzzycloth.fuzzy.tables builds an evaluator's tables and
fuzzycloth.fuzzy.deviation measures them; fuzzycloth.fuzzy.grid
tabulates two inputs and is measured the same way."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .inference import Prepared, consequent_values_numpy
from .spec import FuzzySystemSpec

DEFAULT_TOLERANCE = 2.5e-7      # of the output range, per bisection test
MAX_CRITICAL = 1400            # critical points of one input (bounds, breakpoints, crossings, beside each)
STAIR_TOLERANCE = 5e-4         # of the output range: the bisection test of mom, som and lom tables
BISECTOR_TOLERANCE = 2e-5      # of the output range: the bisection test of bisector tables
SKFUZZY_SAMPLE = 48            # probe points per output evaluated by skfuzzy itself at every exact build
SAMPLE_KIND = "skfuzzy sample"  # the kind of probe those points are, in Deviation.probes


@dataclass(frozen=True)
class Deviation:
    """Largest |evaluator - skfuzzy| over a held-out set, per output."""
    max_abs: dict              # output -> float
    max_rel: dict              # output -> max_abs / output range
    worst_input: dict          # output -> {input: value} where it happened
    points: int                # probe points compared (where some rule fires), all kinds
    path: str                  # the evaluator's path measured: 'table', 'exact' or 'grid'
    worst_kind: dict = dataclasses.field(default_factory=dict)   # output -> where the worst was found
    probes: dict = dataclasses.field(default_factory=dict)       # kind of probe -> how many points
    bound: dict = dataclasses.field(default_factory=dict)        # output -> the claimed bound (abs)
    bound_rel: dict = dataclasses.field(default_factory=dict)    # output -> bound / output range
    sampling_rel: dict = dataclasses.field(default_factory=dict)  # output -> `input_sampling` / output range

    # kinds of probe: "critical" (universe bounds, term breakpoints, crossings of two terms and
    # points just beside each, in every combination for several inputs), "random" (seeded,
    # uniform) and "held-out" (another seed; it confirms the claim made from the others)

    # The claim: BOUND_MARGIN x the largest deviation found at the critical and random probes,
    # at least BOUND_FLOOR of the range (float rounding); the held-out probes confirm it when
    # none of them exceeds it, else the bound is raised to BOUND_MARGIN x theirs (and
    # build_info["held_out_confirms"] says it was not confirmed).

    @property
    def method(self) -> str:
        """The old spelling of `path`."""
        return self.path

    @property
    def worst_rel(self) -> float:
        return max(self.max_rel.values())

    @property
    def bound_worst_rel(self) -> float:
        return max(self.bound_rel.values()) if self.bound_rel else self.worst_rel

    def describe(self, reference: str = "skfuzzy") -> str:
        """The measurement in words; `reference`: what the evaluator was measured against."""
        parts = [f"{o}: {self.max_abs[o]:.3g} ({self.max_rel[o]:.3g} of range; claimed bound "
                 f"{self.bound_rel.get(o, self.max_rel[o]):.3g} of range)" for o in self.max_abs]
        kinds = " + ".join(f"{n} {k}" for k, n in self.probes.items()) or f"{self.points}"
        how = ("; skfuzzy's own values at the sample, elsewhere the exact path's, which matched them there"
               if SAMPLE_KIND in self.probes else "")
        text = (f"max |evaluator - {reference}| over {kinds} inputs ({self.path}; bounds, breakpoints and "
                f"crossings included{how}): " + ", ".join(parts))
        if self.sampling_rel:
            text += ("; input terms are sampled on their universe's points for skfuzzy, which moves the output "
                     "from the exact terms' by up to " + ", ".join(f"{o}: {r:.3g}" for o, r in self.sampling_rel.items())
                     + " of range at the critical and random probes (add it to the bound for the exact semantics)")
        return text


def table_tolerance(defuzzify: str, tolerance: float) -> float:
    """The bisection test of a table, as a fraction of the output range. mom, som and lom are
    staircases (skfuzzy's maxima are grid points, picked by exact equality): steps below
    STAIR_TOLERANCE are not chased, larger jumps are located to adjacent floats."""
    from .defuzzifiers import DEFUZZIFIERS
    # a weighted average or sum (Sugeno, Tsukamoto) is as smooth as its rules' strengths
    test = DEFUZZIFIERS[defuzzify].table_test if defuzzify in DEFUZZIFIERS else "smooth"
    if test == "smooth":
        return tolerance
    return max(tolerance, BISECTOR_TOLERANCE if test == "bisector" else STAIR_TOLERANCE)


def _beside(p: np.ndarray, span: float) -> np.ndarray:
    """p and points just either side of each: the adjacent floats, and 1e-9 and 1e-6 of the span."""
    out = [p, np.nextafter(p, -np.inf), np.nextafter(p, np.inf)]
    for d in (1e-9, 1e-6):
        out += [p - d * span, p + d * span]
    return np.concatenate(out)


def critical_points(v) -> np.ndarray:
    """Where an input's evaluation can be worst: its universe bounds (every clipped input lands
    there), every term's breakpoints and centre, every crossing of two terms (on the sampled
    memberships, as skfuzzy interpolates them), each with the points just either side; inside
    the universe, at most MAX_CRITICAL (evenly thinned beyond)."""
    from .membership import SHAPES
    lo, hi = v.universe
    span = hi - lo
    pts = [lo, hi]
    for t in v.terms:
        if t.shape not in SHAPES:
            continue                # a Function term: no breakpoints known (its crossings are found below)
        shape = SHAPES[t.shape]
        pts += list((shape.breakpoints or (lambda _: []))(t.params))
        if shape.centre is not None:
            pts.append(shape.centre(t.params))
    g = v.grid
    mfs = [t.membership(g) for t in v.terms]
    for a in range(len(mfs)):
        for b in range(a + 1, len(mfs)):
            d = mfs[a] - mfs[b]
            i = np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[:64]
            pts += list(g[i] + d[i] * (g[i + 1] - g[i]) / (d[i] - d[i + 1]))
    base = np.unique(np.clip(np.asarray(pts, dtype=float), lo, hi))
    if len(base) > MAX_CRITICAL // 7:
        base = base[np.linspace(0, len(base) - 1, MAX_CRITICAL // 7).round().astype(int)]
    out = _beside(base, span)
    return np.unique(out[(out >= lo) & (out <= hi)])


def probe_points(spec: FuzzySystemSpec, held_out: int) -> dict:
    """{kind: {input: array}} of the points the deviation is measured at (see Deviation)."""
    names = spec.input_names
    crit = {v.name: critical_points(v) for v in spec.inputs}
    rng = np.random.default_rng(20261214)
    cap = max(2 * held_out, 64)
    total = float(np.prod([float(len(c)) for c in crit.values()]))
    if total <= cap:
        mesh = np.meshgrid(*(crit[n] for n in names), indexing="ij")
        critical = {n: m.ravel() for n, m in zip(names, mesh)}
    else:
        # each input's critical points, the others at random or at their bounds; and the corners
        parts = {n: [] for n in names}
        per = max(1, cap // len(names))
        for v in spec.inputs:
            c = crit[v.name]
            c = c[np.linspace(0, len(c) - 1, min(len(c), per)).round().astype(int)]
            for w in spec.inputs:
                if w.name == v.name:
                    parts[w.name].append(c)
                else:
                    r = rng.uniform(*w.universe, len(c))
                    r[::3] = w.universe[0]
                    r[1::3] = w.universe[1]
                    parts[w.name].append(r)
        corners = np.meshgrid(*(np.asarray(w.universe, dtype=float) for w in spec.inputs), indexing="ij")
        for n, m in zip(names, corners):
            parts[n].append(m.ravel())
        critical = {n: np.concatenate(parts[n]) for n in names}
    random = {v.name: rng.uniform(*v.universe, held_out) for v in spec.inputs}
    rng2 = np.random.default_rng(20261215)
    held = {v.name: rng2.uniform(*v.universe, held_out) for v in spec.inputs}
    return {"critical": critical, "random": random, "held-out": held}


class ExactInputs(Prepared):
    """`inference.Prepared` with each input term's exact membership at the crisp input in place
    of skfuzzy's interpolation of its sampled one (0 outside the universe, as skfuzzy's)."""

    def fuzzify(self, variable, x, term):
        v = self.spec.variable(variable)
        with np.errstate(all="ignore"):
            m = v.term(term).membership(x)
        return np.where((x >= v.universe[0]) & (x <= v.universe[1]), m, 0.0)


def outputs_of(prep: Prepared, x: dict, values=None) -> dict:
    """{output: crisp values} at the (clipped) inputs x from the input memberships of `prep`
    (`Prepared`: skfuzzy's sampled ones; `ExactInputs`: the exact ones), the output side as
    skfuzzy computes it; no_fire (NaN without one) where no rule fires. `values`: the consequent
    half (inference.consequent_values, compiled, or its numpy twin, the default, which loads no
    numba: `check` uses it)."""
    values = values or consequent_values_numpy
    spec = prep.spec
    acts = prep.activations(x)
    n = len(next(iter(x.values())))
    out = {}
    for o in spec.outputs:
        labels = [t.label for t in o.terms if (o.name, t.label) in acts]
        y = np.full(n, np.nan if o.no_fire is None else o.no_fire)
        if labels:
            grid, mfs = prep.grids[o.name], np.stack([prep.mfs[(o.name, t)] for t in labels])
            cuts = np.stack([np.broadcast_to(acts[(o.name, t)], (n,)) for t in labels], axis=1)
            rows = np.flatnonzero((cuts > 0).any(axis=1) & (mfs.max(axis=1) > 0).any())
            for s in range(0, len(rows), 512):
                r = rows[s:s + 512]
                y[r] = values(grid, mfs, cuts[r], o.defuzzify)
        out[o.name] = y
    return out


def input_sampling(spec: FuzzySystemSpec, probes: dict, kinds=("critical", "random")) -> dict:
    """output -> the largest |output from the exact input memberships - output from skfuzzy's
    sampled ones| over the probe points (`outputs_of`; where one fires a rule and the other does
    not, the difference from no_fire, or the whole range without one): what sampling the input
    terms on the universe costs against the terms' exact semantics. (Measured in every build: the
    compiled consequent half, skfuzzy's arithmetic bit for bit; its numpy twin took 1.8 s of the
    paper design's 2.1 s build.)"""
    from .inference import consequent_values
    x = {n: np.concatenate([np.clip(probes[k][n], *spec.variable(n).universe) for k in kinds if k in probes])
         for n in spec.input_names}
    sampled = outputs_of(Prepared(spec), x, consequent_values)
    exact = outputs_of(ExactInputs(spec), x, consequent_values)
    out = {}
    for o in spec.outputs:
        d = np.abs(sampled[o.name] - exact[o.name])
        d = np.where(np.isnan(sampled[o.name]) != np.isnan(exact[o.name]), o.universe[1] - o.universe[0], d)
        out[o.name] = float(np.nanmax(d)) if np.isfinite(d).any() else 0.0
    return out
