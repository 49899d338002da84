"""The exact path of a fuzzy system: its values at inputs already checked and clipped to their
universes, with skfuzzy's arithmetic repeated.

For a system skfuzzy can hold: exact vectorised fuzzification, rule strengths and cut levels
(`inference.Prepared`), then skfuzzy's own aggregation and defuzzification
(`inference.consequent_values`: its inserted cut points on its own universe, its defuzz case
distinctions), so it equals skfuzzy to rounding on any universe. For one it cannot hold
(Sugeno, Tsukamoto, another implication or aggregation): fuzzy.pointwise, memberships exact at
the input. The evaluator answers from it, and its tables and grids are built and checked
against it.

An `ExactPath` holds only read-only numpy arrays: share one between threads or processes.
"""
from __future__ import annotations

import numpy as np

from . import pointwise
from .inference import Prepared, consequent_values, consequent_values_numpy, consequent_values_plain
from .spec import FuzzySystemSpec


def frozen(a) -> np.ndarray:
    """A read-only float copy of a."""
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


class ExactPath:
    def __init__(self, spec: FuzzySystemSpec, oversample: int = 1, pointwise_path: bool = False):
        self.spec = spec
        self.oversample = int(oversample)
        self.pointwise = pointwise_path
        self.prepared = Prepared(spec)
        self.sets = self._output_sets()
        self.ranges = {o.name: o.span for o in spec.outputs}

    def __setstate__(self, state):
        # numpy unpickles arrays writeable: keep them read-only in the receiving process too
        self.__dict__.update(state)
        for grid, mfs, _ in self.sets.values():
            grid.setflags(write=False)
            mfs.setflags(write=False)

    def _output_sets(self) -> dict:
        """Per output: skfuzzy's own universe (refined `oversample` times when asked: the default
        1 is skfuzzy's), the labels of the terms some rule names (skfuzzy aggregates only those)
        and their sampled memberships."""
        sets = {}
        named = {(c.variable, c.term) for r in self.spec.rules for c in r.consequents}
        prep = self.prepared
        for o in self.spec.outputs:
            labels = tuple(t.label for t in o.terms if (o.name, t.label) in named and (o.name, t.label) in prep.mfs)
            base = prep.grids[o.name]
            if self.oversample == 1:
                grid = base
                mfs = [prep.mfs[(o.name, t)] for t in labels]
            else:
                grid = np.linspace(*o.universe, (o.points - 1) * self.oversample + 1)
                mfs = [np.interp(grid, base, prep.mfs[(o.name, t)]) for t in labels]
            mfs = np.stack(mfs) if mfs else np.zeros((0, len(grid)))
            sets[o.name] = (frozen(grid), frozen(mfs), labels)
        return sets

    def cuts(self, x: dict):
        """({output: (n, T) cut levels of the terms some rule names}, n) at the points x."""
        flat = {k: np.ravel(a) for k, a in x.items()}
        act = self.prepared.activations(flat) if not self.spec.extended else self._pointwise_cuts(flat)
        n = flat[self.spec.inputs[0].name].size
        cuts = {}
        for o in self.spec.outputs:
            labels = self.sets[o.name][2]
            cuts[o.name] = (np.stack([np.broadcast_to(act[(o.name, t)], (n,)) for t in labels], axis=1)
                            if labels else np.zeros((n, 0)))  # (n, T)
        return cuts, n

    def _pointwise_cuts(self, flat: dict) -> dict:
        """{(output, term): the largest degree a rule gives it}, in fuzzylite's order of rules (a
        system with blocks, outputs in conditions or hedged conclusions: where its table bends)."""
        act: dict = {}
        for rule, ds in zip(self.spec.rules, pointwise.conclusions(self.spec, flat)):
            for c, d in zip(rule.consequents, ds):
                key = (c.variable, c.term)
                act[key] = d if key not in act else np.maximum(act[key], d)
        return act

    def values(self, x: dict, outputs=None, twin: bool = False) -> dict:
        """skfuzzy's aggregation and defuzzification at every point where some rule fires
        (`inference.consequent_values`, compiled), the outputs named (default: all). `twin`:
        the numpy twin instead (`inference.consequent_values_numpy`, no numba loaded), grouping
        the inputs by which terms they activate and working only on the part of the universe
        where those terms are non-zero (the rest adds nothing to any defuzzifier). Both equal
        `plain`, which tests check."""
        shape = next(iter(x.values())).shape
        if self.pointwise:
            return {k: v.reshape(shape) for k, v in pointwise.evaluate(self.spec, x, outputs).items()}
        all_cuts, n = self.cuts(x)
        out = {}
        for o in self.spec.outputs:
            if outputs is not None and o.name not in outputs:
                continue
            grid, mfs, _ = self.sets[o.name]
            cuts = all_cuts[o.name]
            y = np.full(n, o.no_fire if o.no_fire is not None else np.nan)
            if cuts.shape[1] and not twin:
                alive = mfs.max(axis=1) > 0
                rows = np.flatnonzero(((cuts > 0) & alive[None, :]).any(axis=1))
                if rows.size:
                    y[rows] = consequent_values(grid, mfs, cuts[rows], o.defuzzify)
            elif cuts.shape[1]:
                active = cuts > 0
                groups, inverse = np.unique(active, axis=0, return_inverse=True)
                inverse = inverse.ravel()
                for g, terms in enumerate(groups):
                    if not terms.any():
                        continue                       # no rule fires: no_fire
                    rows = np.flatnonzero(inverse == g)
                    nz = np.flatnonzero(mfs[terms].max(axis=0) > 0)
                    if not nz.size:
                        continue                       # the fired terms are zero on the universe
                    lo, hi = max(nz[0] - 1, 0), min(nz[-1] + 2, len(grid))
                    sub_mfs = mfs[:, lo:hi]
                    step = max(1, int(2e6 // (sub_mfs.size or 1)))
                    for s in range(0, len(rows), step):
                        r = rows[s:s + step]
                        y[r] = consequent_values_numpy(grid[lo:hi], sub_mfs, cuts[r], o.defuzzify)
            out[o.name] = y.reshape(shape)
        return out

    def plain(self, x: dict) -> dict:
        """The obvious version of `values`: skfuzzy's own functions, one input point at a time."""
        shape = next(iter(x.values())).shape
        all_cuts, n = self.cuts(x)
        out = {}
        for o in self.spec.outputs:
            grid, mfs, _ = self.sets[o.name]
            cuts = all_cuts[o.name]
            # fired: some term's cut set is not empty (as the grouped path decides it)
            fired = (np.minimum(cuts[:, :, None], mfs[None]).max(axis=(1, 2)) > 0 if cuts.shape[1]
                     else np.zeros(n, dtype=bool))
            y = np.full(n, o.no_fire if o.no_fire is not None else np.nan)
            if fired.any():
                y[fired] = consequent_values_plain(grid, mfs, cuts[fired], o.defuzzify)
            out[o.name] = y.reshape(shape)
        return out

    def fired(self, x: dict) -> dict:
        """Per output: where some rule fires on a term that is not zero on the whole universe
        (elsewhere the evaluator gives no_fire and skfuzzy gives no value); for a pointwise
        system, where its value is not no_fire because some rule fires (and gives a set with an
        area: a rule at 5e-324 whose clipped set underflows to 0 gives no_fire there too)."""
        if self.pointwise:
            flat = {k: np.ravel(v) for k, v in x.items()}
            alive = pointwise.fired(self.spec, flat)
            if any(self.spec.output_kind(o) == "mamdani" for o in self.spec.outputs):
                with np.errstate(all="ignore"):
                    value = pointwise.evaluate(self.spec, flat, [o.name for o in self.spec.outputs
                                                                 if self.spec.output_kind(o) == "mamdani"])
                for name, y in value.items():
                    o = self.spec.variable(name)
                    alive[name] = alive[name] & ~((y == o.no_fire) | (np.isnan(y) & (o.no_fire is None or o.no_fire != o.no_fire)))
            return alive
        cuts, n = self.cuts(x)
        out = {}
        for o in self.spec.outputs:
            c = cuts[o.name]
            _, mfs, _ = self.sets[o.name]
            alive = mfs.max(axis=1) > 0 if mfs.size else np.zeros(0, dtype=bool)
            out[o.name] = ((c > 0) & alive[None, :]).any(axis=1) if c.shape[1] else np.zeros(n, dtype=bool)
        return out
