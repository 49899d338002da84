"""How far an evaluator is from skfuzzy, measured where it can be worst, and the bound it claims.

`measure` compares an evaluator's answers (a table's, a grid's or the exact path's) with the
reference values of an `Oracle` at the probe points (`probes.probe_points`): skfuzzy itself
when building with skfuzzy; else the exact path (`exact.ExactPath`, skfuzzy's arithmetic
repeated), and then SKFUZZY_SAMPLE of the probes per output are also evaluated by skfuzzy's own
ControlSystemSimulation (`skfuzzy_sample`), where the exact path must match it to
EXACT_TOLERANCE of the range (else ExactPathDisagrees: the build is redone with skfuzzy).
The claim is BOUND_MARGIN times the largest deviation found, at least BOUND_FLOOR of the range,
confirmed on a held-out set.
"""
from __future__ import annotations

import numpy as np

from . import pointwise
from .probes import SAMPLE_KIND, SKFUZZY_SAMPLE, Deviation, input_sampling

BOUND_MARGIN = 2.0             # the claimed bound is this times the largest deviation measured
BOUND_FLOOR = 1e-12            # of the output range: the least bound claimed (float rounding)
# What a build evaluates a table's nodes and the probes' reference values with: "exact", the
# compiled exact path (inference.consequent_values, skfuzzy's arithmetic repeated), checked
# against skfuzzy's own ControlSystemSimulation at SKFUZZY_SAMPLE points per output at every
# build; or "skfuzzy", one ControlSystemSimulation evaluation per node and probe (the plain
# per-node path: slow, obviously skfuzzy's; tests compare the two, and a build whose sample
# finds the exact path off by more than EXACT_TOLERANCE falls back to it).
BUILD_SOURCES = ("exact", "skfuzzy")
EXACT_TOLERANCE = 1e-12        # of the output range: how far the exact path may be from skfuzzy there
PROGRESS_CHUNK = 128           # skfuzzy evaluations between two updates of a build's progress bar


class ExactPathDisagrees(Exception):
    """The exact path missed skfuzzy's own ControlSystemSimulation by more than EXACT_TOLERANCE."""


class Oracle:
    """The reference values a build and a measurement compare with: the exact path `exact`
    (fuzzy.exact.ExactPath), or skfuzzy's own ControlSystemSimulation when `build_with` is
    "skfuzzy", each evaluation counted on the progress bar `bar` (None: no bar)."""

    def __init__(self, exact, build_with: str = "exact", bar=None):
        self.exact = exact
        self.spec = exact.spec
        self.build_with = build_with
        self.bar = bar
        self._systems: dict = {}       # skfuzzy systems of one output each, when building with skfuzzy

    def values(self, o, xs: dict) -> np.ndarray:
        """Output o's reference values at the points xs (where some rule fires)."""
        if self.build_with == "skfuzzy":
            if o.name not in self._systems:
                from .compile import compile_spec
                self._systems[o.name] = compile_spec(self.spec, only_outputs=[o.name])
            return self.skfuzzy(self._systems[o.name], xs, o.name)
        n = len(next(iter(xs.values()))) if xs else 0
        y = self.exact.values(xs, outputs=[o.name])[o.name].reshape(n) if n else np.zeros(0)
        if self.bar is not None:
            self.bar.update(n)
        return y

    def skfuzzy(self, system, xs: dict, output: str) -> np.ndarray:
        """skfuzzy's output for the inputs xs, in chunks when a progress bar is shown (skfuzzy
        computes each input point on its own, so chunking does not change a value)."""
        bar = self.bar
        n = len(next(iter(xs.values()))) if xs else 0
        if bar is None or n <= PROGRESS_CHUNK:
            y = system.compute(xs)[output] if n else np.zeros(0)
            if bar is not None:
                bar.update(n)
            return np.asarray(y, dtype=float).reshape(n)
        parts = []
        for i in range(0, n, PROGRESS_CHUNK):
            parts.append(np.asarray(system.compute({k: v[i:i + PROGRESS_CHUNK] for k, v in xs.items()})[output],
                                    dtype=float).reshape(-1))
            bar.update(len(parts[-1]))
        return np.concatenate(parts)

    def skip(self, by: int) -> None:
        """Budgeted evaluations the build turned out not to need: counted done, so the bar's total
        is set once and it only moves forward."""
        if self.bar is not None and by > 0:
            self.bar.update(min(by, self.bar.total - self.bar.n))


def measure(ev, probes: dict, info: dict, oracle: Oracle, floors: dict | None = None) -> Deviation:
    """The largest |ev - skfuzzy| per output over the probe points: where it can be worst
    (bounds, breakpoints, crossings and points beside them, every combination for several
    inputs), seeded random points, and a held-out random set that confirms the claim
    (`info['held_out_confirms']`: it does when the held-out set finds no larger one). `ev` is
    an evaluator (its `evaluate`, `exact`, `path` and `spec`); `floors`: per output, the least
    bound it may claim (a table's bisection tolerance, its rounding tie step, its unresolved
    misses).

    The reference at every probe is `oracle.values`: skfuzzy itself when building with skfuzzy;
    else the exact path, and then SKFUZZY_SAMPLE of the probes per output (`skfuzzy_sample`:
    each kind's worst, the rest evenly spread) are also evaluated by skfuzzy's own
    ControlSystemSimulation: the evaluator's miss there joins the measurement as the kind
    SAMPLE_KIND (in the measured deviation, not in the claim: its points are probes already),
    the exact path's miss there (`info['exact_vs_skfuzzy']`, as a fraction of the range) is
    added to the claimed bound, and above EXACT_TOLERANCE the build is refused
    (ExactPathDisagrees)."""
    spec, exact = ev.spec, ev.exact
    ranges = exact.ranges
    floors = floors or {}
    sampled = oracle.build_with == "exact" and not exact.pointwise
    max_abs, max_rel, worst, where, bound = {}, {}, {}, {}, {}
    confirms = {}
    points = 0
    mine = {kind: ev.evaluate(x) for kind, x in probes.items()}
    fired = {kind: exact.fired(x) for kind, x in probes.items()}
    counts = {kind: len(next(iter(x.values()))) for kind, x in probes.items()}
    for o in spec.outputs:
        best, errs = {}, {}
        for kind, x in probes.items():
            ok = fired[kind][o.name]
            oracle.skip(counts[kind] - int(np.count_nonzero(ok)))  # only where a rule fires
            xs = {k: v[ok] for k, v in x.items()}
            if not ok.any():
                best[kind] = (0.0, {n: float(x[n][0]) for n in x})
                continue
            ref = oracle.values(o, xs)
            err = pointwise.difference(mine[kind][o.name][ok], ref)
            errs[kind] = (xs, err)
            points += int(ok.sum())
            k = int(np.argmax(err))
            best[kind] = (float(err[k]), {n: float(xs[n][k]) for n in xs})
        off = 0.0
        if sampled:
            xs, err, off = skfuzzy_sample(ev, o, errs, oracle)
            counts[SAMPLE_KIND] = max(counts.get(SAMPLE_KIND, 0), len(err))
            if len(err):
                points += len(err)
                k = int(np.argmax(err))
                best[SAMPLE_KIND] = (float(err[k]), {n: float(xs[n][k]) for n in xs})
        floor = max(BOUND_FLOOR * ranges[o.name], floors.get(o.name, 0.0))
        # the claim as from skfuzzy at every probe: the exact path's miss at the sample added
        # (the sample's points are probes already: they are not counted twice)
        claim = max(BOUND_MARGIN * max(best[k][0] for k in best if k not in ("held-out", SAMPLE_KIND)),
                    floor) + off
        confirms[o.name] = best["held-out"][0] <= claim
        if not confirms[o.name]:
            claim = BOUND_MARGIN * best["held-out"][0] + off
        bound[o.name] = claim
        kind = max(best, key=lambda k: best[k][0])
        max_abs[o.name] = best[kind][0]
        max_rel[o.name] = best[kind][0] / ranges[o.name]
        worst[o.name] = best[kind][1]
        where[o.name] = kind
        if sampled:
            info.setdefault("exact_vs_skfuzzy", {})[o.name] = off / ranges[o.name]
    info["held_out_confirms"] = confirms
    # what sampling the input terms costs against their exact semantics: the skfuzzy path samples
    # them; the pointwise path (the reference of systems skfuzzy cannot hold) evaluates them exactly
    sampling = {} if exact.pointwise else input_sampling(spec, probes)
    return Deviation(max_abs, max_rel, worst, points, ev.path, where, counts, bound,
                     {o: b / ranges[o] for o, b in bound.items()},
                     {o: d / ranges[o] for o, d in sampling.items()})


def skfuzzy_sample(ev, o, errs: dict, oracle: Oracle):
    """(points, |ev - skfuzzy| there, max |exact path - skfuzzy| there) at up to SKFUZZY_SAMPLE
    of the probes where output o fires: each kind's worst against the exact path, and the rest
    spread evenly over the kinds and within each. Raises ExactPathDisagrees where the exact path
    misses skfuzzy by more than EXACT_TOLERANCE."""
    from .compile import compile_spec
    names = ev.spec.input_names
    if not errs:
        return {n: np.zeros(0) for n in names}, np.zeros(0), 0.0
    per = max(1, SKFUZZY_SAMPLE // len(errs))
    picks = {n: [] for n in names}
    for xs, err in errs.values():
        idx = np.unique(np.r_[int(np.argmax(err)), np.linspace(0, len(err) - 1, min(len(err), per - 1)).round()
                              .astype(int)])
        for n in names:
            picks[n].append(xs[n][idx])
    xs = {n: np.concatenate(picks[n]) for n in names}
    ref = oracle.skfuzzy(compile_spec(ev.spec, only_outputs=[o.name]), xs, o.name)
    exact = ev.exact.values(xs, outputs=[o.name])[o.name]
    off = float(np.max(np.abs(exact - ref)))
    span = ev.exact.ranges[o.name]
    if not off <= EXACT_TOLERANCE * span:
        k = int(np.argmax(np.abs(exact - ref)))
        at = ", ".join(f"{n} = {xs[n][k]!r}" for n in names)
        raise ExactPathDisagrees(f"the exact path gives {o.name} = {exact[k]!r} where skfuzzy gives {ref[k]!r} "
                                 f"({at}), {off / span:.3g} of the range, more than {EXACT_TOLERANCE:g}")
    return xs, np.abs(ev.evaluate(xs)[o.name] - ref), off
