"""The one registry of inference operators and system kinds: what a rule file's `kind:` and
`operators:` may name (the schema's enums are filled from here), the Sugeno output functions
and weighted defuzzifiers, and the inverse of each monotonic shape a Tsukamoto output may use.
The formulas are fuzzylite's (pyfuzzylite `fuzzylite/norm.py`); each row names its spelling in
MATLAB .fis, fuzzylite .fll and FCL files, which the readers and writers take from here.

skfuzzy holds only Mamdani systems with min implication and max aggregation
(`skfuzzy_can_hold`); every other system is evaluated by `fuzzy.pointwise`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .defuzzifiers import DEFUZZIFIERS
from .membership import SHAPES


@dataclass(frozen=True)
class Operator:
    name: str
    compute: Callable[[np.ndarray, np.ndarray], np.ndarray]
    fis: str | None = None            # its name in a MATLAB .fis file
    fll: str | None = None            # its class name in fuzzylite (.fll)
    fcl: str | None = None            # its name in FCL
    doc: str = ""


def _a(x):
    return np.asarray(x, dtype=float)


# t-norms: 'and' and implication
T_NORMS: dict[str, Operator] = {o.name: o for o in (
    Operator("min", lambda a, b: np.fmin(_a(a), _a(b)), "min", "Minimum", "MIN", "minimum (clip)"),
    Operator("product", lambda a, b: _a(a) * _a(b), "prod", "AlgebraicProduct", "PROD", "product (scale)"),
    Operator("bounded_difference", lambda a, b: np.maximum(0.0, _a(a) + _a(b) - 1.0), None, "BoundedDifference",
             "BDIF", "bounded difference max(0, a + b - 1)"),
    Operator("drastic_product", lambda a, b: np.where(np.maximum(a, b) == 1.0, np.minimum(a, b), 0.0), None,
             "DrasticProduct", None, "drastic product"),
    Operator("einstein_product", lambda a, b: _a(a) * _a(b) / (2.0 - (_a(a) + _a(b) - _a(a) * _a(b))), None,
             "EinsteinProduct", None, "Einstein product ab / (2 - (a + b - ab))"),
    Operator("hamacher_product", lambda a, b: np.where(_a(a) + _a(b) != 0.0, _a(a) * _a(b) / np.where(
        _a(a) + _a(b) - _a(a) * _a(b) != 0.0, _a(a) + _a(b) - _a(a) * _a(b), 1.0), 0.0), None, "HamacherProduct", None,
             "Hamacher product ab / (a + b - ab)"),
    Operator("nilpotent_min", lambda a, b: np.where(_a(a) + _a(b) > 1.0, np.minimum(a, b), 0.0), None,
             "NilpotentMinimum", None, "nilpotent minimum"),
)}

# s-norms: 'or' and aggregation
S_NORMS: dict[str, Operator] = {o.name: o for o in (
    Operator("max", lambda a, b: np.fmax(_a(a), _a(b)), "max", "Maximum", "MAX", "maximum"),
    Operator("probsum", lambda a, b: _a(a) + _a(b) - _a(a) * _a(b), "probor", "AlgebraicSum", "ASUM",
             "probabilistic sum a + b - ab"),
    Operator("sum", lambda a, b: _a(a) + _a(b), "sum", "UnboundedSum", "SUM", "unbounded sum a + b"),
    Operator("bounded_sum", lambda a, b: np.minimum(1.0, _a(a) + _a(b)), None, "BoundedSum", "BSUM",
             "bounded sum min(1, a + b)"),
    Operator("normalized_sum", lambda a, b: (_a(a) + _a(b)) / np.maximum(1.0, _a(a) + _a(b)), None,
             "NormalizedSum", "NSUM", "normalised sum (a + b) / max(1, a + b)"),
    Operator("drastic_sum", lambda a, b: np.where(np.minimum(a, b) == 0.0, np.maximum(a, b), 1.0), None,
             "DrasticSum", None, "drastic sum"),
    Operator("einstein_sum", lambda a, b: (_a(a) + _a(b)) / (1.0 + _a(a) * _a(b)), None, "EinsteinSum", None,
             "Einstein sum (a + b) / (1 + ab)"),
    Operator("hamacher_sum", lambda a, b: np.where(_a(a) * _a(b) != 1.0, (_a(a) + _a(b) - 2.0 * _a(a) * _a(b))
                                                   / np.where(_a(a) * _a(b) != 1.0, 1.0 - _a(a) * _a(b), 1.0), 1.0),
             None, "HamacherSum", None, "Hamacher sum (a + b - 2ab) / (1 - ab)"),
    Operator("nilpotent_max", lambda a, b: np.where(_a(a) + _a(b) < 1.0, np.maximum(a, b), 1.0), None,
             "NilpotentMaximum", None, "nilpotent maximum"),
)}

AND_OPERATORS = tuple(T_NORMS)
OR_OPERATORS = tuple(S_NORMS)
SKFUZZY_AND, SKFUZZY_OR = ("min", "product"), ("max", "probsum")     # what skfuzzy's rules take
IMPLICATIONS = tuple(T_NORMS)
AGGREGATIONS = tuple(S_NORMS)

KINDS = ("mamdani", "sugeno", "tsukamoto")

# the defuzzifiers of Sugeno and Tsukamoto outputs (Mamdani's are fuzzy.defuzzifiers.DEFUZZIFIERS)
WEIGHTED: dict[str, tuple[str, str]] = {       # name: (MATLAB's DefuzzMethod, fuzzylite's class)
    "wtaver": ("wtaver", "WeightedAverage"),
    "wtsum": ("wtsum", "WeightedSum"),
}


@dataclass(frozen=True)
class OutputFunction:
    """A Takagi-Sugeno output term: its value at the crisp inputs."""
    name: str
    doc: str
    fis: str
    fll: str


SUGENO_TERMS: dict[str, OutputFunction] = {f.name: f for f in (
    OutputFunction("constant", "[c]: the value c", "constant", "Constant"),
    OutputFunction("linear", "[c1, ..., cn, c0]: c1 x1 + ... + cn xn + c0, the inputs in file order",
                   "linear", "Linear"),
)}


def sugeno_value(shape: str, params, xs: list) -> np.ndarray:
    """A Sugeno output term's value at the inputs xs (one array per input, in input order)."""
    if shape == "constant":
        return np.broadcast_to(np.float64(params[0]), np.broadcast_shapes(*(np.shape(x) for x in xs)) if xs else ())
    if shape == "linear":
        out = np.float64(params[-1])
        for c, x in zip(params[:-1], xs):
            out = out + c * np.asarray(x, dtype=float)
        return np.asarray(out, dtype=float)
    raise KeyError(shape)


# Tsukamoto: the x where a monotonic term's membership equals y (pyfuzzylite's `tsukamoto()`): the
# shapes of the registry that carry an inverse (fuzzy.membership.SHAPES, `Shape.inverse`)
TSUKAMOTO_INVERSES: dict[str, Callable] = {n: s.inverse for n, s in SHAPES.items() if s.inverse is not None}


# what a term's `shape:` and an output's `defuzzify:` may name, over all kinds (the schema's
# enums); which of them a kind allows is checked with the meaning (fuzzy.rulefile)
TERM_SHAPES = tuple(SHAPES) + tuple(SUGENO_TERMS) + ("function",)   # function: fuzzylite's formula term
OUTPUT_DEFUZZIFIERS = tuple(DEFUZZIFIERS) + tuple(WEIGHTED)


def kind_allows(kind: str) -> tuple[tuple, tuple, str]:
    """(output term shapes, defuzzifiers, default defuzzifier) of a system kind."""
    if kind == "sugeno":      # function: fuzzylite's Function term, a formula of the inputs
        return tuple(SUGENO_TERMS) + ("function",), tuple(WEIGHTED), "wtaver"
    if kind == "tsukamoto":
        return tuple(TSUKAMOTO_INVERSES), tuple(WEIGHTED), "wtaver"
    return tuple(SHAPES) + ("function",), tuple(DEFUZZIFIERS), "centroid"


def default_aggregation(kind: str) -> str:
    """Mamdani: max (skfuzzy's); Sugeno and Tsukamoto: sum, so each rule weighs in once (MATLAB's
    weighted average over the rules; fuzzylite's grouped terms with no aggregation)."""
    return "max" if kind == "mamdani" else "sum"


def skfuzzy_can_hold(spec) -> bool:
    """Whether skfuzzy's ControlSystem means what the spec means: Mamdani, min implication, max
    aggregation (skfuzzy clips each term at its largest cut and takes the maximum), and the and/or
    operators its rules are given (min or product, max or probabilistic sum)."""
    return (spec.kind == "mamdani" and spec.implication == "min" and spec.aggregation == "max"
            and spec.and_op in SKFUZZY_AND and spec.or_op in SKFUZZY_OR and not spec.extended)


def why_not_skfuzzy(spec) -> str:
    """Why skfuzzy cannot hold a system, in a few words ('' when it can)."""
    if spec.kind != "mamdani":
        return "skfuzzy is Mamdani only, with min implication and max aggregation"
    if spec.extended:
        return f"skfuzzy holds one Mamdani rule base; this file uses {spec.extended} (fuzzylite's)"
    asked = [f"{what} {name}" for what, name, ok in (
        ("implication", spec.implication, ("min",)), ("aggregation", spec.aggregation, ("max",)),
        ("and", spec.and_op, SKFUZZY_AND), ("or", spec.or_op, SKFUZZY_OR)) if name not in ok]
    if not asked:
        return ""
    return ("skfuzzy clips each term, takes the maximum and joins conditions with min/product and "
            f"max/probsum; this file asks for {', '.join(asked)}")


def reduce(op: str, values: list) -> np.ndarray:
    """values[0] op values[1] op ... (left to right), with the s-norm or t-norm `op`."""
    f = (S_NORMS.get(op) or T_NORMS[op]).compute
    out = values[0]
    for v in values[1:]:
        out = f(out, v)
    return np.asarray(out, dtype=float)
