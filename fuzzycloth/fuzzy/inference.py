"""The antecedent half of Mamdani inference, vectorised and exact with respect to skfuzzy.

skfuzzy fuzzifies an input by linear interpolation of each term's sampled membership
array (`interp_membership`), combines terms with the rule's and/or functions, multiplies
by the consequent's weight and accumulates several rules on one term with `np.fmax`.
`Prepared` does the same on whole numpy arrays at once. It holds only read-only arrays,
so one instance can be shared by any number of threads.
"""
from __future__ import annotations

import numpy as np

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
                    for v in spec.inputs + spec.outputs for t in v.terms}
        self.and_func = AND_FUNCS[spec.and_op]
        self.or_func = OR_FUNCS[spec.or_op]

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
